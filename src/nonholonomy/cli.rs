//! `flathand analyze SYSTEM [--param k=v …] [--at q1,q2,…]`: parsing of the arguments and the
//! printable report (bracket table, ranks, growth vector, degree, rank condition; for Pfaffian
//! systems also the derived flag, and for one form the Frobenius test).

use std::fmt::Write;

use super::catalogue::{self, Model};
use super::fields::{check_point, DynVectorFields};
use super::filtration::{filtration, regularity, FiltrationOptions, DEFAULT_TOLERANCE};
use super::pfaffian::{derived_flag, frobenius, integral};
use crate::{Error, Result};

/// Number of points sampled by the regularity check of the report.
pub const REGULARITY_SAMPLES: usize = 6;
/// Radius of the regularity samples around the point.
pub const REGULARITY_RADIUS: f64 = 1e-3;

/// Parses `--param` values `name=value` into pairs. Errors name `--param` (or `--param NAME`).
pub fn parse_params(params: &[String]) -> Result<Vec<(String, f64)>> {
    params
        .iter()
        .map(|raw| {
            let (key, value) = raw.split_once('=').ok_or_else(|| {
                Error::field("--param", format!("`{raw}` is not of the form name=value"))
            })?;
            let key = key.trim();
            if key.is_empty() {
                return Err(Error::field(
                    "--param",
                    format!("`{raw}` has an empty name"),
                ));
            }
            let number: f64 = value.trim().parse().map_err(|_| {
                Error::field(
                    format!("--param {key}"),
                    format!("`{}` is not a number", value.trim()),
                )
            })?;
            if !number.is_finite() {
                return Err(Error::field(format!("--param {key}"), "must be finite"));
            }
            Ok((key.to_string(), number))
        })
        .collect()
}

/// Parses `--at q1,q2,…` for a system of dimension `dim`. Errors name `--at`.
pub fn parse_point(at: &str, dim: usize) -> Result<Vec<f64>> {
    let point = at
        .split(',')
        .map(|s| {
            s.trim()
                .parse::<f64>()
                .map_err(|_| Error::field("--at", format!("`{}` is not a number", s.trim())))
        })
        .collect::<Result<Vec<f64>>>()?;
    check_point(&point, dim, "--at")?;
    Ok(point)
}

/// The point used when `--at` is absent: $q_k = 0.1\,k$ for $k = 1..n$ (a generic point away from the
/// catalogue's singular sets).
pub fn default_point(dim: usize) -> Vec<f64> {
    (1..=dim).map(|k| 0.1 * k as f64).collect()
}

fn vector(v: &[f64]) -> String {
    let parts: Vec<String> = v
        .iter()
        .map(|&x| {
            let x = if x.abs() < 1e-14 { 0.0 } else { x };
            format!("{x:.6}")
        })
        .collect();
    format!("({})", parts.join(", "))
}

fn list(v: &[usize]) -> String {
    let parts: Vec<String> = v.iter().map(|x| x.to_string()).collect();
    parts.join(", ")
}

/// The seed documents (`/work/shared/seeds/README.md` numbering) a catalogue summary cites, from
/// the authors it names: `002` Murray, Li & Sastry (MLS), `001` Oriolo, `000` Bona, `003` the paper
/// (Kiss, Lévine & Lantos).
fn seeds_of(summary: &str) -> String {
    let cited: Vec<&str> = [
        ("paper", "003"),
        ("MLS", "002"),
        ("Oriolo", "001"),
        ("Bona", "000"),
    ]
    .into_iter()
    .filter(|(author, _)| summary.contains(author))
    .map(|(_, seed)| seed)
    .collect();
    if cited.is_empty() {
        "—".into()
    } else {
        cited.join(", ")
    }
}

/// `flathand analyze --list`: every catalogue system with its dimension n and number of input
/// fields m at its default parameters, the seed documents it comes from and its summary (which
/// names the example or equation).
///
/// # Errors
/// Those of [`catalogue::build`] for an entry whose defaults do not build (none does).
pub fn catalogue_list() -> Result<String> {
    let mut out = String::new();
    let width = catalogue::ENTRIES
        .iter()
        .map(|e| e.name.len())
        .max()
        .unwrap_or(6);
    let _ = writeln!(
        out,
        "{:<width$}  {:>2}  {:>2}  {:<14}  source",
        "system", "n", "m", "seeds"
    );
    for entry in catalogue::ENTRIES {
        let model = catalogue::build(entry.name, &[])?;
        let fields: &dyn DynVectorFields = model.fields();
        let parameters: Vec<String> = entry
            .parameters
            .iter()
            .map(|p| format!("{}={}", p.name, p.default))
            .collect();
        let _ = writeln!(
            out,
            "{:<width$}  {:>2}  {:>2}  {:<14}  {}{}",
            entry.name,
            fields.dim(),
            fields.count(),
            seeds_of(entry.summary),
            entry.summary,
            if parameters.is_empty() {
                String::new()
            } else {
                format!(" [--param {}]", parameters.join(" "))
            }
        );
    }
    Ok(out)
}

