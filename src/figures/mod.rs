//! Pictures of a plan: the layouts of the paper's figures, the joint torques, and an animation.
//!
//! Everything here reads a *plan directory* — the files of the output contract (`docs/output-contract.md`):
//! `trajectory.csv` for the samples and `plan.json` for the structure's name and its geometry (object
//! radius, fingertip radii, finger spacing). The drawing code knows the structures only through the
//! contract's column names, so a plan written by any version of a structure, or a synthetic table with
//! the contract's columns, can be drawn. The figures are *column-driven*: the forces are "every
//! `f{i}_x`, `f{i}_y`, `f{i}_z`", the torques "every `tau{i}_{j}`", so any number of fingers works.
//!
//! | structure | figures (seed 003) |
//! | --- | --- |
//! | `planar_disc` | Figure 8: snapshots of the configuration (disc, fingertips, contact points, finger joints (40)) and the contact-force components $f_{ix}, f_{iz}$ with their sum |
//! | `sphere_plane` | Figure 9: the RPY angles $(\varphi, \theta, \psi)$ of (79) and the contact point's path $(x_C, y_C)$ on the plane |
//! | `sphere_three_planes` | Figure 10: the RPY angles; Figure 11: the contact points in the three planes' frames, (15) |
//! | `special_hand` | Figure 12: the contact-force components; Figure 13: the cosines between $f_i$ and the inward normals $n_i$, constraint (25) |
//! | every plan with `tau…` columns | the joint torques (forces for prismatic joints, N; torques for revolute ones, N·m) |
//!
//! [`plot_directory`] writes each figure as PNG (drawn with `plotters`' bitmap backend, text rasterised
//! from the DejaVu Sans font embedded in the library — no system font is read) and SVG.
//! [`animation_svg`] builds one self-contained SVG file with SMIL animation of the whole plan (see
//! [`animate`]).

pub mod animate;
mod draw;

pub use animate::{animate_directory, animation_svg};

use crate::output::read_csv;
use crate::plan::Table;
use crate::schema::Schema;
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

    /// The finger indices `i` for which the trajectory has a column `{prefix}{i}{suffix}`, ascending
    /// (e.g. `indexed("f", "_x")` → `[1, 2]` for `f1_x`, `f2_x`).
    pub fn indexed(&self, prefix: &str, suffix: &str) -> Vec<usize> {
        let mut found: Vec<usize> = self
            .trajectory
            .names()
            .iter()
            .filter_map(|name| {
                let middle = name.strip_prefix(prefix)?.strip_suffix(suffix)?;
                if middle.is_empty() || !middle.bytes().all(|b| b.is_ascii_digit()) {
                    return None;
                }
                middle.parse().ok()
            })
            .collect();
        found.sort_unstable();
        found.dedup();
        found
    }

    /// The joint-torque columns grouped by finger: `(i, [(j, name)])` for every `tau{i}_{j}`.
    pub fn torque_columns(&self) -> Vec<(usize, Vec<(usize, String)>)> {
        let mut groups: Vec<(usize, Vec<(usize, String)>)> = Vec::new();
        for name in self.trajectory.names() {
            let Some((i, j)) = name
                .strip_prefix("tau")
                .and_then(|rest| rest.split_once('_'))
                .and_then(|(i, j)| Some((i.parse::<usize>().ok()?, j.parse::<usize>().ok()?)))
            else {
                continue;
            };
            match groups.iter_mut().find(|(finger, _)| *finger == i) {
                Some((_, joints)) => joints.push((j, name.clone())),
                None => groups.push((i, vec![(j, name.clone())])),
            }
        }
        groups.sort_by_key(|(i, _)| *i);
        for (_, joints) in &mut groups {
            joints.sort_by_key(|(j, _)| *j);
        }
        groups
    }

    fn trajectory_error(&self, reason: String) -> Error {
        Error::Figure {
            path: self.dir.join("trajectory.csv"),
            reason,
        }
    }
}

