//! The plotters drawing of each [`FigureKind`], generic over the backend (bitmap or SVG).
//!
//! Every function first reads the columns and parameters it needs (a missing one is an
//! [`Error::Figure`] naming it), then draws; a drawing failure is an [`Error::Figure`] too.

use super::{joint_unit, Figure, FigureKind, PlanFiles};
use crate::schema::Column;
use crate::structures::sphere_plane::{SpherePlaneColumns, SpherePlanePlanner};
use crate::structures::sphere_three_planes::ThreePlanesColumns;
use crate::{Error, Result};
use plotters::coord::Shift;
use plotters::prelude::*;

type Area<DB> = DrawingArea<DB, Shift>;

/// Font family registered by [`super::register_font`].
const FONT: &str = "sans-serif";
/// Sizes of the figure title, panel captions, axis descriptions and tick labels, pixels.
const TITLE_SIZE: u32 = 24;
const CAPTION_SIZE: u32 = 20;
const AXIS_SIZE: u32 = 17;
const LABEL_SIZE: u32 = 14;
/// Margins and label areas of a panel, pixels (used to keep path plots at equal aspect).
const MARGIN: u32 = 12;
const X_LABEL_AREA: u32 = 48;
const Y_LABEL_AREA: u32 = 78;
const CAPTION_HEIGHT: u32 = 32;

/// Colours of the components x, y, z and of successive series.
const X_COLOR: RGBColor = RGBColor(31, 119, 180);
const Y_COLOR: RGBColor = RGBColor(44, 160, 44);
const Z_COLOR: RGBColor = RGBColor(214, 39, 40);
const SERIES: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];
const FINGER_COLORS: [RGBColor; 3] = [
    RGBColor(230, 120, 20),
    RGBColor(40, 150, 60),
    RGBColor(150, 80, 190),
];
const DISC_FILL: RGBColor = RGBColor(198, 219, 239);
const DISC_EDGE: RGBColor = RGBColor(33, 70, 140);
const CONTACT: RGBColor = RGBColor(200, 0, 0);
const GRAY: RGBColor = RGBColor(120, 120, 120);

/// Converts a plotters error into [`Error::Figure`].
trait Drawn<T> {
    fn drawn(self, plan: &PlanFiles) -> Result<T>;
}

impl<T, E: std::fmt::Display> Drawn<T> for std::result::Result<T, E> {
    fn drawn(self, plan: &PlanFiles) -> Result<T> {
        self.map_err(|e| Error::Figure {
            path: plan.dir.clone(),
            reason: format!("drawing failed: {e}"),
        })
    }
}

/// Draws `figure` of `plan` on `backend`.
pub(super) fn figure<DB: DrawingBackend>(
    plan: &PlanFiles,
    figure: &Figure,
    backend: DB,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let root = backend.into_drawing_area();
    root.fill(&WHITE).drawn(plan)?;
    let body = root
        .titled(figure.caption, (FONT, TITLE_SIZE))
        .drawn(plan)?;
    match figure.kind {
        FigureKind::PlanarConfigurations => planar_configurations(plan, &body)?,
        FigureKind::ContactForces => contact_forces(plan, &body)?,
        FigureKind::SpherePlane => sphere_plane(plan, &body)?,
        FigureKind::Orientation => {
            let c: ThreePlanesColumns = plan.schema(&())?;
            orientation(plan, &body, c.t, c.angles)?
        }
        FigureKind::PlaneContacts => plane_contacts(plan, &body)?,
        FigureKind::ForceNormalCosines => force_normal_cosines(plan, &body)?,
        FigureKind::Torques => torques(plan, &body)?,
    }
    root.present().drawn(plan)
}

/// Tick label of `v` on an axis spanning `span`: enough decimals for about six ticks, and `0`
/// rather than `-0.0`.
fn tick(v: f64, span: f64) -> String {
    let step = (span / 6.0).abs().max(1e-300);
    let decimals = (-step.log10().floor()).clamp(0.0, 9.0) as usize;
    let text = format!("{v:.decimals$}");
    if text
        .trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        text.trim_start_matches('-').to_string()
    } else {
        text
    }
}

