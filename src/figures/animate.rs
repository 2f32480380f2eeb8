//! An animation of a plan: one self-contained SVG file with SMIL animation (no script, no network).
//!
//! A *scene* is computed for each animation frame (a subset of the plan's samples, at most
//! [`MAX_FRAMES`]): the same list of shapes — circles, lines, polylines — with the frame's positions in
//! view coordinates (metres, y up). The writer fits every frame into the picture, then emits each shape
//! once, with an `<animate>` per attribute that changes (values at the frames' normalised times,
//! linear in between) and plain attributes for those that do not.
//!
//! * `planar_disc`: the xz-plane as seen from −y (x to the right, z up): the disc with a material
//!   diameter, the fingertips, the fingers' rails and arms of (40), the contact points and the
//!   contact forces $f_i$ (arrows from the contact along $f_i$: the push of finger $i$ on the disc;
//!   the largest force is drawn 0.9 R long).
//! * 3-D structures: a fixed orthographic view from azimuth −60° and elevation 20°. The sphere is a
//!   circle with three material great circles and a material mark that rotate with
//!   $\Omega = R_z(\varphi)R_y(\theta)R_x(\psi)$ ([`crate::rotations::rpy_matrix`]); the half of a great
//!   circle behind the sphere shows faintly through it.
//!   `sphere_plane` is drawn in the plane's frame: the sphere rolls on the plane $z = 0$ with its centre
//!   at $(x_C, y_C, R)$, leaving the contact path. `sphere_three_planes` shows the planes as square
//!   patches at the contacts $p_o + R e_i$ ($e_1 = -e_x$, $e_2 = e_y$, $e_3 = -e_z$, Example 2) with
//!   a cross at a material point of each plane (where the contact was at $t_I$, moving with the plane's
//!   position $p^d_i$ of (15)). `special_hand` shows the three fingertips, the contact points and forces.

use super::PlanFiles;
use crate::rotations::rpy_matrix;
use crate::schema::{vector, Column, Schema};
use crate::structures::special_hand::{surface::Sphere, SpecialHandColumns};
use crate::structures::sphere_plane::{SpherePlaneColumns, SpherePlanePlanner};
use crate::structures::sphere_three_planes::ThreePlanesColumns;
use crate::{Error, Result};
use nalgebra::{Matrix3, Vector3};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Largest number of animation frames (samples of the plan taken evenly).
pub const MAX_FRAMES: usize = 150;
/// Size of the SVG picture, pixels.
pub const WIDTH: u32 = 900;
/// Size of the SVG picture, pixels.
pub const HEIGHT: u32 = 700;
/// Top and bottom of the drawing region, pixels (title above, legend and clock below).
const TOP: f64 = 50.0;
const BOTTOM: f64 = 610.0;
const SIDE: f64 = 30.0;

/// A shape of a scene, in view coordinates (metres, y up).
#[derive(Debug, Clone, PartialEq)]
enum Shape {
    Circle { centre: (f64, f64), radius: f64 },
    Line { from: (f64, f64), to: (f64, f64) },
    Polyline(Vec<(f64, f64)>),
    Polygon(Vec<(f64, f64)>),
}

/// A shape with its SVG presentation attributes and opacity.
#[derive(Debug, Clone, PartialEq)]
struct Item {
    shape: Shape,
    style: &'static str,
    opacity: f64,
}

fn item(shape: Shape, style: &'static str) -> Item {
    Item {
        shape,
        style,
        opacity: 1.0,
    }
}

const DISC_STYLE: &str = r##"fill="#c6dbef" stroke="#21468c" stroke-width="2""##;
const MARK_STYLE: &str = r##"stroke="#21468c" stroke-width="2" fill="none""##;
const MARK_DOT: &str = r##"fill="#21468c""##;
const CONTACT_STYLE: &str = r##"fill="#c80000""##;
const FORCE_STYLE: &str =
    r##"stroke="#c80000" stroke-width="2.5" marker-end="url(#arrow)" fill="none""##;
const ARM_STYLE: &str =
    r##"stroke="#787878" stroke-width="5" fill="none" stroke-linejoin="round""##;
const GROUND_STYLE: &str = r##"stroke="#000000" stroke-width="3""##;
const PATH_STYLE: &str =
    r##"stroke="#999999" stroke-width="1.5" stroke-dasharray="5 4" fill="none""##;