/// The unit of joint `j`'s generalised force in `structure`: N for a prismatic joint, N·m for a
/// revolute one. Joints 4 and 5 of the special-morphology hand are the fingertip's roller angles
/// (docs/output-contract.md); every other joint of the paper's hands is prismatic ((40), (44)).
pub fn joint_unit(structure: &str, joint: usize) -> &'static str {
    if structure == "special_hand" && joint >= 4 {
        "N·m"
    } else {
        "N"
    }
}

/// One picture of a plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FigureKind {
    /// Figure 8, left: snapshots of the planar disc and its fingers.
    PlanarConfigurations,
    /// Figures 8 (right) and 12: the contact-force components of every finger and their sum.
    ContactForces,
    /// Figure 9: the RPY angles and the contact point's path on the plane.
    SpherePlane,
    /// Figure 10: the RPY angles of the sphere.
    Orientation,
    /// Figure 11: the contact points in the frames of the three planes.
    PlaneContacts,
    /// Figure 13: cosines between the contact forces and the inward normals.
    ForceNormalCosines,
    /// The joint torques (every `tau…` column).
    Torques,
}

/// A figure to render: its file stem, what it shows and its size in pixels.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Figure {
    /// What is drawn.
    pub kind: FigureKind,
    /// File stem: the figure is written as `{name}.png` and `{name}.svg`.
    pub name: &'static str,
    /// One line: the paper's figure number and what the picture shows.
    pub caption: &'static str,
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
}

/// Output format of a figure.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// PNG, 8-bit RGB.
    Png,
    /// SVG 1.1 text.
    Svg,
}

impl Format {
    /// The file extension.
    pub fn extension(self) -> &'static str {
        match self {
            Format::Png => "png",
            Format::Svg => "svg",
        }
    }
}

/// Height of one row of panels, pixels.
const PANEL_HEIGHT: u32 = 440;

/// The figures of a plan: those of its structure's paper figures ([`crate::structures::Registered::figures`]),
/// then the torques when the plan has `tau…` columns.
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
    let torques = plan.torque_columns();
    if !torques.is_empty() {
        let units = torque_unit_rows(plan);
        list.push(Figure {
            kind: FigureKind::Torques,
            name: "torques",
            caption: "Joint torques (generalised forces of the finger joints)",
            width: 460 * torques.len() as u32,
            height: 400 * units.len() as u32 + 40,
        });
    }
    Ok(list)
}

/// The number of fingers with force columns `f{i}_x` (at least 1), for the width of a force figure.
fn force_fingers(plan: &PlanFiles) -> u32 {
    plan.indexed("f", "_x").len().max(1) as u32
}

/// The planar disc's figures: Figure 8.
pub fn planar_disc_figures(plan: &PlanFiles) -> Vec<Figure> {
    vec![
        Figure {
            kind: FigureKind::PlanarConfigurations,
            name: "figure8_configurations",
            caption: "Figure 8: configurations of the disc and the fingers along the plan",
            width: 1500,
            height: PANEL_HEIGHT,
        },
        Figure {
            kind: FigureKind::ContactForces,
            name: "figure8_forces",
            caption: "Figure 8: contact-force components (x, z) of each finger and their sum",
            width: 420 * (force_fingers(plan) + 1),
            height: PANEL_HEIGHT,
        },
    ]
}

/// The sphere on a plane's figure: Figure 9.
pub fn sphere_plane_figures(_: &PlanFiles) -> Vec<Figure> {
    vec![Figure {
        kind: FigureKind::SpherePlane,
        name: "figure9_orientation_and_contact",
        caption: "Figure 9: RPY angles of the sphere and the contact point's path on the plane",
        width: 1100,
        height: PANEL_HEIGHT + 40,
    }]
}