/// A curve of a time plot.
struct Series {
    label: String,
    values: Vec<f64>,
    color: RGBColor,
    dashed: bool,
}

/// `[lo, hi]` of the finite values with 6 % padding; a constant gets a small band around it.
fn range<'a>(values: impl IntoIterator<Item = &'a f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for &v in values {
        if v.is_finite() {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let span = hi - lo;
    if span <= 1e-12 * (1.0 + lo.abs().max(hi.abs())) {
        let pad = 0.1 * lo.abs().max(1e-3);
        return (lo - pad, hi + pad);
    }
    (lo - 0.06 * span, hi + 0.06 * span)
}

/// Widens one of the ranges so that one unit has the same length in x and y on a panel of `size`
/// pixels (for paths and configurations).
fn equal_aspect(x: (f64, f64), y: (f64, f64), size: (u32, u32)) -> ((f64, f64), (f64, f64)) {
    let width = size.0.saturating_sub(Y_LABEL_AREA + 2 * MARGIN).max(1) as f64;
    let height = size
        .1
        .saturating_sub(X_LABEL_AREA + CAPTION_HEIGHT + 2 * MARGIN)
        .max(1) as f64;
    let (dx, dy) = (x.1 - x.0, y.1 - y.0);
    let scale = (dx / width).max(dy / height);
    let grow = |(lo, hi): (f64, f64), pixels: f64| {
        let extra = (scale * pixels - (hi - lo)) / 2.0;
        (lo - extra, hi + extra)
    };
    (grow(x, width), grow(y, height))
}

/// A time plot of `series` on `area`.
fn time_panel<DB: DrawingBackend>(
    plan: &PlanFiles,
    area: &Area<DB>,
    caption: &str,
    times: &[f64],
    series: &[Series],
    y_desc: &str,
    y_range: Option<(f64, f64)>,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let (t0, t1) = (times[0], times[times.len() - 1]);
    let (y0, mut y1) =
        y_range.unwrap_or_else(|| range(series.iter().flat_map(|s| s.values.iter())));
    let (mut legend_at, covered) = legend_corner(times, series, (t0, t1), (y0, y1));
    if covered > 0 {
        // Every corner has data: make room above it for the legend.
        y1 += LEGEND_ROOM * (y1 - y0);
        legend_at = legend_corner(times, series, (t0, t1), (y0, y1)).0;
    }
    let mut chart = ChartBuilder::on(area)
        .caption(caption, (FONT, CAPTION_SIZE))
        .margin(MARGIN)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(t0..t1, y0..y1)
        .drawn(plan)?;
    chart
        .configure_mesh()
        .y_label_formatter(&|v| tick(*v, y1 - y0))
        .x_desc("t [s]")
        .y_desc(y_desc)
        .axis_desc_style((FONT, AXIS_SIZE))
        .label_style((FONT, LABEL_SIZE))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(215, 215, 215))
        .draw()
        .drawn(plan)?;
    if y0 < 0.0 && y1 > 0.0 {
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(t0, 0.0), (t1, 0.0)],
                BLACK.mix(0.5),
            )))
            .drawn(plan)?;
    }
    for s in series {
        let points: Vec<(f64, f64)> = times
            .iter()
            .zip(&s.values)
            .filter(|(t, v)| t.is_finite() && v.is_finite())
            .map(|(t, v)| (*t, *v))
            .collect();
        let style = s.color.stroke_width(2);
        let drawn = if s.dashed {
            chart
                .draw_series(DashedLineSeries::new(points, 8, 5, style))
                .drawn(plan)?
        } else {
            chart
                .draw_series(LineSeries::new(points, style))
                .drawn(plan)?
        };
        drawn
            .label(s.label.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], style));
    }
    chart
        .configure_series_labels()
        .position(legend_at)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .label_font((FONT, LABEL_SIZE))
        .draw()
        .drawn(plan)?;
    Ok(())
}

