//! The plotters drawing of each [`FigureKind`], generic over the backend (bitmap or SVG).
//!
//! Every function first reads the columns and parameters it needs (a missing one is an
//! [`Error::Figure`] naming it), then draws; a drawing failure is an [`Error::Figure`] too.

use super::{grid_columns, Dynamics, Figure, FigureKind, PlanFiles};
use crate::schema::Column;
use crate::structures::planar_disc::PlanarDiscColumns;
use crate::structures::sphere_plane::{SpherePlaneColumns, SpherePlanePlanner};
use crate::structures::sphere_three_planes::ThreePlanesColumns;
use crate::{Error, Result};
use plotters::coord::Shift;
use plotters::prelude::*;

type Area<DB> = DrawingArea<DB, Shift>;

/// The figures are drawn `K` times larger than their layout and the SVG's `width`/`height` set to
/// the layout: plotters places everything on integer pixels, so this puts the curves on a quarter
/// of a layout pixel (no staircase in a PNG at a high `--dpi`). Every size below is in layout
/// pixels times `K`.
pub(super) const K: u32 = 4;

/// Font family registered by [`super::register_font`].
const FONT: &str = "sans-serif";
/// Sizes of the figure title, panel captions, axis descriptions and tick labels, pixels.
const TITLE_SIZE: u32 = 24 * K;
const CAPTION_SIZE: u32 = 20 * K;
const AXIS_SIZE: u32 = 17 * K;
const LABEL_SIZE: u32 = 14 * K;
/// Margins and label areas of a panel, pixels (used to keep path plots at equal aspect).
const MARGIN: u32 = 12 * K;
const X_LABEL_AREA: u32 = 48 * K;
const Y_LABEL_AREA: u32 = 78 * K;
const CAPTION_HEIGHT: u32 = 32 * K;
/// Height of the legend strip under a time panel, pixels.
const LEGEND_HEIGHT: u32 = 30 * K;

/// Colours of the components x, y, z and of successive series.
const SERIES: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];
const FINGER_COLORS: [RGBColor; 4] = [
    RGBColor(230, 120, 20),
    RGBColor(40, 150, 60),
    RGBColor(150, 80, 190),
    RGBColor(31, 119, 180),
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
    let body = root.titled(figure.title, (FONT, TITLE_SIZE)).drawn(plan)?;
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
        FigureKind::FrictionUse => friction_use(plan, &body)?,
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

/// The dash pattern of a curve: successive curves differ in colour and in dash, so that a curve
/// hidden under another still shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Dash {
    Solid,
    /// (dash, gap) in pixels.
    Pattern(u32, u32),
}

/// The dash patterns of successive curves: solid, dashed, dotted, long-dashed.
const DASHES: [Dash; 4] = [
    Dash::Solid,
    Dash::Pattern(9, 5),
    Dash::Pattern(2, 4),
    Dash::Pattern(16, 6),
];

/// A curve of a time plot.
struct Series {
    label: String,
    values: Vec<f64>,
    color: RGBColor,
    dash: Dash,
    width: u32,
}

impl Series {
    /// The `k`-th of a group of curves (finger k + 1, the k-th angle…): its colour and dash.
    fn nth(k: usize, label: String, values: Vec<f64>) -> Series {
        Series {
            label,
            values,
            color: FINGER_COLORS[k % FINGER_COLORS.len()],
            dash: DASHES[k % DASHES.len()],
            width: 2,
        }
    }

    /// A total (the net force): black, thick and long-dashed over the curves it adds up.
    fn total(label: String, values: Vec<f64>) -> Series {
        Series {
            label,
            values,
            color: BLACK,
            dash: Dash::Pattern(12, 6),
            width: 3,
        }
    }
}

