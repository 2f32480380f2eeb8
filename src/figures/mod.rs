//! Pictures of a plan: the layouts of the paper's figures, the joint torques, and an animation.
//!
//! Everything here reads a *plan directory* — the files of the output contract (`docs/output-contract.md`):
//! `trajectory.csv` for the samples and `plan.json` for the structure's name and its geometry (object
//! radius, fingertip radii, finger spacing). The columns are read through the structures' typed
//! schemas ([`crate::schema`]: `PlanarDiscColumns`, `SpherePlaneColumns`, `ThreePlanesColumns`,
//! `SpecialHandColumns`), so a plan written by any tool that follows the contract can be drawn, a
//! missing column is an error naming it, and no column name is spelled here. The forces and torques
//! of the structures with fingers are [`Dynamics`]; the number of fingers of a special hand is that
//! of its `fingers` list.
//!
//! | structure | figures (seed 003) |
//! | --- | --- |
//! | `planar_disc` | Figure 8: snapshots of the configuration (disc, fingertips, contact points, finger joints (40)) and the contact-force components $f_{ix}, f_{iz}$ with their sum |
//! | `sphere_plane` | Figure 9: the RPY angles $(\varphi, \theta, \psi)$ of (79) and the contact point's path $(x_C, y_C)$ on the plane |
//! | `sphere_three_planes` | Figure 10: the RPY angles; Figure 11: the contact points in the three planes' frames, (15) |
//! | `special_hand` | Figure 12: the contact-force components; Figure 13: the cosines between $f_i$ and the inward normals $n_i$, constraint (25) |
//! | every plan with joint torques | the joint torques (forces for prismatic joints, N; torques for revolute ones, N·m) |
//!
//! [`render_at`] draws a figure once as SVG with `plotters` (at 4 times its layout, so that curves are
//! placed on a quarter of a layout pixel) and converts it: PNG rendered
//! anti-aliased by `resvg` at any resolution, PDF by `svg2pdf` (text as outlines). Text is DejaVu
//! Sans embedded in the library; no system font is read. [`plot_directory_with`] writes every figure
//! of a plan in the chosen formats. [`animation_svg`] builds one self-contained SVG file with SMIL
//! animation of the whole plan (see [`animate`]).

pub mod animate;
mod draw;

pub use animate::{animate_directory, animation_svg};

use crate::output::read_csv;
use crate::plan::Table;
use crate::schema::{Column, Schema};
use crate::{Error, Result};
use std::path::{Path, PathBuf};

/// The DejaVu Sans font (Bitstream Vera licence, `assets/fonts/LICENSE-DejaVu.txt`), registered with
/// plotters as `sans-serif` so that bitmap text needs no system font.
const FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// Registers [`FONT`] with plotters once per process.
fn register_font() -> Result<()> {
    static REGISTERED: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font("sans-serif", plotters::style::FontStyle::Normal, FONT)
            .is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(Error::Figure {
            path: PathBuf::from("assets/fonts/DejaVuSans.ttf"),
            reason: "the embedded font cannot be read".into(),
        })
    }
}

/// The files of a plan directory that the pictures need: the structure, its resolved parameters and
/// the trajectory.
#[derive(Debug, Clone)]
pub struct PlanFiles {
    /// Where the plan was read from (used in error messages).
    pub dir: PathBuf,
    /// The structure's name, `structure` of `plan.json` (`planar_disc`, …).
    pub structure: String,
    /// The whole of `plan.json`: the hand description as resolved.
    pub parameters: serde_json::Value,
    /// The samples of `trajectory.csv`.
    pub trajectory: Table,
}