/// Extra height above the data that leaves a legend corner free (the corner box is 30 % high).
const LEGEND_ROOM: f64 = 0.45;

/// `range` with [`LEGEND_ROOM`] above it: the shared range of a row of panels.
fn with_legend_room((lo, hi): (f64, f64)) -> (f64, f64) {
    (lo, hi + LEGEND_ROOM * (hi - lo))
}

/// The corner of a time plot where the legend hides the fewest samples (a box of 30 % × 30 %), and
/// how many it hides there.
fn legend_corner(
    times: &[f64],
    series: &[Series],
    (t0, t1): (f64, f64),
    (y0, y1): (f64, f64),
) -> (SeriesLabelPosition, usize) {
    let points: Vec<(f64, f64)> = series
        .iter()
        .flat_map(|s| times.iter().copied().zip(s.values.iter().copied()))
        .collect();
    least_covered_corner(&points, (t0, t1), (y0, y1))
}

/// The corner (30 % × 30 % box) of the frame `x × y` holding the fewest of `points`, and how many.
fn least_covered_corner(
    points: &[(f64, f64)],
    (t0, t1): (f64, f64),
    (y0, y1): (f64, f64),
) -> (SeriesLabelPosition, usize) {
    let corners = [
        (SeriesLabelPosition::UpperRight, true, true),
        (SeriesLabelPosition::LowerRight, true, false),
        (SeriesLabelPosition::UpperLeft, false, true),
        (SeriesLabelPosition::LowerLeft, false, false),
    ];
    let (tw, yh) = (t1 - t0, y1 - y0);
    let covered = |right: bool, upper: bool| {
        points
            .iter()
            .filter(|(t, v)| {
                let in_t = if right {
                    *t > t1 - 0.3 * tw
                } else {
                    *t < t0 + 0.3 * tw
                };
                let in_y = if upper {
                    *v > y1 - 0.3 * yh
                } else {
                    *v < y0 + 0.3 * yh
                };
                in_t && in_y
            })
            .count()
    };
    corners
        .into_iter()
        .map(|(position, right, upper)| (position, covered(right, upper)))
        .min_by_key(|(_, count)| *count)
        .unwrap_or((SeriesLabelPosition::UpperRight, 0))
}

/// A path `(x(t), y(t))` at equal aspect, with the start (circle) and end (cross) marked.
#[allow(clippy::too_many_arguments)]
fn path_panel<DB: DrawingBackend>(
    plan: &PlanFiles,
    area: &Area<DB>,
    caption: &str,
    x: &[f64],
    y: &[f64],
    x_desc: &str,
    y_desc: &str,
    color: RGBColor,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let (xr, yr) = equal_aspect(range(x), range(y), area.dim_in_pixel());
    let mut chart = ChartBuilder::on(area)
        .caption(caption, (FONT, CAPTION_SIZE))
        .margin(MARGIN)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
        .drawn(plan)?;
    chart
        .configure_mesh()
        .x_label_formatter(&|v| tick(*v, xr.1 - xr.0))
        .y_label_formatter(&|v| tick(*v, yr.1 - yr.0))
        .x_desc(x_desc)
        .y_desc(y_desc)
        .axis_desc_style((FONT, AXIS_SIZE))
        .label_style((FONT, LABEL_SIZE))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(215, 215, 215))
        .draw()
        .drawn(plan)?;
    let points: Vec<(f64, f64)> = x
        .iter()
        .zip(y)
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .map(|(a, b)| (*a, *b))
        .collect();
    chart
        .draw_series(LineSeries::new(
            points.iter().copied(),
            color.stroke_width(2),
        ))
        .drawn(plan)?;
    if let (Some(first), Some(last)) = (points.first(), points.last()) {
        chart
            .draw_series(std::iter::once(Circle::new(*first, 6, color.filled())))
            .drawn(plan)?
            .label("start")
            .legend(move |(a, b)| Circle::new((a + 10, b), 6, color.filled()));
        chart
            .draw_series(std::iter::once(Cross::new(*last, 7, BLACK.stroke_width(2))))
            .drawn(plan)?
            .label("end")
            .legend(move |(a, b)| Cross::new((a + 10, b), 7, BLACK.stroke_width(2)));
        chart
            .configure_series_labels()
            .position(least_covered_corner(&points, xr, yr).0)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.4))
            .label_font((FONT, LABEL_SIZE))
            .draw()
            .drawn(plan)?;
    }
    Ok(())
}