/// `[lo, hi]` of the finite values, tight (5 % padding); symmetric about 0 when the values take
/// both signs and the smaller side is at least a fifth of the larger (a quantity that swings about
/// zero reads best with zero in the middle); a constant gets a small band around it.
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
    if lo < 0.0 && hi > 0.0 && (-lo).min(hi) >= 0.2 * (-lo).max(hi) {
        let m = 1.05 * (-lo).max(hi);
        return (-m, m);
    }
    (lo - 0.05 * span, hi + 0.05 * span)
}

/// `[lo, hi]` of the finite values with 5 % padding, never symmetrised (for geometry and for
/// ranges that must include a limit).
fn tight<'a>(values: impl IntoIterator<Item = &'a f64>) -> (f64, f64) {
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
    (lo - 0.05 * span, hi + 0.05 * span)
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

/// A time plot of `series` on `area`, its legend in a strip below it (so it never hides a curve,
/// and the y-range stays tight: [`range`] of the values unless `y_range` is given).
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
    let (y0, y1) = y_range.unwrap_or_else(|| range(series.iter().flat_map(|s| s.values.iter())));
    let height = area.dim_in_pixel().1;
    let (chart_area, legend_area) = area.split_vertically(height.saturating_sub(LEGEND_HEIGHT));
    let mut chart = ChartBuilder::on(&chart_area)
        .caption(caption, (FONT, CAPTION_SIZE))
        .margin(MARGIN)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(t0..t1, y0..y1)
        .drawn(plan)?;
    // about one time label per 70 layout pixels, so a narrow panel does not crowd them
    let x_labels = (area.dim_in_pixel().0 / (70 * K)).clamp(3, 11) as usize;
    chart
        .configure_mesh()
        .y_label_formatter(&|v| tick(*v, y1 - y0))
        .x_labels(x_labels)
        .x_desc("t [s]")
        .y_desc(y_desc)
        .axis_desc_style((FONT, AXIS_SIZE))
        .label_style((FONT, LABEL_SIZE))
        .light_line_style(RGBColor(238, 238, 238).stroke_width(K / 2))
        .bold_line_style(RGBColor(215, 215, 215).stroke_width(K))
        .axis_style(BLACK.stroke_width(K))
        .set_all_tick_mark_size(5 * K)
        .draw()
        .drawn(plan)?;
    if y0 < 0.0 && y1 > 0.0 {
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(t0, 0.0), (t1, 0.0)],
                BLACK.mix(0.5).stroke_width(K),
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
        let style = s.color.stroke_width(s.width * K);
        match s.dash {
            Dash::Solid => chart
                .draw_series(LineSeries::new(points, style))
                .drawn(plan)?,
            Dash::Pattern(dash, gap) => chart
                .draw_series(DashedLineSeries::new(points, dash * K, gap * K, style))
                .drawn(plan)?,
        };
    }
    legend_strip(plan, &legend_area, series)
}