impl PlanFiles {
    /// Reads `trajectory.csv` and `plan.json` of the plan directory `dir`.
    ///
    /// # Errors
    /// [`Error::Figure`] when `dir` is not a directory or lacks one of the files, or when `plan.json`
    /// is not JSON with a `structure` string; [`Error::Read`] when `trajectory.csv` does not parse.
    pub fn read(dir: &Path) -> Result<PlanFiles> {
        if !dir.is_dir() {
            return Err(Error::Figure {
                path: dir.to_path_buf(),
                reason:
                    "is not a plan directory (write one with `flathand plan HAND.toml --out DIR`)"
                        .into(),
            });
        }
        for file in ["trajectory.csv", "plan.json"] {
            if !dir.join(file).is_file() {
                return Err(Error::Figure {
                    path: dir.to_path_buf(),
                    reason: format!(
                        "is not a plan directory: `{file}` is missing (write one with \
                         `flathand plan HAND.toml --out DIR`)"
                    ),
                });
            }
        }
        let json_path = dir.join("plan.json");
        let text = std::fs::read_to_string(&json_path).map_err(|source| Error::Read {
            path: json_path.clone(),
            source,
        })?;
        let parameters: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| Error::Figure {
                path: json_path.clone(),
                reason: format!("is not valid JSON: {e}"),
            })?;
        let trajectory = read_csv(&dir.join("trajectory.csv"))?;
        PlanFiles::new(dir, parameters, trajectory)
    }

    /// A plan from its parts (e.g. a synthetic table with the contract's columns); `dir` only names it
    /// in error messages.
    ///
    /// # Errors
    /// [`Error::Figure`] when `parameters` has no `structure` string or the table has no `t` column or
    /// fewer than two rows.
    pub fn new(dir: &Path, parameters: serde_json::Value, trajectory: Table) -> Result<PlanFiles> {
        let structure = parameters
            .get("structure")
            .and_then(serde_json::Value::as_str)
            .ok_or_else(|| Error::Figure {
                path: dir.join("plan.json"),
                reason: "has no `structure` string".into(),
            })?
            .to_string();
        let plan = PlanFiles {
            dir: dir.to_path_buf(),
            structure,
            parameters,
            trajectory,
        };
        plan.column("t")?;
        if plan.trajectory.rows() < 2 {
            return Err(plan.trajectory_error(format!(
                "has {} rows; a picture needs at least two samples",
                plan.trajectory.rows()
            )));
        }
        plan.check_values()?;
        Ok(plan)
    }

    /// Refuses what no plan flathand writes and no picture can draw: a non-finite value in the
    /// trajectory (naming the column and the row, 1-based after the header), and an object radius,
    /// fingertip radius or finger spacing in `plan.json` that is not a positive number.
    fn check_values(&self) -> Result<()> {
        let names = self.trajectory.names();
        for row in 0..self.trajectory.rows() {
            let values = self.trajectory.row(row);
            if let Some(j) = values.iter().position(|v| !v.is_finite()) {
                return Err(self.trajectory_error(format!(
                    "has the non-finite value {} in column `{}`, row {}; a plan's values are \
                     finite numbers",
                    values[j],
                    names[j],
                    row + 1
                )));
            }
        }
        let fingers = self
            .parameters
            .get("fingers")
            .and_then(serde_json::Value::as_array)
            .map_or(0, Vec::len);
        let sizes = [
            "object.radius".to_string(),
            "hand.finger_spacing".to_string(),
        ]
        .into_iter()
        .chain((0..fingers).map(|i| format!("fingers[{i}].tip_radius")));
        for path in sizes {
            let Some(value) = self.lookup(&path) else {
                continue;
            };
            match value.as_f64() {
                Some(v) if v.is_finite() && v > 0.0 => {}
                _ => {
                    return Err(Error::Figure {
                        path: self.dir.join("plan.json"),
                        reason: format!(
                            "has `{path}` = {}, which must be a positive number of metres",
                            crate::error::one_line(
                                &value.to_string(),
                                crate::error::MAX_VALUE_CHARS
                            )
                        ),
                    })
                }
            }
        }
        Ok(())
    }

    /// The JSON value at the dotted `path` of `plan.json`, if present.
    fn lookup(&self, path: &str) -> Option<&serde_json::Value> {
        let mut value = &self.parameters;
        for part in path.split('.') {
            let (key, index) = match part.split_once('[') {
                Some((key, rest)) => (key, rest.trim_end_matches(']').parse::<usize>().ok()),
                None => (part, None),
            };
            value = value.get(key)?;
            if let Some(i) = index {
                value = value.get(i)?;
            }
        }
        Some(value)
    }

    /// The column `name` of the trajectory.
    ///
    /// # Errors
    /// [`Error::Figure`] naming `trajectory.csv` and the column when it is absent.
    pub fn column(&self, name: &str) -> Result<Vec<f64>> {
        self.trajectory.column(name).ok_or_else(|| {
            self.trajectory_error(format!(
                "has no column `{name}`, which the {} pictures need",
                self.structure
            ))
        })
    }

    /// The columns of the trajectory by a structure's [`Schema`] (docs/output-contract.md).
    ///
    /// # Errors
    /// [`Error::Figure`] naming `trajectory.csv` and the first column the schema needs that is
    /// missing or duplicated.
    pub fn schema<S: Schema>(&self, shape: &S::Shape) -> Result<S> {
        S::resolve(self.trajectory.names(), shape).map_err(|e| match e {
            Error::Column { column, reason } => self.trajectory_error(format!(
                "column `{column}` {reason}; the {} pictures read it",
                self.structure
            )),
            other => other,
        })
    }

    /// The sample times, seconds.
    pub fn times(&self) -> Result<Vec<f64>> {
        self.column("t")
    }

    /// The numeric parameter at the dotted `path` of `plan.json` (`object.radius`,
    /// `fingers[1].tip_radius`), or `None` when absent or not a number.
    pub fn parameter(&self, path: &str) -> Option<f64> {
        self.lookup(path)?.as_f64()
    }

    /// The numeric parameter at `path`, required.
    ///
    /// # Errors
    /// [`Error::Figure`] naming `plan.json` and the parameter.
    pub fn require(&self, path: &str) -> Result<f64> {
        self.parameter(path).ok_or_else(|| Error::Figure {
            path: self.dir.join("plan.json"),
            reason: format!(
                "has no number `{path}`, which the {} pictures need",
                self.structure
            ),
        })
    }

    /// The number of entries of the `fingers` list of `plan.json` (0 when there is none).
    pub fn finger_count(&self) -> usize {
        finger_count(&self.parameters)
    }

    /// The friction coefficient μ of a plan whose forces were chosen in friction cones
    /// (`forces.method = "friction_cone"` in `plan.json`), else `None`.
    pub fn friction(&self) -> Option<f64> {
        let method = self.lookup("forces.method")?.as_str()?;
        (method == "friction_cone")
            .then(|| self.parameter("forces.friction"))
            .flatten()
    }

    /// The inward unit normal $n_i$ of every finger's contact at every sample (`normals[i][row]`),
    /// in the base frame (the planar disc's in its xz-plane, y = 0): the structure's normal columns
    /// where the table has them, else recomputed from the pose and the contact coordinates.
    ///
    /// # Errors
    /// [`Error::Figure`] for a structure without contacts of fingers, or a column or parameter
    /// the recomputation needs.
    pub fn contact_normals(&self) -> Result<Vec<Vec<nalgebra::Vector3<f64>>>> {
        use crate::structures::planar_disc::PlanarDiscColumns;
        use crate::structures::Registered;
        use crate::structures::{planar_disc::PlanarDiscHand, special_hand::SpecialHand};
        use nalgebra::Vector3;
        let table = &self.trajectory;
        match self.structure.as_str() {
            PlanarDiscHand::NAME => {
                let c: PlanarDiscColumns = self.schema(&())?;
                let radius = self.require("object.radius")?;
                let contacts = planar_contacts(self, &c, radius);
                let [x_o, z_o, _] = c.pose[0].map(|column| table.values(column));
                Ok((0..2)
                    .map(|i| {
                        (0..table.rows())
                            .map(|row| match c.normals {
                                Some(n) => Vector3::new(
                                    table.value(row, n[i][0]),
                                    0.0,
                                    table.value(row, n[i][1]),
                                ),
                                None => {
                                    let d = Vector3::new(
                                        x_o[row] - contacts[i].0[row],
                                        0.0,
                                        z_o[row] - contacts[i].1[row],
                                    );
                                    d / d.norm().max(f64::MIN_POSITIVE)
                                }
                            })
                            .collect()
                    })
                    .collect())
            }
            SpecialHand::NAME => {
                let (columns, sphere) = animate::special_hand_columns(self)?;
                Ok((0..columns.fingers.len())
                    .map(|i| {
                        (0..table.rows())
                            .map(|row| columns.contact_and_normal(table.row(row), i, &sphere).1)
                            .collect()
                    })
                    .collect())
            }
            other => Err(Error::Figure {
                path: self.dir.join("plan.json"),
                reason: format!("names the structure {other}, which has no finger contacts"),
            }),
        }
    }

    /// The contact forces and joint torques of the plan by its structure's schema (see
    /// [`dynamics`]).
    ///
    /// # Errors
    /// [`Error::Figure`] naming `trajectory.csv` and the first column of the schema that is missing
    /// or duplicated.
    pub fn dynamics(&self) -> Result<Option<Dynamics>> {
        dynamics(&self.structure, &self.parameters, self.trajectory.names()).map_err(|e| match e {
            Error::Column { column, reason } => self.trajectory_error(format!(
                "column `{column}` {reason}; the {} pictures read it",
                self.structure
            )),
            other => other,
        })
    }

    fn trajectory_error(&self, reason: String) -> Error {
        Error::Figure {
            path: self.dir.join("trajectory.csv"),
            reason,
        }
    }
}