/// Points of a circle of radius `r` about `(cx, cy)`, closed.
fn circle(cx: f64, cy: f64, r: f64) -> Vec<(f64, f64)> {
    (0..=72)
        .map(|k| {
            let a = k as f64 * std::f64::consts::TAU / 72.0;
            (cx + r * a.cos(), cy + r * a.sin())
        })
        .collect()
}

/// The planar disc's snapshots: the disc with a material mark, the fingertips, the contact points and
/// the fingers' joints (40): finger 1's base at the origin, finger 2's at $(r_x, 0)$, each a vertical
/// rail carrying a horizontal arm to the tip centre.
fn planar_configurations<DB: DrawingBackend>(plan: &PlanFiles, area: &Area<DB>) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let times = plan.times()?;
    let (x_o, z_o, phi) = (
        plan.column("x_o")?,
        plan.column("z_o")?,
        plan.column("phi_o")?,
    );
    let radius = plan.require("object.radius")?;
    let spacing = plan.parameter("hand.finger_spacing");
    let fingers = plan.indexed("c", "_x");
    if fingers.is_empty() {
        return Err(plan.column("c1_x").unwrap_err());
    }
    struct Finger {
        contact: (Vec<f64>, Vec<f64>),
        tip: (Vec<f64>, Vec<f64>),
        tip_radius: f64,
    }
    let mut tips = Vec::new();
    for &i in &fingers {
        let (cx, cz) = (
            plan.column(&format!("c{i}_x"))?,
            plan.column(&format!("c{i}_z"))?,
        );
        let tip_radius = plan.require(&format!("fingers[{}].tip_radius", i - 1))?;
        let tip = match (
            plan.trajectory.column(&format!("d{i}_x")),
            plan.trajectory.column(&format!("d{i}_z")),
        ) {
            (Some(dx), Some(dz)) => (dx, dz),
            _ => outward(&cx, &cz, &x_o, &z_o, tip_radius),
        };
        tips.push(Finger {
            contact: (cx, cz),
            tip,
            tip_radius,
        });
    }
    // One frame for every snapshot: everything the fingers and the disc sweep, plus the bases.
    let mut xs: Vec<f64> = x_o.iter().map(|x| x - radius).collect();
    xs.extend(x_o.iter().map(|x| x + radius));
    let mut zs: Vec<f64> = z_o.iter().map(|z| z - radius).collect();
    zs.extend(z_o.iter().map(|z| z + radius));
    for f in &tips {
        xs.extend(f.tip.0.iter().map(|x| x - f.tip_radius));
        xs.extend(f.tip.0.iter().map(|x| x + f.tip_radius));
        zs.extend(f.tip.1.iter().map(|z| z - f.tip_radius));
    }
    if let Some(rx) = spacing {
        xs.extend([0.0, rx]);
        zs.push(0.0);
    }
    let panels = area.split_evenly((1, 5));
    let (xr, zr) = equal_aspect(range(&xs), range(&zs), panels[0].dim_in_pixel());
    let n = times.len();
    for (k, panel) in panels.iter().enumerate() {
        let row = (k * (n - 1)) / (panels.len() - 1);
        let mut chart = ChartBuilder::on(panel)
            .caption(format!("t = {:.3} s", times[row]), (FONT, CAPTION_SIZE))
            .margin(MARGIN)
            .x_label_area_size(X_LABEL_AREA)
            .y_label_area_size(Y_LABEL_AREA)
            .build_cartesian_2d(xr.0..xr.1, zr.0..zr.1)
            .drawn(plan)?;
        chart
            .configure_mesh()
            .x_label_formatter(&|v| tick(*v, xr.1 - xr.0))
            .y_label_formatter(&|v| tick(*v, zr.1 - zr.0))
            .x_desc("x [m]")
            .y_desc("z [m]")
            .x_labels(4)
            .axis_desc_style((FONT, AXIS_SIZE))
            .label_style((FONT, LABEL_SIZE))
            .light_line_style(RGBColor(240, 240, 240))
            .bold_line_style(RGBColor(220, 220, 220))
            .draw()
            .drawn(plan)?;
        // The whole path of the centre, and the start configuration, faintly.
        chart
            .draw_series(DashedLineSeries::new(
                x_o.iter().copied().zip(z_o.iter().copied()),
                4,
                4,
                GRAY.stroke_width(1),
            ))
            .drawn(plan)?;
        if row > 0 {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    circle(x_o[0], z_o[0], radius),
                    GRAY.mix(0.5),
                )))
                .drawn(plan)?;
        }
        // Fingers: rail and arm (planar_disc's joints (40)).
        if let Some(rx) = spacing {
            for (f, base_x) in tips.iter().zip([0.0, rx]) {
                let (dx, dz) = (f.tip.0[row], f.tip.1[row]);
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        vec![(base_x, 0.0), (base_x, dz), (dx, dz)],
                        GRAY.stroke_width(4),
                    )))
                    .drawn(plan)?;
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [
                            (base_x - 0.04 * radius * 2.0, -0.02 * radius * 4.0),
                            (base_x + 0.04 * radius * 2.0, 0.0),
                        ],
                        BLACK.filled(),
                    )))
                    .drawn(plan)?;
            }
        }
        // The disc and its material mark (object-frame point (R, 0) at Ω(φ)(R, 0)).
        let (cx, cz, p) = (x_o[row], z_o[row], phi[row]);
        chart
            .draw_series(std::iter::once(Polygon::new(
                circle(cx, cz, radius),
                DISC_FILL.filled(),
            )))
            .drawn(plan)?;
        chart
            .draw_series(std::iter::once(PathElement::new(
                circle(cx, cz, radius),
                DISC_EDGE.stroke_width(2),
            )))
            .drawn(plan)?;
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![
                    (cx - radius * p.cos(), cz + radius * p.sin()),
                    (cx + radius * p.cos(), cz - radius * p.sin()),
                ],
                DISC_EDGE.stroke_width(2),
            )))
            .drawn(plan)?;
        chart
            .draw_series(std::iter::once(Circle::new(
                (cx + radius * p.cos(), cz - radius * p.sin()),
                4,
                DISC_EDGE.filled(),
            )))
            .drawn(plan)?;
        for (k, f) in tips.iter().enumerate() {
            let color = FINGER_COLORS[k % FINGER_COLORS.len()];
            let (dx, dz) = (f.tip.0[row], f.tip.1[row]);
            chart
                .draw_series(std::iter::once(Polygon::new(
                    circle(dx, dz, f.tip_radius),
                    color.mix(0.35).filled(),
                )))
                .drawn(plan)?;
            chart
                .draw_series(std::iter::once(PathElement::new(
                    circle(dx, dz, f.tip_radius),
                    color.stroke_width(2),
                )))
                .drawn(plan)?;
            chart
                .draw_series(std::iter::once(Circle::new(
                    (f.contact.0[row], f.contact.1[row]),
                    4,
                    CONTACT.filled(),
                )))
                .drawn(plan)?;
        }
    }
    Ok(())
}

