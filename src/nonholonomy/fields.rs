//! Driftless control systems $\dot q = \sum_i g_i(q) u_i$ written as code, their Jacobians and Lie
//! brackets, exact to rounding by forward-mode automatic differentiation ([`super::dual`]).
//!
//! A user implements [`VectorFields`] once, generically over [`Scalar`]; the analysis functions take
//! the object-safe [`DynVectorFields`], which every [`VectorFields`] implements automatically.

use super::dual::{Jet, JetSpace, Scalar};
use crate::{Error, Result};

/// A driftless system $\dot q = g_1(q) u_1 + \dots + g_m(q) u_m$ on $\mathbb R^n$ (MLS (7.20)).
pub trait VectorFields {
    /// Dimension $n$ of the configuration space.
    fn dim(&self) -> usize;
    /// Number $m$ of vector fields (inputs).
    fn count(&self) -> usize;
    /// The fields at `q` (length [`Self::dim`]): `fields[i][k]` is component $k$ of $g_{i+1}(q)$.
    /// A field that is undefined at `q` (e.g. $\tan\varphi$ at $\varphi = \pi/2$) may return non-finite
    /// values; the analysis reports them as an error.
    fn eval<S: Scalar>(&self, q: &[S]) -> Vec<Vec<S>>;
    /// Names of the coordinates, for reports (default `q1 … qn`).
    fn coordinate_names(&self) -> Vec<String> {
        (1..=self.dim()).map(|i| format!("q{i}")).collect()
    }
}

/// Object-safe view of a [`VectorFields`], evaluated with `f64` or with [`Jet`]s. Implemented for
/// every [`VectorFields`]; the catalogue and the analysis functions work with `&dyn DynVectorFields`.
pub trait DynVectorFields {
    /// Dimension $n$ of the configuration space.
    fn dim(&self) -> usize;
    /// Number $m$ of vector fields.
    fn count(&self) -> usize;
    /// The fields at `q`, in `f64`.
    fn eval_f64(&self, q: &[f64]) -> Vec<Vec<f64>>;
    /// The fields at `q`, in jets (values and derivatives).
    fn eval_jet(&self, q: &[Jet]) -> Vec<Vec<Jet>>;
    /// Names of the coordinates.
    fn coordinate_names(&self) -> Vec<String>;
}

impl<T: VectorFields> DynVectorFields for T {
    fn dim(&self) -> usize {
        VectorFields::dim(self)
    }
    fn count(&self) -> usize {
        VectorFields::count(self)
    }
    fn eval_f64(&self, q: &[f64]) -> Vec<Vec<f64>> {
        self.eval(q)
    }
    fn eval_jet(&self, q: &[Jet]) -> Vec<Vec<Jet>> {
        self.eval(q)
    }
    fn coordinate_names(&self) -> Vec<String> {
        VectorFields::coordinate_names(self)
    }
}

/// Checks that `q` is a finite point of the right dimension; `field` names the input in the error.
pub fn check_point(q: &[f64], dim: usize, field: &str) -> Result<()> {
    if q.len() != dim {
        return Err(Error::field(
            field,
            format!("has {} coordinates, the system has {dim}", q.len()),
        ));
    }
    if let Some(i) = q.iter().position(|x| !x.is_finite()) {
        return Err(Error::field(
            field,
            format!("coordinate {} is not finite", i + 1),
        ));
    }
    Ok(())
}

/// Largest jet multiplication table (entries) the analysis builds; beyond it the cost in time and
/// memory (4 bytes an entry) is refused with an error rather than attempted.
pub const MAX_TABLE_SIZE: f64 = 2e7;