const TIP_STYLES: [&str; 3] = [
    r##"fill="#e67814" fill-opacity="0.45" stroke="#e67814" stroke-width="2""##,
    r##"fill="#28963c" fill-opacity="0.45" stroke="#28963c" stroke-width="2""##,
    r##"fill="#9650be" fill-opacity="0.45" stroke="#9650be" stroke-width="2""##,
];
const SPHERE_FILL: &str = r##"fill="#c6dbef" fill-opacity="0.85" stroke="none""##;
const SPHERE_EDGE: &str = r##"fill="none" stroke="#21468c" stroke-width="2""##;
const GREAT_CIRCLES: [&str; 3] = [
    r##"fill="none" stroke="#21468c" stroke-width="2""##,
    r##"fill="none" stroke="#6b8fc2" stroke-width="1.5""##,
    r##"fill="none" stroke="#6b8fc2" stroke-width="1.5""##,
];
const PLANE_STYLE: &str =
    r##"fill="#e8e8e0" fill-opacity="0.8" stroke="#8a8a70" stroke-width="1.5""##;
const GRID_STYLE: &str = r##"stroke="#c0c0b0" stroke-width="1" fill="none""##;
const PLANE_MARK: &str = r##"stroke="#505040" stroke-width="2" fill="none""##;

/// Reads the plan in `dir` and writes its animation to `out`; returns `out`.
///
/// # Errors
/// See [`PlanFiles::read`] and [`animation_svg`]; [`Error::Output`] when the file cannot be written.
/// The file is written through [`crate::output::replace_file`] (staged, flushed, renamed; missing
/// parents created, a symbolic link followed), so a failed write leaves the previous file intact.
pub fn animate_directory(dir: &Path, out: &Path) -> Result<PathBuf> {
    let plan = PlanFiles::read(dir)?;
    let svg = animation_svg(&plan)?;
    crate::output::replace_file(out, svg.into_bytes())
}

/// The animation of a plan as SVG text ([`WIDTH`] × [`HEIGHT`] pixels, SMIL, self-contained).
///
/// # Errors
/// [`Error::Figure`] for an unknown structure or a missing column or parameter.
pub fn animation_svg(plan: &PlanFiles) -> Result<String> {
    let times = plan.times()?;
    let frames = frame_rows(times.len());
    let entry = crate::structures::find(&plan.structure).ok_or_else(|| Error::Figure {
        path: plan.dir.join("plan.json"),
        reason: format!(
            "names the structure \"{}\", which flathand cannot animate; it animates {}",
            crate::error::one_line(&plan.structure, crate::error::MAX_VALUE_CHARS),
            crate::structures::names()
        ),
    })?;
    let Animation { scenes, legend } = (entry.animation)(plan, &frames)?;
    let frame_times: Vec<f64> = frames.iter().map(|&k| times[k]).collect();
    Ok(write_svg(plan, &frame_times, &scenes, legend))
}

/// The scenes of an animation, one list of drawn items per frame, and the legend under them: what
/// a structure's [`crate::structures::Registered::animation`] returns.
#[derive(Debug, Clone)]
pub struct Animation {
    scenes: Vec<Vec<Item>>,
    legend: &'static str,
}

/// The planar disc's animation.
pub fn planar_disc_animation(plan: &PlanFiles, frames: &[usize]) -> Result<Animation> {
    Ok(Animation {
        scenes: planar_disc(plan, frames)?,
        legend: PLANAR_LEGEND,
    })
}

/// The sphere on a plane's animation.
pub fn sphere_plane_animation(plan: &PlanFiles, frames: &[usize]) -> Result<Animation> {
    Ok(Animation {
        scenes: sphere_plane(plan, frames)?,
        legend: SPHERE_PLANE_LEGEND,
    })
}

/// The sphere between three planes' animation.
pub fn sphere_three_planes_animation(plan: &PlanFiles, frames: &[usize]) -> Result<Animation> {
    Ok(Animation {
        scenes: sphere_three_planes(plan, frames)?,
        legend: THREE_PLANES_LEGEND,
    })
}

/// The special hand's animation.
pub fn special_hand_animation(plan: &PlanFiles, frames: &[usize]) -> Result<Animation> {
    Ok(Animation {
        scenes: special_hand(plan, frames)?,
        legend: HAND_LEGEND,
    })
}

const PLANAR_LEGEND: &str = "xz-plane seen from −y. Blue: the disc and a material diameter; \
     coloured circles: fingertips on their rails and arms (40); red dots: contact points; red arrows: \
     contact forces f_i on the disc.";
const SPHERE_PLANE_LEGEND: &str =
    "Orthographic view, in the plane's frame. The sphere rolls on the \
     plane z = 0; its great circles and dark mark turn with Ω = R_z(φ)R_y(θ)R_x(ψ). Red: contact \
     point; dashed: its path (x_C, y_C).";
const THREE_PLANES_LEGEND: &str = "Orthographic view. The sphere between its three tangent planes \
     (patches at the contacts, red); crosses: material points of the planes, which translate by \
     (15); great circles and mark turn with Ω.";
const HAND_LEGEND: &str = "Orthographic view. The sphere, the three spherical fingertips, contact \
     points (red) and contact forces f_i on the object (red arrows); great circles turn with Ω.";