/// Tip centres $c + r (c - p)/\lVert c - p\rVert$: outside the object along its outward normal.
fn outward(cx: &[f64], cz: &[f64], px: &[f64], pz: &[f64], r: f64) -> (Vec<f64>, Vec<f64>) {
    let mut x = Vec::with_capacity(cx.len());
    let mut z = Vec::with_capacity(cx.len());
    for k in 0..cx.len() {
        let (ux, uz) = (cx[k] - px[k], cz[k] - pz[k]);
        let norm = ux.hypot(uz).max(f64::MIN_POSITIVE);
        x.push(cx[k] + r * ux / norm);
        z.push(cz[k] + r * uz / norm);
    }
    (x, z)
}

/// Figures 8 and 12: one panel per finger with its force components, and one with their sum.
fn contact_forces<DB: DrawingBackend>(plan: &PlanFiles, area: &Area<DB>) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let times = plan.times()?;
    let fingers = plan.indexed("f", "_x");
    if fingers.is_empty() {
        return Err(plan.column("f1_x").unwrap_err());
    }
    let components: Vec<(&str, RGBColor)> = [("x", X_COLOR), ("y", Y_COLOR), ("z", Z_COLOR)]
        .into_iter()
        .filter(|(c, _)| {
            plan.trajectory
                .index(&format!("f{}_{c}", fingers[0]))
                .is_some()
        })
        .collect();
    let mut panels_data = Vec::new();
    let mut net: Vec<Vec<f64>> = vec![vec![0.0; times.len()]; components.len()];
    for &i in &fingers {
        let mut series = Vec::new();
        for (k, (c, color)) in components.iter().enumerate() {
            let values = plan.column(&format!("f{i}_{c}"))?;
            for (sum, v) in net[k].iter_mut().zip(&values) {
                *sum += v;
            }
            series.push(Series {
                label: format!("f{i},{c}"),
                values,
                color: *color,
                dashed: false,
            });
        }
        panels_data.push((format!("finger {i}: force on the object"), series));
    }
    let net_series = components
        .iter()
        .zip(net)
        .map(|((c, color), values)| Series {
            label: format!("Σ f{c}"),
            values,
            color: *color,
            dashed: true,
        })
        .collect();
    panels_data.push(("net contact force Σ f_i".to_string(), net_series));
    // One y-range for every panel, so that the fingers compare at a glance.
    let shared = with_legend_room(range(
        panels_data
            .iter()
            .flat_map(|(_, s)| s.iter().flat_map(|s| s.values.iter())),
    ));
    let panels = area.split_evenly((1, panels_data.len()));
    for (panel, (caption, series)) in panels.iter().zip(&panels_data) {
        time_panel(
            plan,
            panel,
            caption,
            &times,
            series,
            "force [N]",
            Some(shared),
        )?;
    }
    Ok(())
}