/// The contact points $(x, z)$ of the planar disc's two fingers at every sample: the `c{i}_*`
/// columns where the table has them, else the derived columns recomputed from the pose and the
/// contact angles, $c_i = p_o + R\,(\cos(\xi_i - \varphi_o), \sin(\xi_i - \varphi_o))$ (Example 5).
pub(crate) fn planar_contacts(
    plan: &PlanFiles,
    c: &crate::structures::planar_disc::PlanarDiscColumns,
    radius: f64,
) -> [(Vec<f64>, Vec<f64>); 2] {
    let table = &plan.trajectory;
    std::array::from_fn(|i| match c.contact_points {
        Some(points) => (table.values(points[i][0]), table.values(points[i][1])),
        None => {
            let [x_o, z_o, phi] = c.pose[0].map(|column| table.values(column));
            let xi = table.values(c.contact_angles[i]);
            let alpha: Vec<f64> = xi.iter().zip(&phi).map(|(x, p)| x - p).collect();
            (
                x_o.iter()
                    .zip(&alpha)
                    .map(|(x, a)| x + radius * a.cos())
                    .collect(),
                z_o.iter()
                    .zip(&alpha)
                    .map(|(z, a)| z + radius * a.sin())
                    .collect(),
            )
        }
    })
}

/// The number of entries of the `fingers` list of a `plan.json` value (0 when there is none).
fn finger_count(parameters: &serde_json::Value) -> usize {
    parameters
        .get("fingers")
        .and_then(serde_json::Value::as_array)
        .map_or(0, Vec::len)
}

/// What a finger joint is, and so the unit of its generalised force.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum JointKind {
    /// A prismatic joint: its generalised force is a force, N.
    Prismatic,
    /// A revolute joint (the rollers of the special-morphology hand's fingertips): a torque, N·m.
    Revolute,
}

impl JointKind {
    /// The SI unit of the joint's generalised force: `N` or `N·m`.
    pub fn unit(self) -> &'static str {
        match self {
            JointKind::Prismatic => "N",
            JointKind::Revolute => "N·m",
        }
    }
}

/// Joint `j` (1-based) of every finger of a structure, as the force and torque pictures and the
/// report read it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct JointColumns {
    /// The joint's number j, 1-based as in the `tau{i}_{j}` columns.
    pub number: usize,
    /// Prismatic or revolute.
    pub kind: JointKind,
    /// What the joint moves, in words (`prismatic, along z`).
    pub description: &'static str,
    /// The generalised force $\tau_{ij}$ of each finger i (finger 1 first).
    pub torques: Vec<Column>,
}