/// Rows of the plan used as frames: evenly spread, first and last included.
fn frame_rows(rows: usize) -> Vec<usize> {
    let n = rows.clamp(2, MAX_FRAMES);
    let mut frames: Vec<usize> = (0..n).map(|k| k * (rows - 1) / (n - 1)).collect();
    frames.dedup();
    frames
}

/// Scale of the force arrows: the largest force is drawn `length` long.
fn force_scale(forces: &[Vec<f64>], length: f64) -> f64 {
    let mut largest = 0.0_f64;
    for f in forces {
        for v in f {
            if v.is_finite() {
                largest = largest.max(v.abs());
            }
        }
    }
    if largest > 0.0 {
        length / largest
    } else {
        0.0
    }
}

/// The planar disc seen from −y: x to the right, z up.
fn planar_disc(plan: &PlanFiles, frames: &[usize]) -> Result<Vec<Vec<Item>>> {
    let radius = plan.require("object.radius")?;
    let spacing = plan.parameter("hand.finger_spacing");
    let c: crate::structures::planar_disc::PlanarDiscColumns = plan.schema(&())?;
    let at_frames = |values: Vec<f64>| -> Vec<f64> { frames.iter().map(|&k| values[k]).collect() };
    let [x_o, z_o, phi] = c.pose[0].map(|column| at_frames(plan.trajectory.values(column)));
    let contacts = super::planar_contacts(plan, &c, radius);
    let mut finger_data = Vec::new();
    let mut all_forces = Vec::new();
    for (i, (cx, cz)) in contacts.into_iter().enumerate() {
        let (cx, cz) = (at_frames(cx), at_frames(cz));
        let tip_radius = plan.require(&format!("fingers[{i}].tip_radius"))?;
        let [fx, fz] = c.contact_forces[i].map(|column| at_frames(plan.trajectory.values(column)));
        all_forces.push(fx.clone());
        all_forces.push(fz.clone());
        finger_data.push((cx, cz, tip_radius, Some((fx, fz))));
    }
    let scale = force_scale(&all_forces, 0.9 * radius);
    let path: Vec<(f64, f64)> = x_o.iter().copied().zip(z_o.iter().copied()).collect();
    let mut scenes = Vec::with_capacity(frames.len());
    for k in 0..frames.len() {
        let mut scene = Vec::new();
        if let Some(rx) = spacing {
            scene.push(item(
                Shape::Line {
                    from: (-0.15 * rx, 0.0),
                    to: (1.15 * rx, 0.0),
                },
                GROUND_STYLE,
            ));
        }
        scene.push(item(Shape::Polyline(path.clone()), PATH_STYLE));
        let (px, pz, p) = (x_o[k], z_o[k], phi[k]);
        let tips: Vec<(f64, f64)> = finger_data
            .iter()
            .map(|(cx, cz, r, _)| outward((cx[k], cz[k]), (px, pz), *r))
            .collect();
        if let Some(rx) = spacing {
            for (tip, base) in tips.iter().zip([0.0, rx]) {
                scene.push(item(
                    Shape::Polyline(vec![(base, 0.0), (base, tip.1), *tip]),
                    ARM_STYLE,
                ));
            }
        }
        scene.push(item(
            Shape::Circle {
                centre: (px, pz),
                radius,
            },
            DISC_STYLE,
        ));
        // Object-frame points (±R, 0) and (0, ±R) at Ω(φ)·(x, z) = (x cos φ + z sin φ, −x sin φ + z cos φ).
        let (c, s) = (p.cos(), p.sin());
        let at = |x: f64, z: f64| (px + x * c + z * s, pz - x * s + z * c);
        scene.push(item(
            Shape::Line {
                from: at(-radius, 0.0),
                to: at(radius, 0.0),
            },
            MARK_STYLE,
        ));
        scene.push(item(
            Shape::Line {
                from: at(0.0, -0.5 * radius),
                to: at(0.0, 0.5 * radius),
            },
            MARK_STYLE,
        ));
        scene.push(item(
            Shape::Circle {
                centre: at(radius * 0.8, 0.0),
                radius: 0.07 * radius,
            },
            MARK_DOT,
        ));
        for (n, ((cx, cz, r, forces), tip)) in finger_data.iter().zip(&tips).enumerate() {
            scene.push(item(
                Shape::Circle {
                    centre: *tip,
                    radius: *r,
                },
                TIP_STYLES[n % TIP_STYLES.len()],
            ));
            let contact = (cx[k], cz[k]);
            scene.push(item(
                Shape::Circle {
                    centre: contact,
                    radius: 0.06 * radius,
                },
                CONTACT_STYLE,
            ));
            if let Some((fx, fz)) = forces {
                scene.push(item(
                    Shape::Line {
                        from: contact,
                        to: (contact.0 + scale * fx[k], contact.1 + scale * fz[k]),
                    },
                    FORCE_STYLE,
                ));
            }
        }
        scenes.push(scene);
    }
    Ok(scenes)
}