/// The RPY angles (79), the columns `angles`, against the times `t`.
fn orientation<DB: DrawingBackend>(
    plan: &PlanFiles,
    area: &Area<DB>,
    t: Column,
    angles: [Column; 3],
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let labels = [("φ", SERIES[0]), ("θ", SERIES[1]), ("ψ", SERIES[2])];
    let series: Vec<Series> = angles
        .into_iter()
        .zip(labels)
        .map(|(column, (label, color))| Series {
            label: label.into(),
            values: plan.trajectory.values(column),
            color,
            dashed: false,
        })
        .collect();
    let times = plan.trajectory.values(t);
    let caption = "orientation of the sphere";
    time_panel(
        plan,
        area,
        caption,
        &times,
        &series,
        "RPY angle [rad]",
        None,
    )
}

/// Figure 9: the RPY angles and the contact point's path on the plane (the columns every planner
/// writes).
fn sphere_plane<DB: DrawingBackend>(plan: &PlanFiles, area: &Area<DB>) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let c: SpherePlaneColumns = plan.schema(&SpherePlanePlanner::NoPivoting)?;
    let [x, y] = c.contact.map(|column| plan.trajectory.values(column));
    let panels = area.split_evenly((1, 2));
    orientation(plan, &panels[0], c.t, c.angles)?;
    path_panel(
        plan,
        &panels[1],
        "contact point on the plane",
        &x,
        &y,
        "x_C [m]",
        "y_C [m]",
        SERIES[3],
    )
}