/// The dynamic columns of a structure with fingers: time, contact forces and joint torques, resolved
/// through the structure's schema ([`crate::structures::planar_disc::PlanarDiscColumns`],
/// [`crate::structures::special_hand::columns::SpecialHandColumns`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Dynamics {
    /// Time, s.
    pub t: Column,
    /// The names of the force components in the base frame (`x`, `z` for the planar disc).
    pub axes: &'static [&'static str],
    /// `forces[i][a]`: component `axes[a]` of the force of finger i on the object, N.
    pub forces: Vec<Vec<Column>>,
    /// The joints, joint 1 first.
    pub joints: Vec<JointColumns>,
}

/// The [`Dynamics`] of a trajectory whose header is `names`, of the structure `structure` with the
/// parameters `parameters` (`plan.json`; the special hand's number of fingers is the length of its
/// `fingers` list); `None` for a structure without contact forces (the spheres on planes).
///
/// # Errors
/// [`Error::Column`] naming the first column of the schema that is missing or duplicated;
/// [`Error::Figure`] for a special hand without a `fingers` list.
pub fn dynamics(
    structure: &str,
    parameters: &serde_json::Value,
    names: &[String],
) -> Result<Option<Dynamics>> {
    use crate::structures::planar_disc::PlanarDiscColumns;
    use crate::structures::special_hand::columns::SpecialHandColumns;
    use crate::structures::special_hand::SpecialHand;
    use crate::structures::{planar_disc::PlanarDiscHand, Registered};
    if structure == PlanarDiscHand::NAME {
        let c = PlanarDiscColumns::resolve(names, &())?;
        // (40): finger i's joint 1 is its vertical rail, joint 2 its horizontal arm
        let descriptions = ["prismatic, vertical rail", "prismatic, horizontal arm"];
        return Ok(Some(Dynamics {
            t: c.t,
            axes: &["x", "z"],
            forces: c.contact_forces.iter().map(|f| f.to_vec()).collect(),
            joints: (0..2)
                .map(|j| JointColumns {
                    number: j + 1,
                    kind: JointKind::Prismatic,
                    description: descriptions[j],
                    torques: c.torques.iter().map(|finger| finger[j]).collect(),
                })
                .collect(),
        }));
    }
    if structure == SpecialHand::NAME {
        let fingers = finger_count(parameters);
        if fingers == 0 {
            return Err(Error::Figure {
                path: PathBuf::from("plan.json"),
                reason: "has no `fingers` list, which the special_hand pictures need".into(),
            });
        }
        let c = SpecialHandColumns::resolve(names, &fingers)?;
        // docs/output-contract.md: q_i1..q_i3 prismatic along z, y, x; q_i4, q_i5 the roller angles
        let joints = [
            (JointKind::Prismatic, "prismatic, along z"),
            (JointKind::Prismatic, "prismatic, along y"),
            (JointKind::Prismatic, "prismatic, along x"),
            (JointKind::Revolute, "roller, first angle"),
            (JointKind::Revolute, "roller, second angle"),
        ];
        return Ok(Some(Dynamics {
            t: c.t,
            axes: &["x", "y", "z"],
            forces: c.fingers.iter().map(|f| f.force.to_vec()).collect(),
            joints: joints
                .into_iter()
                .enumerate()
                .map(|(j, (kind, description))| JointColumns {
                    number: j + 1,
                    kind,
                    description,
                    torques: c.fingers.iter().map(|f| f.torques[j]).collect(),
                })
                .collect(),
        }));
    }
    Ok(None)
}

/// The largest $\lvert\tau_{ij}\rvert$ of one joint of one finger along a plan (`report.json`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PeakTorque {
    /// The column, `tau{i}_{j}`.
    pub column: String,
    /// Finger i, 1-based.
    pub finger: usize,
    /// Joint j, 1-based.
    pub joint: usize,
    /// Prismatic (a force) or revolute (a torque).
    pub kind: JointKind,
    /// `N` or `N·m`.
    pub unit: &'static str,
    /// $\max_t \lvert\tau_{ij}(t)\rvert$ over the samples, in `unit`.
    pub peak: f64,
    /// The time of the peak, s.
    pub at_time: f64,
}

/// The peak $\lvert\tau_{ij}\rvert$ of every joint of every finger of `table` (finger by finger,
/// joint by joint), or an empty list for a structure without torques.
///
/// # Errors
/// As [`dynamics`].
pub fn peak_torques(
    structure: &str,
    parameters: &serde_json::Value,
    table: &Table,
) -> Result<Vec<PeakTorque>> {
    let Some(d) = dynamics(structure, parameters, table.names())? else {
        return Ok(Vec::new());
    };
    let fingers = d.joints.first().map_or(0, |j| j.torques.len());
    let mut peaks = Vec::new();
    for finger in 0..fingers {
        for joint in &d.joints {
            let column = joint.torques[finger];
            let (mut peak, mut at_time) = (0.0_f64, table.value(0, d.t));
            for row in 0..table.rows() {
                let v = table.value(row, column).abs();
                if v > peak {
                    (peak, at_time) = (v, table.value(row, d.t));
                }
            }
            peaks.push(PeakTorque {
                column: table.names()[column.index()].clone(),
                finger: finger + 1,
                joint: joint.number,
                kind: joint.kind,
                unit: joint.kind.unit(),
                peak,
                at_time,
            });
        }
    }
    Ok(peaks)
}