/// $c + r (c - p)/\lVert c - p\rVert$: the centre of a tip of radius r touching the object at c.
fn outward(c: (f64, f64), p: (f64, f64), r: f64) -> (f64, f64) {
    let (ux, uz) = (c.0 - p.0, c.1 - p.1);
    let norm = ux.hypot(uz).max(f64::MIN_POSITIVE);
    (c.0 + r * ux / norm, c.1 + r * uz / norm)
}

/// The fixed orthographic view: azimuth −60°, elevation 20°.
struct View {
    right: Vector3<f64>,
    up: Vector3<f64>,
    towards_viewer: Vector3<f64>,
}

impl View {
    fn new() -> View {
        let (azimuth, elevation) = ((-60.0_f64).to_radians(), 20.0_f64.to_radians());
        let towards_viewer = Vector3::new(
            elevation.cos() * azimuth.cos(),
            elevation.cos() * azimuth.sin(),
            elevation.sin(),
        );
        let right = Vector3::new(-azimuth.sin(), azimuth.cos(), 0.0);
        let up = towards_viewer.cross(&right);
        View {
            right,
            up,
            towards_viewer,
        }
    }

    fn project(&self, p: &Vector3<f64>) -> (f64, f64) {
        (p.dot(&self.right), p.dot(&self.up))
    }

    /// The sphere of radius `r` at `centre` with orientation `omega`: the back halves of three material
    /// great circles, the body, their front halves (back points pushed to the outline), the outline
    /// and a material mark at $\Omega (0.7R, 0, 0.7R)$ (faint when behind).
    fn sphere(&self, centre: &Vector3<f64>, r: f64, omega: &Matrix3<f64>) -> Vec<Item> {
        const POINTS: usize = 24;
        let c2 = self.project(centre);
        let mut back = Vec::new();
        let mut front = Vec::new();
        for (axis, style) in GREAT_CIRCLES.iter().enumerate() {
            let mut behind = Vec::with_capacity(POINTS + 1);
            let mut ahead = Vec::with_capacity(POINTS + 1);
            for k in 0..=POINTS {
                let a = k as f64 * std::f64::consts::TAU / POINTS as f64;
                let mut local = Vector3::zeros();
                local[(axis + 1) % 3] = r * a.cos();
                local[(axis + 2) % 3] = r * a.sin();
                let offset = omega * local;
                let p = self.project(&(centre + offset));
                behind.push(p);
                if offset.dot(&self.towards_viewer) >= 0.0 {
                    ahead.push(p);
                } else {
                    let (dx, dy) = (p.0 - c2.0, p.1 - c2.1);
                    let norm = dx.hypot(dy).max(1e-12 * r);
                    ahead.push((c2.0 + r * dx / norm, c2.1 + r * dy / norm));
                }
            }
            back.push(Item {
                shape: Shape::Polyline(behind),
                style,
                opacity: 0.5,
            });
            front.push(item(Shape::Polyline(ahead), style));
        }
        let mut items = back;
        items.push(item(
            Shape::Circle {
                centre: c2,
                radius: r,
            },
            SPHERE_FILL,
        ));
        items.extend(front);
        items.push(item(
            Shape::Circle {
                centre: c2,
                radius: r,
            },
            SPHERE_EDGE,
        ));
        let mark = omega * Vector3::new(0.7 * r, 0.0, 0.7 * r);
        items.push(Item {
            shape: Shape::Circle {
                centre: self.project(&(centre + mark)),
                radius: 0.1 * r,
            },
            style: MARK_DOT,
            opacity: if mark.dot(&self.towards_viewer) >= 0.0 {
                1.0
            } else {
                0.25
            },
        });
        items
    }

    /// A square patch of half-size `h` about `centre` in the plane spanned by `a`, `b`, with a grid.
    fn patch(
        &self,
        centre: &Vector3<f64>,
        a: &Vector3<f64>,
        b: &Vector3<f64>,
        h: f64,
    ) -> Vec<Item> {
        let corner = |s: f64, t: f64| self.project(&(centre + a * (s * h) + b * (t * h)));
        let mut items = vec![item(
            Shape::Polygon(vec![
                corner(-1.0, -1.0),
                corner(1.0, -1.0),
                corner(1.0, 1.0),
                corner(-1.0, 1.0),
            ]),
            PLANE_STYLE,
        )];
        for k in 1..4 {
            let s = -1.0 + 0.5 * k as f64;
            items.push(item(
                Shape::Line {
                    from: corner(s, -1.0),
                    to: corner(s, 1.0),
                },
                GRID_STYLE,
            ));
            items.push(item(
                Shape::Line {
                    from: corner(-1.0, s),
                    to: corner(1.0, s),
                },
                GRID_STYLE,
            ));
        }
        items
    }
}