/// Figure 11: the contact point in each plane's frame: plane 1 ⟂ x, plane 2 ⟂ y, plane 3 ⟂ z.
fn plane_contacts<DB: DrawingBackend>(plan: &PlanFiles, area: &Area<DB>) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let c: ThreePlanesColumns = plan.schema(&())?;
    let captions = [
        "plane 1 (x = x_d1)",
        "plane 2 (y = y_d2)",
        "plane 3 (z = z_d3)",
    ];
    let (table, panels) = (&plan.trajectory, area.split_evenly((1, 3)));
    let label = |column: Column| format!("{} [m]", table.names()[column.index()]);
    for (k, caption) in captions.into_iter().enumerate() {
        let [a, b] = [c.contacts[2 * k], c.contacts[2 * k + 1]];
        let (u, v) = (table.values(a), table.values(b));
        let color = FINGER_COLORS[k];
        path_panel(
            plan,
            &panels[k],
            caption,
            &u,
            &v,
            &label(a),
            &label(b),
            color,
        )?;
    }
    Ok(())
}

/// Figure 13: $\cos\angle(f_i, n_i)$; constraint (25) holds where it is positive.
fn force_normal_cosines<DB: DrawingBackend>(plan: &PlanFiles, area: &Area<DB>) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let (columns, sphere) = super::animate::special_hand_columns(plan)?;
    let table = &plan.trajectory;
    let series: Vec<Series> = (0..columns.fingers.len())
        .map(|k| Series {
            label: format!("cos(f{i}, n{i})", i = k + 1),
            values: (0..table.rows())
                .map(|row| columns.cosine(table.row(row), k, &sphere))
                .collect(),
            color: FINGER_COLORS[k % FINGER_COLORS.len()],
            dashed: false,
        })
        .collect();
    time_panel(
        plan,
        area,
        "constraint (25) f·n > 0 holds above the zero line",
        &table.values(columns.t),
        &series,
        "cosine [–]",
        Some((-1.05, 1.05)),
    )
}

/// The joint torques: one column of panels per finger, one row per unit (N for prismatic joints,
/// N·m for revolute ones).
fn torques<DB: DrawingBackend>(plan: &PlanFiles, area: &Area<DB>) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let times = plan.times()?;
    let groups = plan.torque_columns();
    let units = super::torque_unit_rows(plan);
    let panels = area.split_evenly((units.len(), groups.len()));
    for (row, unit) in units.iter().enumerate() {
        let mut data = Vec::new();
        for (i, joints) in &groups {
            let mut series = Vec::new();
            for (k, (j, name)) in joints.iter().enumerate() {
                if joint_unit(&plan.structure, *j) != *unit {
                    continue;
                }
                series.push(Series {
                    label: format!("τ{i},{j}"),
                    values: plan.column(name)?,
                    color: SERIES[k % SERIES.len()],
                    dashed: false,
                });
            }
            data.push((*i, series));
        }
        let shared = with_legend_room(range(
            data.iter()
                .flat_map(|(_, s)| s.iter().flat_map(|s| s.values.iter())),
        ));
        let kind = if *unit == "N" {
            "prismatic joints"
        } else {
            "revolute joints"
        };
        for (col, (i, series)) in data.iter().enumerate() {
            let panel = &panels[row * groups.len() + col];
            time_panel(
                plan,
                panel,
                &format!("finger {i}: {kind}"),
                &times,
                series,
                &format!("τ [{unit}]"),
                Some(shared),
            )?;
        }
    }
    Ok(())
}