/// One picture of a plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FigureKind {
    /// Figure 8, left: snapshots of the planar disc and its fingers.
    PlanarConfigurations,
    /// Figures 8 (right) and 12: each component of the contact forces, every finger and their sum.
    ContactForces,
    /// Figure 9: the RPY angles and the contact point's path on the plane.
    SpherePlane,
    /// Figure 10: the RPY angles of the sphere.
    Orientation,
    /// Figure 11: the contact points in the frames of the three planes.
    PlaneContacts,
    /// Figure 13: cosines between the contact forces and the inward normals.
    ForceNormalCosines,
    /// The joint torques: one panel per joint, every finger in it.
    Torques,
    /// The friction use $\lVert f_{i,t}\rVert/(\mu f_i\cdot n_i)$ of every contact, for plans whose
    /// forces lie in friction cones.
    FrictionUse,
}

/// A figure to render: its file stem, what it shows and its size.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Figure {
    /// What is drawn.
    pub kind: FigureKind,
    /// File stem: the figure is written as `{name}.png`, `{name}.svg`, `{name}.pdf`.
    pub name: &'static str,
    /// The title drawn above the panels: what is shown, in words.
    pub title: &'static str,
    /// One sentence for a caption: the paper's figure and equation numbers and what to see.
    pub caption: &'static str,
    /// Width of the layout, CSS pixels (1/96 inch): the SVG's width, the PDF's at 0.75 pt each,
    /// the PNG's at 96 dpi.
    pub width: u32,
    /// Height of the layout, CSS pixels.
    pub height: u32,
}

impl Figure {
    /// The same figure laid out `width` pixels wide, its height scaled in proportion (text keeps
    /// its size, so a narrower figure has relatively larger text, as a column of a paper wants).
    pub fn with_width(&self, width: u32) -> Figure {
        let height = (f64::from(self.height) * f64::from(width) / f64::from(self.width)).round();
        Figure {
            width,
            height: (height as u32).max(1),
            ..self.clone()
        }
    }

    /// The size in pixels of the PNG at `dpi` dots per inch (the layout is at 96).
    pub fn pixels(&self, dpi: f64) -> (u32, u32) {
        let scale = dpi / CSS_DPI;
        let px = |v: u32| ((f64::from(v) * scale).round() as u32).max(1);
        (px(self.width), px(self.height))
    }
}

/// Output format of a figure.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// PNG, 8-bit RGB, anti-aliased (the SVG rendered by `resvg`).
    Png,
    /// SVG 1.1 text (plotters' SVG backend).
    Svg,
    /// PDF with vector paths and embedded text (the SVG converted by `svg2pdf`).
    Pdf,
}

impl Format {
    /// Every format, in the order `--format` lists them.
    pub const ALL: [Format; 3] = [Format::Png, Format::Svg, Format::Pdf];

    /// The file extension, also the format's name on the command line.
    pub fn extension(self) -> &'static str {
        match self {
            Format::Png => "png",
            Format::Svg => "svg",
            Format::Pdf => "pdf",
        }
    }

    /// The format called `name` (`png`, `svg`, `pdf`; case-insensitive).
    pub fn from_name(name: &str) -> Option<Format> {
        Format::ALL
            .into_iter()
            .find(|f| f.extension().eq_ignore_ascii_case(name.trim()))
    }
}

/// How [`plot_directory_with`] renders: the formats, the layout width and the PNG resolution.
#[derive(Debug, Clone, PartialEq)]
pub struct PlotOptions {
    /// The formats to write, each figure once per format.
    pub formats: Vec<Format>,
    /// Lay every figure out this many pixels wide ([`Figure::with_width`]); `None` keeps each
    /// figure's own width.
    pub width: Option<u32>,
    /// PNG resolution, dots per inch (96: one pixel per layout pixel).
    pub dpi: f64,
}

impl Default for PlotOptions {
    /// PNG and SVG at each figure's own width, 96 dpi.
    fn default() -> Self {
        PlotOptions {
            formats: vec![Format::Png, Format::Svg],
            width: None,
            dpi: CSS_DPI,
        }
    }
}

impl PlotOptions {
    /// Checks the width and the resolution: a width of 200 to 10,000 pixels and 24 to 1,200 dpi,
    /// and a PNG of at most 100 megapixels.
    ///
    /// # Errors
    /// [`Error::InvalidField`] naming `--width` or `--dpi` and the reason.
    pub fn validate(&self) -> Result<()> {
        let invalid = |field: &str, reason: String| Error::InvalidField {
            field: field.to_string(),
            reason,
        };
        if let Some(width) = self.width {
            if !(MIN_WIDTH..=MAX_WIDTH).contains(&width) {
                return Err(invalid(
                    "--width",
                    format!("is {width}; a figure is {MIN_WIDTH} to {MAX_WIDTH} pixels wide"),
                ));
            }
        }
        if !(self.dpi.is_finite() && (24.0..=1200.0).contains(&self.dpi)) {
            return Err(invalid(
                "--dpi",
                format!(
                    "is {}; the resolution is 24 to 1200 dots per inch",
                    self.dpi
                ),
            ));
        }
        if self.formats.is_empty() {
            return Err(invalid(
                "--format",
                "names no format (png, svg, pdf)".into(),
            ));
        }
        Ok(())
    }
}