/// The samples of `column` at the frames.
fn at_frames(plan: &PlanFiles, column: Column, frames: &[usize]) -> Vec<f64> {
    frames
        .iter()
        .map(|&k| plan.trajectory.value(k, column))
        .collect()
}

/// The RPY orientation matrices of the frames, from the columns `angles`.
fn rpy_at_frames(plan: &PlanFiles, angles: [Column; 3], frames: &[usize]) -> Vec<Matrix3<f64>> {
    let angle = |k: usize| Vector3::from(angles.map(|column| plan.trajectory.value(k, column)));
    frames.iter().map(|&k| rpy_matrix(&angle(k))).collect()
}

/// `sphere_plane`, in the plane's frame: the sphere rolls on $z = 0$ above its contact point.
fn sphere_plane(plan: &PlanFiles, frames: &[usize]) -> Result<Vec<Vec<Item>>> {
    let radius = plan.require("object.radius")?;
    // the columns every planner writes
    let c: SpherePlaneColumns = plan.schema(&SpherePlanePlanner::NoPivoting)?;
    let [x_c, y_c] = c.contact.map(|column| at_frames(plan, column, frames));
    let omegas = rpy_at_frames(plan, c.angles, frames);
    let view = View::new();
    let lo = (
        x_c.iter().copied().fold(f64::INFINITY, f64::min),
        y_c.iter().copied().fold(f64::INFINITY, f64::min),
    );
    let hi = (
        x_c.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        y_c.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    );
    let middle = Vector3::new(0.5 * (lo.0 + hi.0), 0.5 * (lo.1 + hi.1), 0.0);
    let half = 0.5 * (hi.0 - lo.0).max(hi.1 - lo.1) + 1.5 * radius;
    let mut plane = view.patch(&middle, &Vector3::x(), &Vector3::y(), half);
    let path: Vec<(f64, f64)> = x_c
        .iter()
        .zip(&y_c)
        .map(|(x, y)| view.project(&Vector3::new(*x, *y, 0.0)))
        .collect();
    plane.push(item(Shape::Polyline(path), PATH_STYLE));
    let mut scenes = Vec::with_capacity(frames.len());
    for k in 0..frames.len() {
        let mut scene = plane.clone();
        let contact = Vector3::new(x_c[k], y_c[k], 0.0);
        scene.push(item(
            Shape::Circle {
                centre: view.project(&contact),
                radius: 0.08 * radius,
            },
            CONTACT_STYLE,
        ));
        let centre = contact + Vector3::new(0.0, 0.0, radius);
        scene.extend(view.sphere(&centre, radius, &omegas[k]));
        scenes.push(scene);
    }
    Ok(scenes)
}

/// A plane of Example 2: the direction $e_i$ from the centre to the contact, two in-plane axes, the
/// columns of the plane-frame contact coordinates and of the plane's position.
type PlaneSpec = (
    Vector3<f64>,
    Vector3<f64>,
    Vector3<f64>,
    [Column; 2],
    [Column; 3],
);