/// The sphere between three planes' figures: Figures 10 and 11.
pub fn sphere_three_planes_figures(_: &PlanFiles) -> Vec<Figure> {
    vec![
        Figure {
            kind: FigureKind::Orientation,
            name: "figure10_orientation",
            caption: "Figure 10: RPY angles of the sphere",
            width: 800,
            height: PANEL_HEIGHT + 40,
        },
        Figure {
            kind: FigureKind::PlaneContacts,
            name: "figure11_contact_points",
            caption: "Figure 11: contact points in the frames of the three planes",
            width: 1380,
            height: PANEL_HEIGHT + 40,
        },
    ]
}

/// The special hand's figures: Figures 12 and 13.
pub fn special_hand_figures(plan: &PlanFiles) -> Vec<Figure> {
    vec![
        Figure {
            kind: FigureKind::ContactForces,
            name: "figure12_forces",
            caption: "Figure 12: contact-force components (x, y, z) of each finger and their sum",
            width: 420 * (force_fingers(plan) + 1),
            height: PANEL_HEIGHT,
        },
        Figure {
            kind: FigureKind::ForceNormalCosines,
            name: "figure13_force_normal_cosines",
            caption: "Figure 13: cosine between each contact force and the inward normal",
            width: 800,
            height: PANEL_HEIGHT + 40,
        },
    ]
}

/// The distinct units of the torque columns, in order of first appearance (one row of panels each).
fn torque_unit_rows(plan: &PlanFiles) -> Vec<&'static str> {
    let mut units = Vec::new();
    for (_, joints) in plan.torque_columns() {
        for (j, _) in joints {
            let unit = joint_unit(&plan.structure, j);
            if !units.contains(&unit) {
                units.push(unit);
            }
        }
    }
    units
}

/// Renders one figure of a plan into memory: PNG bytes or SVG text (as bytes).
///
/// # Errors
/// [`Error::Figure`] when a column or parameter the figure needs is missing, or drawing fails.
pub fn render(plan: &PlanFiles, figure: &Figure, format: Format) -> Result<Vec<u8>> {
    register_font()?;
    let size = (figure.width, figure.height);
    let fail = |e: String| Error::Figure {
        path: plan.dir.clone(),
        reason: format!("drawing {} failed: {e}", figure.name),
    };
    match format {
        Format::Svg => {
            let mut text = String::new();
            {
                let backend = plotters::backend::SVGBackend::with_string(&mut text, size);
                draw::figure(plan, figure, backend)?;
            }
            Ok(text.into_bytes())
        }
        Format::Png => {
            let mut pixels = vec![255u8; figure.width as usize * figure.height as usize * 3];
            {
                let backend = plotters::backend::BitMapBackend::with_buffer(&mut pixels, size);
                draw::figure(plan, figure, backend)?;
            }
            encode_png(&pixels, figure.width, figure.height).map_err(fail)
        }
    }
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
/// the files written, in order.
///
/// # Errors
/// See [`PlanFiles::read`], [`figures`] and [`render`]; [`Error::Output`] when a file cannot be
/// written. Every figure is rendered before the first file is written, so a plan that cannot be
/// drawn leaves `out` untouched; the files are written through [`crate::output::replace_files`]
/// (staged, flushed, renamed), so a failed write (a full disk) leaves every previous figure intact.
pub fn plot_directory(dir: &Path, out: &Path) -> Result<Vec<PathBuf>> {
    let plan = PlanFiles::read(dir)?;
    let mut rendered = Vec::new();
    for figure in figures(&plan)? {
        for format in [Format::Png, Format::Svg] {
            let bytes = render(&plan, &figure, format)?;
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
    fn columns_are_found_by_pattern() {
        let p = plan(&[
            "t", "f2_x", "f1_x", "f10_x", "fa_x", "f1_xx", "tau2_1", "tau1_5", "tau1_1",
        ]);
        assert_eq!(p.indexed("f", "_x"), vec![1, 2, 10]);
        let torques = p.torque_columns();
        assert_eq!(torques.len(), 2);
        assert_eq!(torques[0].1[0].1, "tau1_1");
        assert_eq!(torques[0].1[1].1, "tau1_5");
        assert_eq!(torque_unit_rows(&p), vec!["N", "N·m"]);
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