/// CSS pixels per inch: the resolution of the layout.
const CSS_DPI: f64 = 96.0;
/// Smallest and largest layout width, pixels.
const MIN_WIDTH: u32 = 200;
const MAX_WIDTH: u32 = 10_000;
/// Largest PNG, pixels.
const MAX_PIXELS: u64 = 100_000_000;

/// Height of one row of panels (chart and legend), pixels.
const PANEL_HEIGHT: u32 = 400;
/// Height of the figure's title, pixels.
const TITLE_HEIGHT: u32 = 44;
/// Width of one time panel, pixels.
const PANEL_WIDTH: u32 = 470;

/// Columns of a grid of `panels` panels: one row up to three, two columns for four, then three.
pub(crate) fn grid_columns(panels: usize) -> usize {
    match panels {
        0..=3 => panels.max(1),
        4 => 2,
        _ => 3,
    }
}

/// Width and height of a grid of `panels` time panels.
fn grid_size(panels: usize) -> (u32, u32) {
    let columns = grid_columns(panels);
    let rows = panels.div_ceil(columns).max(1);
    (
        PANEL_WIDTH * columns as u32,
        PANEL_HEIGHT * rows as u32 + TITLE_HEIGHT,
    )
}

/// The figures of a plan: those of its structure's paper figures ([`crate::structures::Registered::figures`]),
/// then the torques when the plan has joint torques.
///
/// # Errors
/// [`Error::Figure`] for a structure flathand does not know how to draw.
pub fn figures(plan: &PlanFiles) -> Result<Vec<Figure>> {
    let entry = crate::structures::find(&plan.structure).ok_or_else(|| Error::Figure {
        path: plan.dir.join("plan.json"),
        reason: format!(
            "names the structure \"{}\", which flathand cannot draw; it draws {}",
            crate::error::one_line(&plan.structure, crate::error::MAX_VALUE_CHARS),
            crate::structures::names()
        ),
    })?;
    let mut list = (entry.figures)(plan);
    if let Ok(Some(dynamics)) = plan.dynamics() {
        let (width, height) = grid_size(dynamics.joints.len());
        list.push(Figure {
            kind: FigureKind::Torques,
            name: "torques",
            title: "Generalised forces of the finger joints",
            caption: "The joint torques of (42) (the forces of prismatic joints in N, the torques \
                      of the rollers in N·m), one panel per joint with every finger in it.",
            width,
            height,
        });
    }
    if plan.friction().is_some() && matches!(plan.dynamics(), Ok(Some(_))) {
        list.push(Figure {
            kind: FigureKind::FrictionUse,
            name: "friction_use",
            title: "Friction use of each contact",
            caption: "How much of its friction cone each contact uses, |f_t| / (μ f·n), with the \
                      limit 1 of the cone |f_t| ≤ μ f·n that the friction-cone forces respect.",
            width: 800,
            height: PANEL_HEIGHT + TITLE_HEIGHT + 40,
        });
    }
    Ok(list)
}

/// The number of force components of the plan's structure (for the size of a force figure).
fn force_axes(plan: &PlanFiles) -> usize {
    match plan.dynamics() {
        Ok(Some(d)) => d.axes.len(),
        _ => 3,
    }
}

/// The planar disc's figures: Figure 8.
pub fn planar_disc_figures(plan: &PlanFiles) -> Vec<Figure> {
    let (width, height) = grid_size(force_axes(plan));
    vec![
        Figure {
            kind: FigureKind::PlanarConfigurations,
            name: "figure8_configurations",
            title: "The disc and the two fingers along the plan",
            caption:
                "Figure 8 of the paper: six snapshots of the disc (with a material diameter), \
                      the fingertips on their rails and arms (40) and the contact points.",
            width: 1260,
            height: 2 * PANEL_HEIGHT + TITLE_HEIGHT,
        },
        Figure {
            kind: FigureKind::ContactForces,
            name: "figure8_forces",
            title: "Contact forces of the fingers on the disc",
            caption: "Figure 8 of the paper: each component of the contact forces f_i (73)–(74), \
                      one curve per finger, and their sum Σ f_i = m p̈ + m g.",
            width,
            height,
        },
    ]
}

/// The sphere on a plane's figure: Figure 9.
pub fn sphere_plane_figures(_: &PlanFiles) -> Vec<Figure> {
    vec![Figure {
        kind: FigureKind::SpherePlane,
        name: "figure9_orientation_and_contact",
        title: "Orientation of the sphere and its contact point on the plane",
        caption: "Figure 9 of the paper: the RPY angles (79) of the sphere and the path of the \
                  contact point on the plane, an integral variable (Remark 6).",
        width: 1100,
        height: PANEL_HEIGHT + TITLE_HEIGHT + 40,
    }]
}

/// The sphere between three planes' figures: Figures 10 and 11.
pub fn sphere_three_planes_figures(_: &PlanFiles) -> Vec<Figure> {
    vec![
        Figure {
            kind: FigureKind::Orientation,
            name: "figure10_orientation",
            title: "Orientation of the sphere between the three planes",
            caption: "Figure 10 of the paper: the RPY angles (79) of the sphere.",
            width: 800,
            height: PANEL_HEIGHT + TITLE_HEIGHT + 40,
        },
        Figure {
            kind: FigureKind::PlaneContacts,
            name: "figure11_contact_points",
            title: "Contact points of the sphere in the three planes",
            caption: "Figure 11 of the paper: the path of the contact point in the frame of each \
                      plane, (15).",
            width: 1380,
            height: PANEL_HEIGHT + TITLE_HEIGHT + 40,
        },
    ]
}