/// The generators as jets of order `order` around `q` (all partial derivatives up to `order`).
///
/// Errors if a field is not finite at `q` (a singularity of the model).
pub fn generator_jets(
    system: &dyn DynVectorFields,
    q: &[f64],
    order: usize,
) -> Result<Vec<Vec<Jet>>> {
    check_point(q, system.dim(), "q")?;
    let size = JetSpace::table_size(system.dim(), order.max(1));
    if size > MAX_TABLE_SIZE {
        return Err(Error::field(
            "max_level",
            format!(
                "jets of order {order} in {} variables need a multiplication table of {size:.3e} entries (limit {MAX_TABLE_SIZE:.0e}): lower the level or the dimension",
                system.dim()
            ),
        ));
    }
    let space = JetSpace::new(system.dim(), order.max(1));
    let fields = system.eval_jet(&space.variables_at(q));
    check_fields(&fields, system.dim(), system.count())?;
    Ok(fields)
}

fn check_fields(fields: &[Vec<Jet>], dim: usize, count: usize) -> Result<()> {
    if fields.len() != count || fields.iter().any(|f| f.len() != dim) {
        return Err(Error::field(
            "system",
            format!("must return {count} fields of {dim} components"),
        ));
    }
    for (i, field) in fields.iter().enumerate() {
        if field.iter().any(|c| !c.value().is_finite()) {
            return Err(Error::field(
                "q",
                format!("field g{} is not defined (not finite) at this point: a singularity of the model", i + 1),
            ));
        }
    }
    Ok(())
}

/// The Lie bracket of two fields given as jets: $[f, g] = \frac{\partial g}{\partial q} f -
/// \frac{\partial f}{\partial q} g$ (MLS Section 7.2.2, equation (7.4)). The result is exact to one
/// order less than its arguments.
pub fn bracket_jets(f: &[Jet], g: &[Jet]) -> Vec<Jet> {
    let n = f.len();
    (0..n)
        .map(|i| {
            let exact_zero = |x: &Jet| x.is_constant() && x.value() == 0.0;
            let mut sum = Jet::from_constant(0.0);
            for j in 0..n {
                if !g[i].is_constant() && !exact_zero(&f[j]) {
                    sum = sum + f[j].clone() * g[i].derivative(j);
                }
                if !f[i].is_constant() && !exact_zero(&g[j]) {
                    sum = sum - g[j].clone() * f[i].derivative(j);
                }
            }
            sum
        })
        .collect()
}

/// Values at the point of a field given as jets.
pub fn values(field: &[Jet]) -> Vec<f64> {
    field.iter().map(Scalar::value).collect()
}

/// The fields $g_i(q)$ in `f64`, after checking `q`.
pub fn fields_at(system: &dyn DynVectorFields, q: &[f64]) -> Result<Vec<Vec<f64>>> {
    check_point(q, system.dim(), "q")?;
    Ok(system.eval_f64(q))
}

/// The Jacobian $\partial g_i/\partial q$ at `q` (row = component, column = coordinate), by
/// forward-mode AD: `jacobian[k][j]` $= \partial g_{i,k}/\partial q_j$. `field` is 0-based.
pub fn jacobian(system: &dyn DynVectorFields, field: usize, q: &[f64]) -> Result<Vec<Vec<f64>>> {
    if field >= system.count() {
        return Err(Error::field(
            "field",
            format!("index {field} ≥ number of fields {}", system.count()),
        ));
    }
    let jets = generator_jets(system, q, 1)?;
    let n = system.dim();
    Ok(jets[field]
        .iter()
        .map(|component| (0..n).map(|j| component.gradient(j)).collect())
        .collect())
}

/// The Lie bracket $[g_a, g_b]$ of two generators (0-based indices), evaluated at `q` (MLS (7.4)).
pub fn lie_bracket(
    system: &dyn DynVectorFields,
    a: usize,
    b: usize,
    q: &[f64],
) -> Result<Vec<f64>> {
    let m = system.count();
    if a >= m || b >= m {
        return Err(Error::field(
            "field",
            format!("indices ({a}, {b}) must be < {m}"),
        ));
    }
    let jets = generator_jets(system, q, 1)?;
    Ok(values(&bracket_jets(&jets[a], &jets[b])))
}