/// The legend of `series` on one line, centred in `area`: a sample of each curve's line and its
/// label.
fn legend_strip<DB: DrawingBackend>(
    plan: &PlanFiles,
    area: &Area<DB>,
    series: &[Series],
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    const SAMPLE: i32 = 30 * K as i32;
    const GAP: i32 = 8 * K as i32;
    const SPACING: i32 = 22 * K as i32;
    let font: TextStyle = (FONT, LABEL_SIZE).into_font().into();
    let mut widths = Vec::with_capacity(series.len());
    for s in series {
        widths.push(area.estimate_text_size(&s.label, &font).drawn(plan)?.0 as i32);
    }
    let total: i32 = widths.iter().map(|w| SAMPLE + GAP + w).sum::<i32>()
        + SPACING * (series.len() as i32 - 1).max(0);
    let (width, height) = area.dim_in_pixel();
    let mut x = ((width as i32 - total) / 2).max(0);
    let y = height as i32 / 2;
    for (s, w) in series.iter().zip(widths) {
        let style = s.color.stroke_width(s.width * K);
        match s.dash {
            Dash::Solid => area
                .draw(&PathElement::new(vec![(x, y), (x + SAMPLE, y)], style))
                .drawn(plan)?,
            Dash::Pattern(dash, gap) => {
                let mut a = x;
                while a < x + SAMPLE {
                    let b = (a + (dash * K) as i32).min(x + SAMPLE);
                    area.draw(&PathElement::new(vec![(a, y), (b, y)], style))
                        .drawn(plan)?;
                    a = b + (gap * K) as i32;
                }
            }
        }
        let text_style = font.pos(plotters::style::text_anchor::Pos::new(
            plotters::style::text_anchor::HPos::Left,
            plotters::style::text_anchor::VPos::Center,
        ));
        area.draw(&Text::new(
            s.label.clone(),
            (x + SAMPLE + GAP, y),
            text_style,
        ))
        .drawn(plan)?;
        x += SAMPLE + GAP + w + SPACING;
    }
    Ok(())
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
    let (xr, yr) = equal_aspect(tight(x), tight(y), area.dim_in_pixel());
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
        .light_line_style(RGBColor(235, 235, 235).stroke_width(K / 2))
        .bold_line_style(RGBColor(215, 215, 215).stroke_width(K))
        .axis_style(BLACK.stroke_width(K))
        .set_all_tick_mark_size(5 * K)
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
            color.stroke_width(2 * K),
        ))
        .drawn(plan)?;
    if let (Some(first), Some(last)) = (points.first(), points.last()) {
        chart
            .draw_series(std::iter::once(Circle::new(*first, 6 * K, color.filled())))
            .drawn(plan)?
            .label("start")
            .legend(move |(a, b)| Circle::new((a + 10 * K as i32, b), 6 * K, color.filled()));
        chart
            .draw_series(std::iter::once(Cross::new(
                *last,
                7 * K,
                BLACK.stroke_width(2 * K),
            )))
            .drawn(plan)?
            .label("end")
            .legend(move |(a, b)| {
                Cross::new((a + 10 * K as i32, b), 7 * K, BLACK.stroke_width(2 * K))
            });
        chart
            .configure_series_labels()
            .position(least_covered_corner(&points, xr, yr).0)
            .margin(5 * K)
            .legend_area_size(24 * K)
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
    let c: PlanarDiscColumns = plan.schema(&())?;
    let table = &plan.trajectory;
    let times = table.values(c.t);
    let [x_o, z_o, phi] = c.pose[0].map(|column| table.values(column));
    let radius = plan.require("object.radius")?;
    let spacing = plan.parameter("hand.finger_spacing");
    struct Finger {
        contact: (Vec<f64>, Vec<f64>),
        tip: (Vec<f64>, Vec<f64>),
        tip_radius: f64,
    }
    let mut tips = Vec::new();
    for (i, contact) in super::planar_contacts(plan, &c, radius)
        .into_iter()
        .enumerate()
    {
        let tip_radius = plan.require(&format!("fingers[{i}].tip_radius"))?;
        let tip = match c.tip_centres {
            Some(centres) => (table.values(centres[i][0]), table.values(centres[i][1])),
            None => outward(&contact.0, &contact.1, &x_o, &z_o, tip_radius),
        };
        tips.push(Finger {
            contact,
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
    let panels = area.split_evenly((2, 3));
    let (xr, zr) = equal_aspect(tight(&xs), tight(&zs), panels[0].dim_in_pixel());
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
            .light_line_style(RGBColor(240, 240, 240).stroke_width(K / 2))
            .bold_line_style(RGBColor(220, 220, 220).stroke_width(K))
            .axis_style(BLACK.stroke_width(K))
            .set_all_tick_mark_size(5 * K)
            .draw()
            .drawn(plan)?;
        // The whole path of the centre, and the start configuration, faintly.
        chart
            .draw_series(DashedLineSeries::new(
                x_o.iter().copied().zip(z_o.iter().copied()),
                4 * K,
                4 * K,
                GRAY.stroke_width(K),
            ))
            .drawn(plan)?;
        if row > 0 {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    circle(x_o[0], z_o[0], radius),
                    GRAY.mix(0.5).stroke_width(K),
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
                        GRAY.stroke_width(4 * K),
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
                DISC_EDGE.stroke_width(2 * K),
            )))
            .drawn(plan)?;
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![
                    (cx - radius * p.cos(), cz + radius * p.sin()),
                    (cx + radius * p.cos(), cz - radius * p.sin()),
                ],
                DISC_EDGE.stroke_width(2 * K),
            )))
            .drawn(plan)?;
        chart
            .draw_series(std::iter::once(Circle::new(
                (cx + radius * p.cos(), cz - radius * p.sin()),
                4 * K,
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
                    color.stroke_width(2 * K),
                )))
                .drawn(plan)?;
            chart
                .draw_series(std::iter::once(Circle::new(
                    (f.contact.0[row], f.contact.1[row]),
                    4 * K,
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

/// The plan's [`Dynamics`], required.
fn required_dynamics(plan: &PlanFiles) -> Result<Dynamics> {
    plan.dynamics()?.ok_or_else(|| Error::Figure {
        path: plan.dir.join("plan.json"),
        reason: format!(
            "names the structure {}, which has no contact forces",
            plan.structure
        ),
    })
}

/// Draws `panels` (caption, series, y description) on a grid of at most three columns.
fn time_grid<DB: DrawingBackend>(
    plan: &PlanFiles,
    area: &Area<DB>,
    times: &[f64],
    panels: &[(String, Vec<Series>, String)],
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let columns = grid_columns(panels.len());
    let rows = panels.len().div_ceil(columns);
    let areas = area.split_evenly((rows, columns));
    for (panel, (caption, series, y_desc)) in areas.iter().zip(panels) {
        time_panel(plan, panel, caption, times, series, y_desc, None)?;
    }
    Ok(())
}

/// Figures 8 and 12: one panel per force component, one curve per finger and their sum.
fn contact_forces<DB: DrawingBackend>(plan: &PlanFiles, area: &Area<DB>) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let d = required_dynamics(plan)?;
    let table = &plan.trajectory;
    let times = table.values(d.t);
    let mut panels = Vec::new();
    for (a, axis) in d.axes.iter().enumerate() {
        let mut series = Vec::new();
        let mut net = vec![0.0; times.len()];
        for (k, finger) in d.forces.iter().enumerate() {
            let values = table.values(finger[a]);
            for (sum, v) in net.iter_mut().zip(&values) {
                *sum += v;
            }
            series.push(Series::nth(k, format!("finger {}", k + 1), values));
        }
        series.push(Series::total("sum Σ f_i".into(), net));
        panels.push((
            format!("component along {axis}"),
            series,
            format!("f_{axis} [N]"),
        ));
    }
    time_grid(plan, area, &times, &panels)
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
    let labels = ["roll φ", "pitch θ", "yaw ψ"];
    let series: Vec<Series> = angles
        .into_iter()
        .zip(labels)
        .enumerate()
        .map(|(k, (column, label))| {
            let mut s = Series::nth(k, label.into(), plan.trajectory.values(column));
            s.color = SERIES[k];
            s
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

/// Figure 13: $\cos\angle(f_i, n_i)$; constraint (25) holds where it is positive. The y-range is
/// that of the cosines and of the limit 0, so the margin to the limit shows.
fn force_normal_cosines<DB: DrawingBackend>(plan: &PlanFiles, area: &Area<DB>) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let (columns, sphere) = super::animate::special_hand_columns(plan)?;
    let table = &plan.trajectory;
    let mut series: Vec<Series> = (0..columns.fingers.len())
        .map(|k| {
            let values = (0..table.rows())
                .map(|row| columns.cosine(table.row(row), k, &sphere))
                .collect();
            Series::nth(k, format!("finger {}", k + 1), values)
        })
        .collect();
    let (lo, hi) = tight(series.iter().flat_map(|s| s.values.iter()).chain([&0.0]));
    series.push(Series {
        label: "limit: the finger lets go".into(),
        values: vec![0.0; table.rows()],
        color: CONTACT,
        dash: Dash::Pattern(6, 4),
        width: 2,
    });
    time_panel(
        plan,
        area,
        "the finger pushes where the cosine is positive",
        &table.values(columns.t),
        &series,
        "cos∠(f_i, n_i) [–]",
        Some((lo.max(-1.05), hi.min(1.05))),
    )
}

/// The joint torques: one panel per joint, one curve per finger; the unit is the joint's (N for a
/// prismatic joint, N·m for a revolute one).
fn torques<DB: DrawingBackend>(plan: &PlanFiles, area: &Area<DB>) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let d = required_dynamics(plan)?;
    let table = &plan.trajectory;
    let panels: Vec<(String, Vec<Series>, String)> = d
        .joints
        .iter()
        .map(|joint| {
            let series = joint
                .torques
                .iter()
                .enumerate()
                .map(|(k, &column)| {
                    Series::nth(k, format!("finger {}", k + 1), table.values(column))
                })
                .collect();
            (
                format!("joint {}: {}", joint.number, joint.description),
                series,
                format!("τ_i{} [{}]", joint.number, joint.kind.unit()),
            )
        })
        .collect();
    time_grid(plan, area, &table.values(d.t), &panels)
}

/// The friction use $\lVert f_{i,t}\rVert/(\mu f_i\cdot n_i)$ of every contact, against the limit 1
/// of the cone; a sample where the finger does not push ($f_i\cdot n_i \le 0$) is left out.
fn friction_use<DB: DrawingBackend>(plan: &PlanFiles, area: &Area<DB>) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let mu = plan.friction().ok_or_else(|| Error::Figure {
        path: plan.dir.join("plan.json"),
        reason: "has no friction-cone forces (`forces.method`, `forces.friction`)".into(),
    })?;
    let d = required_dynamics(plan)?;
    let normals = plan.contact_normals()?;
    let table = &plan.trajectory;
    let mut series: Vec<Series> = d
        .forces
        .iter()
        .zip(&normals)
        .enumerate()
        .map(|(k, (force, normal))| {
            let values = (0..table.rows())
                .map(|row| {
                    // the planar disc's (x, z) in the xz-plane
                    let f = match force[..] {
                        [x, z] => {
                            nalgebra::Vector3::new(table.value(row, x), 0.0, table.value(row, z))
                        }
                        _ => nalgebra::Vector3::new(
                            table.value(row, force[0]),
                            table.value(row, force[1]),
                            table.value(row, force[2]),
                        ),
                    };
                    let n = normal[row];
                    let f_n = f.dot(&n);
                    if f_n > 0.0 {
                        (f - n * f_n).norm() / (mu * f_n)
                    } else {
                        f64::NAN
                    }
                })
                .collect();
            Series::nth(k, format!("finger {}", k + 1), values)
        })
        .collect();
    let (lo, hi) = tight(
        series
            .iter()
            .flat_map(|s| s.values.iter())
            .chain([&0.0, &1.0]),
    );
    // the limit first, so that a contact on it is drawn over it
    series.insert(
        0,
        Series {
            label: "cone limit |f_t| = μ f·n".into(),
            values: vec![1.0; table.rows()],
            color: CONTACT,
            dash: Dash::Pattern(6, 4),
            width: 2,
        },
    );
    time_panel(
        plan,
        area,
        &format!("share of the friction cone used (μ = {mu})"),
        &table.values(d.t),
        &series,
        "|f_t| / (μ f·n) [–]",
        Some((lo.max(0.0), hi)),
    )
}