/// The special hand's figures: Figures 12 and 13.
pub fn special_hand_figures(plan: &PlanFiles) -> Vec<Figure> {
    let (width, height) = grid_size(force_axes(plan));
    vec![
        Figure {
            kind: FigureKind::ContactForces,
            name: "figure12_forces",
            title: "Contact forces of the fingertips on the sphere",
            caption: "Figure 12 of the paper: each component of the contact forces f_i, one curve \
                      per finger, and the net force Σ f_i.",
            width,
            height,
        },
        Figure {
            kind: FigureKind::ForceNormalCosines,
            name: "figure13_force_normal_cosines",
            title: "Cosine of each contact force with the inward normal",
            caption: "Figure 13 of the paper: cos∠(f_i, n_i); the finger pushes, constraint (25), \
                      where it is positive.",
            width: 800,
            height: PANEL_HEIGHT + TITLE_HEIGHT + 40,
        },
    ]
}

/// Renders one figure of a plan into memory at 96 dpi: PNG bytes, SVG text (as bytes) or PDF bytes.
///
/// # Errors
/// [`Error::Figure`] when a column or parameter the figure needs is missing, or drawing fails.
pub fn render(plan: &PlanFiles, figure: &Figure, format: Format) -> Result<Vec<u8>> {
    render_at(plan, figure, format, CSS_DPI)
}

/// [`render`] with the PNG at `dpi` dots per inch ([`Figure::pixels`]); SVG and PDF are vector
/// files of the layout's size whatever `dpi` is.
///
/// # Errors
/// As [`render`]; [`Error::Figure`] for a PNG of more than 100 megapixels.
pub fn render_at(plan: &PlanFiles, figure: &Figure, format: Format, dpi: f64) -> Result<Vec<u8>> {
    register_font()?;
    let fail = |e: String| Error::Figure {
        path: plan.dir.clone(),
        reason: format!("drawing {} failed: {e}", figure.name),
    };
    let mut svg = String::new();
    {
        let size = (draw::K * figure.width, draw::K * figure.height);
        let backend = plotters::backend::SVGBackend::with_string(&mut svg, size);
        draw::figure(plan, figure, backend)?;
    }
    // the drawing is K times the layout (draw::K): the root keeps that viewBox at the layout's size
    let drawn = format!(
        "width=\"{}\" height=\"{}\"",
        draw::K * figure.width,
        draw::K * figure.height
    );
    let layout = format!("width=\"{}\" height=\"{}\"", figure.width, figure.height);
    let svg = svg.replacen(&drawn, &layout, 1);
    match format {
        Format::Svg => Ok(svg.into_bytes()),
        Format::Png => {
            let (width, height) = figure.pixels(dpi);
            if u64::from(width) * u64::from(height) > MAX_PIXELS {
                return Err(fail(format!(
                    "a PNG of {width} × {height} pixels is larger than {MAX_PIXELS} pixels; \
                     lower --dpi or --width"
                )));
            }
            let tree = parse_svg(&svg).map_err(fail)?;
            let pixels = rasterise(&tree, width, height).map_err(fail)?;
            encode_png(&pixels, width, height).map_err(fail)
        }
        Format::Pdf => {
            // svg2pdf without its `text` feature (which would build a font subsetter): the text is
            // first turned into vector outlines by usvg's writer
            let tree = parse_svg(&svg).map_err(fail)?;
            let outlined = tree.to_string(&resvg::usvg::WriteOptions::default());
            let tree = parse_svg(&outlined).map_err(fail)?;
            let page = svg2pdf::PageOptions {
                dpi: CSS_DPI as f32,
            };
            svg2pdf::to_pdf(&tree, svg2pdf::ConversionOptions::default(), page)
                .map_err(|e| fail(e.to_string()))
        }
    }
}

/// Parses the SVG text of a figure with [`FONT`] as its only font (no system font is read).
fn parse_svg(svg: &str) -> std::result::Result<resvg::usvg::Tree, String> {
    use resvg::usvg;
    static OPTIONS: std::sync::OnceLock<usvg::Options<'static>> = std::sync::OnceLock::new();
    let options = OPTIONS.get_or_init(|| {
        let mut fonts = usvg::fontdb::Database::new();
        fonts.load_font_data(FONT.to_vec());
        fonts.set_sans_serif_family("DejaVu Sans");
        usvg::Options {
            font_family: "DejaVu Sans".into(),
            fontdb: std::sync::Arc::new(fonts),
            ..usvg::Options::default()
        }
    });
    usvg::Tree::from_str(svg, options).map_err(|e| e.to_string())
}