/// Runs the analysis of catalogue system `system` with raw `k=v` parameters at the point `at`
/// (comma-separated, default [`default_point`]) and returns the printable report.
pub fn analyze(system: &str, params: &[String], at: Option<&str>) -> Result<String> {
    let entry = catalogue::entry(system)?;
    let parsed = parse_params(params)?;
    let model = catalogue::build(system, &parsed)?;
    let fields: &dyn DynVectorFields = model.fields();
    let n = fields.dim();
    let q = match at {
        Some(at) => parse_point(at, n)?,
        None => default_point(n),
    };
    let options = FiltrationOptions::default();
    let result = filtration(fields, &q, &options).map_err(at_error(at))?;
    let regular = regularity(fields, &q, &options, REGULARITY_SAMPLES, REGULARITY_RADIUS)
        .map_err(at_error(at))?;

    let mut out = String::new();
    let w = &mut out;
    let _ = writeln!(w, "system: {} — {}", entry.name, entry.summary);
    let values: Vec<String> = entry
        .parameters
        .iter()
        .map(|p| {
            let v = parsed
                .iter()
                .rev()
                .find(|(k, _)| k == p.name)
                .map_or(p.default, |(_, v)| *v);
            format!("{} = {v}", p.name)
        })
        .collect();
    let _ = writeln!(
        w,
        "parameters: {}",
        if values.is_empty() {
            "none".into()
        } else {
            values.join(", ")
        }
    );
    let _ = writeln!(w, "coordinates: ({})", fields.coordinate_names().join(", "));
    let _ = writeln!(w, "point q: {}", vector(&q));
    let _ = writeln!(w, "dimension n = {n}, fields m = {}", fields.count());
    let _ = writeln!(w);
    let _ = writeln!(
        w,
        "Philip Hall brackets at q (rank tolerance {DEFAULT_TOLERANCE:e}, relative):"
    );
    let width = result
        .brackets
        .iter()
        .map(|b| b.name.len())
        .max()
        .unwrap_or(7)
        .max(7);
    let _ = writeln!(
        w,
        "  {:>3}  {:>6}  {:<width$}  {:<5}  value",
        "#", "length", "bracket", "new"
    );
    for (i, b) in result.brackets.iter().enumerate() {
        let _ = writeln!(
            w,
            "  {:>3}  {:>6}  {:<width$}  {:<5}  {}",
            i + 1,
            b.length,
            b.name,
            if b.independent { "yes" } else { "no" },
            vector(&b.value)
        );
    }
    let _ = writeln!(w);
    let ranks: Vec<String> = result
        .ranks
        .iter()
        .enumerate()
        .map(|(i, r)| format!("Δ{} = {r}", i + 1))
        .collect();
    let _ = writeln!(w, "ranks: {}", ranks.join(", "));
    let _ = writeln!(w, "growth vector: ({})", list(&result.growth_vector()));
    let _ = writeln!(
        w,
        "relative growth vector: ({})",
        list(&result.relative_growth_vector())
    );
    let _ = writeln!(
        w,
        "degree of nonholonomy: {}",
        result.degree_of_nonholonomy()
    );
    let _ = writeln!(
        w,
        "regular near q: {} ({REGULARITY_SAMPLES} samples within {REGULARITY_RADIUS:e})",
        if regular.regular {
            "yes"
        } else {
            "NO (ranks differ nearby; degree and growth vector are those at q only)"
        }
    );
    let _ = writeln!(
        w,
        "rank condition (Chow): {} (rank {} of n = {n})",
        if result.rank_condition() {
            "holds"
        } else {
            "fails"
        },
        result.ranks.last().copied().unwrap_or(0)
    );
    if let Model::Pfaffian { constraints, .. } = &model {
        let flag = derived_flag(fields, &q, DEFAULT_TOLERANCE).map_err(at_error(at))?;
        let _ = writeln!(
            w,
            "derived flag of the {} constraint(s): {{{}}} ({})",
            constraints.constraints(),
            list(&flag.dimensions),
            if flag.holonomic() {
                "holonomic"
            } else if flag.fully_nonholonomic() {
                "fully nonholonomic"
            } else {
                "partially nonholonomic"
            }
        );
        if constraints.constraints() == 1 {
            let test =
                frobenius(constraints.as_ref(), &q, DEFAULT_TOLERANCE).map_err(at_error(at))?;
            let _ = writeln!(
                w,
                "Frobenius test: max |a ∧ da| = {:.3e} ({}), max |da| = {:.3e} ({})",
                test.wedge,
                if test.integrable {
                    "integrable"
                } else {
                    "not integrable"
                },
                test.exterior_derivative,
                if test.closed { "closed" } else { "not closed" }
            );
            if test.closed {
                let origin = vec![0.0; n];
                let h = integral(constraints.as_ref(), &origin, &q, DEFAULT_TOLERANCE)
                    .map_err(at_error(at))?;
                let _ = writeln!(w, "integral h(q) - h(0) = {h:.15}");
            }
        }
    }
    Ok(out)
}

/// Errors about the point `q` are reported against `--at` on the command line.
fn at_error(at: Option<&str>) -> impl Fn(Error) -> Error + '_ {
    move |error| match error {
        Error::InvalidField { field, reason } if field == "q" => Error::InvalidField {
            field: if at.is_some() {
                "--at".into()
            } else {
                "--at (default point)".into()
            },
            reason,
        },
        other => other,
    }
}