/// `sphere_three_planes`: the sphere between its three tangent planes (Example 2, (15)).
fn sphere_three_planes(plan: &PlanFiles, frames: &[usize]) -> Result<Vec<Vec<Item>>> {
    let radius = plan.require("object.radius")?;
    let c: ThreePlanesColumns = plan.schema(&())?;
    let [x_o, y_o, z_o] = c.centre.map(|column| at_frames(plan, column, frames));
    let omegas = rpy_at_frames(plan, c.angles, frames);
    // Plane i: its normal direction e_i (towards the plane from the centre), two in-plane axes, the
    // plane-frame contact coordinates and the plane's position columns.
    let contact = |i: usize| [c.contacts[2 * i], c.contacts[2 * i + 1]];
    let planes: [PlaneSpec; 3] = [
        (
            -Vector3::x(),
            Vector3::y(),
            Vector3::z(),
            contact(0),
            c.planes[0],
        ),
        (
            Vector3::y(),
            Vector3::x(),
            Vector3::z(),
            contact(1),
            c.planes[1],
        ),
        (
            -Vector3::z(),
            Vector3::x(),
            Vector3::y(),
            contact(2),
            c.planes[2],
        ),
    ];
    let mut marks = Vec::new();
    for (_, a, b, contact, position) in &planes {
        let [u, v] = contact.map(|column| at_frames(plan, column, frames));
        let [dx, dy, dz] = position.map(|column| at_frames(plan, column, frames));
        // The material point of the plane where the contact was at the first frame.
        let start = a * u[0] + b * v[0];
        marks.push(
            (0..frames.len())
                .map(|k| Vector3::new(dx[k], dy[k], dz[k]) + start)
                .collect::<Vec<_>>(),
        );
    }
    let view = View::new();
    let mut scenes = Vec::with_capacity(frames.len());
    for k in 0..frames.len() {
        let centre = Vector3::new(x_o[k], y_o[k], z_o[k]);
        let mut behind = Vec::new();
        let mut ahead = Vec::new();
        for ((normal, a, b, _, _), mark) in planes.iter().zip(&marks) {
            let contact = centre + normal * radius;
            let mut items = view.patch(&contact, a, b, 1.3 * radius);
            let m = mark[k];
            let s = 0.15 * radius;
            items.push(item(
                Shape::Line {
                    from: view.project(&(m - a * s)),
                    to: view.project(&(m + a * s)),
                },
                PLANE_MARK,
            ));
            items.push(item(
                Shape::Line {
                    from: view.project(&(m - b * s)),
                    to: view.project(&(m + b * s)),
                },
                PLANE_MARK,
            ));
            items.push(item(
                Shape::Circle {
                    centre: view.project(&contact),
                    radius: 0.08 * radius,
                },
                CONTACT_STYLE,
            ));
            // Planes whose contact faces away from the viewer are behind the sphere.
            if normal.dot(&view.towards_viewer) < 0.0 {
                behind.extend(items);
            } else {
                ahead.extend(items);
            }
        }
        let mut scene = behind;
        scene.extend(view.sphere(&centre, radius, &omegas[k]));
        scene.extend(ahead);
        scenes.push(scene);
    }
    Ok(scenes)
}

/// The columns of a `special_hand` plan ([`SpecialHandColumns`], as many fingers as `plan.json`
/// has) and its object's surface.
///
/// # Errors
/// [`Error::Figure`] naming `plan.json` (no `fingers` list, no `object.radius`) or
/// `trajectory.csv` (a column missing or named twice).
pub(super) fn special_hand_columns(plan: &PlanFiles) -> Result<(SpecialHandColumns, Sphere)> {
    let radius = plan.require("object.radius")?;
    let fingers = (plan.lookup("fingers").and_then(|f| f.as_array())).filter(|f| !f.is_empty());
    let fingers = fingers.ok_or_else(|| Error::Figure {
        path: plan.dir.join("plan.json"),
        reason: "has no `fingers` list, which the special_hand pictures need".into(),
    })?;
    let columns = SpecialHandColumns::resolve(plan.trajectory.names(), &fingers.len());
    let columns = columns.map_err(|e| Error::Figure {
        path: plan.dir.join("trajectory.csv"),
        reason: e.to_string(),
    })?;
    Ok((columns, Sphere { radius }))
}

/// `special_hand`: the sphere, the spherical fingertips at $c_i + r (c_i - p_o)/R$, the contact points
/// and the contact forces.
fn special_hand(plan: &PlanFiles, frames: &[usize]) -> Result<Vec<Vec<Item>>> {
    let (columns, sphere) = special_hand_columns(plan)?;
    let radius = sphere.radius;
    let rows: Vec<&[f64]> = frames.iter().map(|&k| plan.trajectory.row(k)).collect();
    let forces: Vec<f64> = (rows.iter())
        .flat_map(|row| columns.fingers.iter().flat_map(|f| f.force.map(|c| row[c])))
        .collect();
    let scale = force_scale(&[forces], 0.9 * radius);
    let view = View::new();
    let mut scenes = Vec::with_capacity(frames.len());
    for row in rows {
        let centre = vector(row, columns.position[0]);
        let rotation = rpy_matrix(&vector(row, columns.angles[0]));
        let mut scene = view.sphere(&centre, radius, &rotation);
        for (n, finger) in columns.fingers.iter().enumerate() {
            // the hand file's tip radius when it has one; otherwise a quarter of the object's
            let tip_radius = plan.parameter(&format!("fingers[{n}].tip_radius"));
            let tip_radius = tip_radius.unwrap_or(0.25 * radius);
            let (c, _) = columns.contact_and_normal(row, n, &sphere);
            let outward = (c - centre).try_normalize(1e-12).unwrap_or_else(Vector3::z);
            let tip = c + outward * tip_radius;
            scene.push(Item {
                shape: Shape::Circle {
                    centre: view.project(&tip),
                    radius: tip_radius,
                },
                style: TIP_STYLES[n % TIP_STYLES.len()],
                opacity: if (tip - centre).dot(&view.towards_viewer) >= 0.0 {
                    1.0
                } else {
                    0.5
                },
            });
            scene.push(item(
                Shape::Circle {
                    centre: view.project(&c),
                    radius: 0.06 * radius,
                },
                CONTACT_STYLE,
            ));
            let f = vector(row, finger.force);
            scene.push(item(
                Shape::Line {
                    from: view.project(&c),
                    to: view.project(&(c + f * scale)),
                },
                FORCE_STYLE,
            ));
        }
        scenes.push(scene);
    }
    Ok(scenes)
}