/// Renders `tree` on white, anti-aliased, scaled to `width` × `height` pixels: 8-bit RGB.
fn rasterise(
    tree: &resvg::usvg::Tree,
    width: u32,
    height: u32,
) -> std::result::Result<Vec<u8>, String> {
    use resvg::tiny_skia;
    let mut pixmap = tiny_skia::Pixmap::new(width, height)
        .ok_or_else(|| format!("cannot allocate {width} × {height} pixels"))?;
    pixmap.fill(tiny_skia::Color::WHITE);
    let size = tree.size();
    let transform = tiny_skia::Transform::from_scale(
        width as f32 / size.width(),
        height as f32 / size.height(),
    );
    resvg::render(tree, transform, &mut pixmap.as_mut());
    // opaque on white: the premultiplied RGB is the colour
    Ok(pixmap
        .data()
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect())
}

/// Encodes 8-bit RGB pixels as PNG.
fn encode_png(pixels: &[u8], width: u32, height: u32) -> std::result::Result<Vec<u8>, String> {
    let mut bytes = Vec::with_capacity(pixels.len() / 8);
    {
        let mut encoder = png::Encoder::new(&mut bytes, width, height);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.set_compression(png::Compression::Best);
        encoder.set_filter(png::FilterType::Paeth);
        encoder.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
        let mut writer = encoder.write_header().map_err(|e| e.to_string())?;
        writer.write_image_data(pixels).map_err(|e| e.to_string())?;
    }
    Ok(bytes)
}

/// Renders every figure of the plan in `dir` as PNG and SVG into `out` (created if needed); returns
/// the files written, in order. See [`plot_directory_with`].
///
/// # Errors
/// As [`plot_directory_with`].
pub fn plot_directory(dir: &Path, out: &Path) -> Result<Vec<PathBuf>> {
    plot_directory_with(dir, out, &PlotOptions::default())
}

/// Renders every figure of the plan in `dir` in each of `options.formats` into `out` (created if
/// needed); returns the files written, in order.
///
/// # Errors
/// [`PlotOptions::validate`]; see [`PlanFiles::read`], [`figures`] and [`render_at`];
/// [`Error::Output`] when a file cannot be written. Every figure is rendered before the first file
/// is written, so a plan that cannot be drawn leaves `out` untouched; the files are written through
/// [`crate::output::replace_files`] (staged, flushed, renamed), so a failed write (a full disk)
/// leaves every previous figure intact.
pub fn plot_directory_with(dir: &Path, out: &Path, options: &PlotOptions) -> Result<Vec<PathBuf>> {
    options.validate()?;
    let plan = PlanFiles::read(dir)?;
    let mut rendered = Vec::new();
    for figure in figures(&plan)? {
        let figure = match options.width {
            Some(width) => figure.with_width(width),
            None => figure,
        };
        for &format in &options.formats {
            let bytes = render_at(&plan, &figure, format, options.dpi)?;
            rendered.push((format!("{}.{}", figure.name, format.extension()), bytes));
        }
    }
    crate::output::replace_files(out, &rendered)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan(names: &[&str]) -> PlanFiles {
        let mut table = Table::with_capacity(names.iter().map(|s| s.to_string()).collect(), 2);
        table.push_row(&vec![0.0; names.len()]);
        table.push_row(&vec![1.0; names.len()]);
        let json = serde_json::json!({"structure": "special_hand", "object": {"radius": 0.05},
            "fingers": [{"tip_radius": 0.01}, {"tip_radius": 0.02}]});
        PlanFiles::new(Path::new("memory"), json, table).unwrap()
    }

    #[test]
    fn grids_wrap_beyond_three_panels() {
        let columns: Vec<usize> = (1..=7).map(grid_columns).collect();
        assert_eq!(columns, [1, 2, 3, 2, 3, 3, 3]);
        assert_eq!(
            grid_size(5),
            (3 * PANEL_WIDTH, 2 * PANEL_HEIGHT + TITLE_HEIGHT)
        );
        assert_eq!(grid_size(3), (3 * PANEL_WIDTH, PANEL_HEIGHT + TITLE_HEIGHT));
    }

    #[test]
    fn sizes_formats_and_options() {
        let figure = Figure {
            kind: FigureKind::Torques,
            name: "torques",
            title: "",
            caption: "",
            width: 1000,
            height: 500,
        };
        assert_eq!(figure.pixels(192.0), (2000, 1000));
        assert_eq!(figure.with_width(600).height, 300);
        assert_eq!(Format::from_name(" PDF"), Some(Format::Pdf));
        assert_eq!(Format::from_name("jpeg"), None);
        let bad = PlotOptions {
            dpi: 5000.0,
            ..PlotOptions::default()
        };
        assert!(bad.validate().unwrap_err().to_string().contains("--dpi"));
        let bad = PlotOptions {
            width: Some(50),
            ..PlotOptions::default()
        };
        assert!(bad.validate().unwrap_err().to_string().contains("--width"));
        assert!(PlotOptions::default().validate().is_ok());
    }

    #[test]
    fn parameters_by_dotted_path() {
        let p = plan(&["t"]);
        assert_eq!(p.parameter("object.radius"), Some(0.05));
        assert_eq!(p.parameter("fingers[1].tip_radius"), Some(0.02));
        assert_eq!(p.parameter("fingers[5].tip_radius"), None);
        let e = p.require("hand.finger_spacing").unwrap_err().to_string();
        assert!(
            e.contains("plan.json") && e.contains("hand.finger_spacing"),
            "{e}"
        );
        let e = p.column("x_o").unwrap_err().to_string();
        assert!(e.contains("trajectory.csv") && e.contains("x_o"), "{e}");
    }
}