/// Bounding box of every point of every frame, `(x0, y0, x1, y1)`.
fn bounds(scenes: &[Vec<Item>]) -> (f64, f64, f64, f64) {
    let mut b = (
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    );
    let mut add = |x: f64, y: f64, r: f64| {
        if x.is_finite() && y.is_finite() {
            b = (
                b.0.min(x - r),
                b.1.min(y - r),
                b.2.max(x + r),
                b.3.max(y + r),
            );
        }
    };
    for scene in scenes {
        for it in scene {
            match &it.shape {
                Shape::Circle { centre, radius } => add(centre.0, centre.1, *radius),
                Shape::Line { from, to } => {
                    add(from.0, from.1, 0.0);
                    add(to.0, to.1, 0.0);
                }
                Shape::Polyline(points) | Shape::Polygon(points) => {
                    for p in points {
                        add(p.0, p.1, 0.0);
                    }
                }
            }
        }
    }
    if !b.0.is_finite() {
        return (-1.0, -1.0, 1.0, 1.0);
    }
    b
}

/// Maps view coordinates (metres, y up) to pixels.
struct Screen {
    scale: f64,
    origin: (f64, f64),
}

impl Screen {
    fn fit(b: (f64, f64, f64, f64)) -> Screen {
        let (w, h) = (WIDTH as f64 - 2.0 * SIDE, BOTTOM - TOP);
        let (dx, dy) = ((b.2 - b.0).max(1e-12), (b.3 - b.1).max(1e-12));
        let scale = (w / dx).min(h / dy);
        let origin = (
            SIDE + 0.5 * (w - scale * dx) - scale * b.0,
            TOP + 0.5 * (h - scale * dy) + scale * b.3,
        );
        Screen { scale, origin }
    }

    fn x(&self, x: f64) -> String {
        number(self.origin.0 + self.scale * x)
    }

    fn y(&self, y: f64) -> String {
        number(self.origin.1 - self.scale * y)
    }

    fn points(&self, points: &[(f64, f64)]) -> String {
        let mut s = String::with_capacity(points.len() * 14);
        for (k, p) in points.iter().enumerate() {
            if k > 0 {
                s.push(' ');
            }
            let _ = write!(s, "{},{}", self.x(p.0), self.y(p.1));
        }
        s
    }
}

/// A pixel coordinate with two decimals (non-finite values are drawn at 0).
fn number(v: f64) -> String {
    if v.is_finite() {
        let s = format!("{v:.2}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        "0".into()
    }
}

/// An element's tag and its attributes `(name, value)`.
type Attributes = (&'static str, Vec<(&'static str, String)>);

/// The attributes of an item, by name, in pixels.
fn attributes(it: &Item, screen: &Screen) -> Attributes {
    let mut attrs = match &it.shape {
        Shape::Circle { centre, radius } => (
            "circle",
            vec![
                ("cx", screen.x(centre.0)),
                ("cy", screen.y(centre.1)),
                ("r", number(screen.scale * radius)),
            ],
        ),
        Shape::Line { from, to } => (
            "line",
            vec![
                ("x1", screen.x(from.0)),
                ("y1", screen.y(from.1)),
                ("x2", screen.x(to.0)),
                ("y2", screen.y(to.1)),
            ],
        ),
        Shape::Polyline(points) => ("polyline", vec![("points", screen.points(points))]),
        Shape::Polygon(points) => ("polygon", vec![("points", screen.points(points))]),
    };
    attrs.1.push(("opacity", number(it.opacity)));
    attrs
}

/// Escapes text for XML.
fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Writes the SVG document: every item once, animated attributes as SMIL `<animate>`.
fn write_svg(plan: &PlanFiles, times: &[f64], scenes: &[Vec<Item>], legend: &str) -> String {
    let screen = Screen::fit(bounds(scenes));
    let (t0, t1) = (times[0], times[times.len() - 1]);
    let span = (t1 - t0).max(f64::MIN_POSITIVE);
    // Playback: real time, but at least 4 s and at most 20 s per loop.
    let duration = span.clamp(4.0, 20.0);
    let key_times: String = times
        .iter()
        .enumerate()
        .map(|(k, t)| {
            if k == 0 {
                "0".to_string()
            } else if k == times.len() - 1 {
                "1".to_string()
            } else {
                format!("{:.6}", (t - t0) / span)
            }
        })
        .collect::<Vec<_>>()
        .join(";");
    let mut svg = String::with_capacity(256 * 1024);
    let _ = write!(
        svg,
        r##"<?xml version="1.0" encoding="UTF-8"?>
<svg xmlns="http://www.w3.org/2000/svg" width="{WIDTH}" height="{HEIGHT}" viewBox="0 0 {WIDTH} {HEIGHT}" font-family="DejaVu Sans, Verdana, sans-serif">
<title>flathand: {structure} plan, t = {t0} … {t1} s</title>
<defs><marker id="arrow" viewBox="0 0 10 10" refX="9" refY="5" markerWidth="5" markerHeight="5" orient="auto-start-reverse"><path d="M0,0 L10,5 L0,10 z" fill="#c80000"/></marker></defs>
<rect x="0" y="0" width="{WIDTH}" height="{HEIGHT}" fill="#ffffff"/>
<text x="{cx}" y="30" font-size="20" text-anchor="middle">flathand — {structure}, t = {t0} … {t1} s</text>
"##,
        structure = escape(&plan.structure),
        cx = WIDTH / 2,
    );
    let frames: Vec<Vec<Attributes>> = scenes
        .iter()
        .map(|scene| scene.iter().map(|it| attributes(it, &screen)).collect())
        .collect();
    for (index, it) in scenes[0].iter().enumerate() {
        let (tag, first) = &frames[0][index];
        let mut statics = String::new();
        let mut animations = String::new();
        for (a, (name, value)) in first.iter().enumerate() {
            let changes = frames.iter().any(|f| f[index].1[a].1 != *value);
            if changes {
                let values: Vec<&str> = frames.iter().map(|f| f[index].1[a].1.as_str()).collect();
                let _ = write!(
                    animations,
                    r#"<animate attributeName="{name}" dur="{duration}s" repeatCount="indefinite" calcMode="linear" keyTimes="{key_times}" values="{}"/>"#,
                    values.join(";")
                );
            }
            let _ = write!(statics, r#" {name}="{value}""#);
        }
        if animations.is_empty() {
            let _ = writeln!(svg, "<{tag}{statics} {}/>", it.style);
        } else {
            let _ = writeln!(svg, "<{tag}{statics} {}>{animations}</{tag}>", it.style);
        }
    }
    // The clock: a bar that fills over the plan, with its end times.
    let (bar_x, bar_y, bar_w) = (
        SIDE + 60.0,
        BOTTOM + 22.0,
        WIDTH as f64 - 2.0 * SIDE - 120.0,
    );
    let _ = write!(
        svg,
        r##"<text x="{SIDE}" y="{ty}" font-size="14">t = {t0} s</text>
<text x="{tx}" y="{ty}" font-size="14" text-anchor="end">{t1} s</text>
<rect x="{bar_x}" y="{bar_y}" width="{bar_w}" height="10" fill="none" stroke="#555555"/>
<rect x="{bar_x}" y="{bar_y}" width="0" height="10" fill="#21468c"><animate attributeName="width" dur="{duration}s" repeatCount="indefinite" calcMode="linear" keyTimes="{key_times}" values="{widths}"/></rect>
<text x="{SIDE}" y="{ly}" font-size="13" fill="#333333">{legend1}</text>
<text x="{SIDE}" y="{ly2}" font-size="13" fill="#333333">{legend2} Loop: {duration} s for {span} s of motion.</text>
</svg>
"##,
        ty = bar_y + 10.0,
        tx = WIDTH as f64 - SIDE,
        ly = bar_y + 40.0,
        ly2 = bar_y + 58.0,
        widths = times
            .iter()
            .map(|t| number(bar_w * (t - t0) / span))
            .collect::<Vec<_>>()
            .join(";"),
        legend1 = escape(split_legend(legend).0),
        legend2 = escape(split_legend(legend).1),
        span = number(span),
    );
    svg
}

/// Splits the legend into two lines at the word boundary nearest its middle.
fn split_legend(legend: &str) -> (&str, &str) {
    let middle = legend.len() / 2;
    let cut = legend
        .char_indices()
        .filter(|(_, c)| *c == ' ')
        .map(|(i, _)| i)
        .min_by_key(|i| i.abs_diff(middle))
        .unwrap_or(legend.len());
    (&legend[..cut], legend[cut..].trim_start())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_cover_both_ends() {
        assert_eq!(frame_rows(2), vec![0, 1]);
        let f = frame_rows(1001);
        assert_eq!(f.len(), MAX_FRAMES);
        assert_eq!((f[0], f[f.len() - 1]), (0, 1000));
    }

    #[test]
    fn view_axes_are_orthonormal() {
        let v = View::new();
        assert!((v.right.norm() - 1.0).abs() < 1e-12 && (v.up.norm() - 1.0).abs() < 1e-12);
        assert!(v.right.dot(&v.up).abs() < 1e-12 && v.up.z > 0.0);
    }
}
