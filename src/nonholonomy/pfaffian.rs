//! Pfaffian constraints $A(q)\dot q = 0$: a smooth null-space basis, the derived flag (paper
//! Appendix, Definitions 3 and 4), the Frobenius test of one form and the integral of an exact form
//! (Bona, *Nonholonomic constraints examples*, Examples 1 and 2).

use super::dual::{Jet, JetSpace, Scalar};
use super::fields::{
    bracket_jets, check_point, generator_jets, values, DynVectorFields, VectorFields,
};
use super::filtration::rank;
use crate::{Error, Result};

/// Pfaffian constraints $\omega_i(q)\dot q = 0$, $i = 1..p$, i.e. the rows of $A(q)$ (paper (82),
/// MLS (7.1)), written once generically over [`Scalar`].
pub trait PfaffianSystem {
    /// Dimension $n$ of the configuration space.
    fn dim(&self) -> usize;
    /// Number $p$ of constraints (rows of $A$), assumed independent.
    fn constraints(&self) -> usize;
    /// The rows of $A(q)$: `rows[i][j]` $= a_{ij}(q)$, the coefficient of $dq_j$ in $\omega_i$.
    fn eval<S: Scalar>(&self, q: &[S]) -> Vec<Vec<S>>;
    /// Names of the coordinates, for reports (default `q1 … qn`).
    fn coordinate_names(&self) -> Vec<String> {
        (1..=self.dim()).map(|i| format!("q{i}")).collect()
    }
}

/// Object-safe view of a [`PfaffianSystem`] (implemented for all of them).
pub trait DynPfaffian {
    /// Dimension $n$.
    fn dim(&self) -> usize;
    /// Number $p$ of constraints.
    fn constraints(&self) -> usize;
    /// The rows of $A(q)$ in `f64`.
    fn eval_f64(&self, q: &[f64]) -> Vec<Vec<f64>>;
    /// The rows of $A(q)$ in jets.
    fn eval_jet(&self, q: &[Jet]) -> Vec<Vec<Jet>>;
}

impl<T: PfaffianSystem> DynPfaffian for T {
    fn dim(&self) -> usize {
        PfaffianSystem::dim(self)
    }
    fn constraints(&self) -> usize {
        PfaffianSystem::constraints(self)
    }
    fn eval_f64(&self, q: &[f64]) -> Vec<Vec<f64>> {
        self.eval(q)
    }
    fn eval_jet(&self, q: &[Jet]) -> Vec<Vec<Jet>> {
        self.eval(q)
    }
}

/// Pivot threshold of the null-space elimination: a pivot smaller than this (relative to the largest
/// entry of $A(q)$) means $A(q)$ has lost rank, and the basis is reported as not finite.
pub const PIVOT_TOLERANCE: f64 = 1e-12;

/// The null-space basis $G(q)$ of $A(q)$ as a driftless system: after permuting columns so that
/// $A = [A_2\ A_1]$ with $A_2$ ($p \times p$) invertible, $G = [-A_2^{-1}A_1;\ I]$ (one field per free
/// coordinate, that coordinate's velocity being the input). The pivot columns are chosen at the
/// evaluation point by complete pivoting on the values, and the solve is carried out in the scalar
/// type, so with [`Jet`]s it is differentiated exactly. Where $A(q)$ loses rank the fields are NaN.
#[derive(Clone, Debug)]
pub struct NullSpace<P>(pub P);

impl<P: PfaffianSystem> NullSpace<P> {
    /// The free (input) coordinates chosen at `q`, 0-based.
    pub fn free_coordinates(&self, q: &[f64]) -> Vec<usize> {
        let (_, pivots) = eliminate(self.0.eval(q));
        (0..self.0.dim()).filter(|j| !pivots.contains(j)).collect()
    }
}

/// Gauss–Jordan elimination with complete pivoting on values. Returns the reduced rows (row k has 1
/// in column `pivots[k]` and 0 in the other pivot columns) and the pivot columns; `pivots` is shorter
/// than the number of rows if $A$ has lost rank.
fn eliminate<S: Scalar>(mut a: Vec<Vec<S>>) -> (Vec<Vec<S>>, Vec<usize>) {
    let p = a.len();
    let scale = a
        .iter()
        .flatten()
        .map(|x| x.value().abs())
        .fold(0.0, f64::max);
    let mut pivots = Vec::with_capacity(p);
    for k in 0..p {
        let mut best = (0.0, k, 0);
        for (r, row) in a.iter().enumerate().skip(k) {
            for (c, x) in row.iter().enumerate() {
                if !pivots.contains(&c) && x.value().abs() > best.0 {
                    best = (x.value().abs(), r, c);
                }
            }
        }
        let (size, r, c) = best;
        if size <= PIVOT_TOLERANCE * scale || size == 0.0 {
            break;
        }
        a.swap(k, r);
        let pivot = a[k][c].clone();
        let pivot_row: Vec<S> = a[k].iter().map(|x| x.clone() / pivot.clone()).collect();
        for (i, row) in a.iter_mut().enumerate() {
            if i != k {
                // Eliminate even where the value is 0: a jet may carry nonzero derivatives.
                let factor = row[c].clone();
                for (x, y) in row.iter_mut().zip(&pivot_row) {
                    *x = x.clone() - factor.clone() * y.clone();
                }
            }
        }
        a[k] = pivot_row;
        pivots.push(c);
    }
    (a, pivots)
}

impl<P: PfaffianSystem> VectorFields for NullSpace<P> {
    fn dim(&self) -> usize {
        self.0.dim()
    }
    fn count(&self) -> usize {
        self.0.dim().saturating_sub(self.0.constraints())
    }
    fn eval<S: Scalar>(&self, q: &[S]) -> Vec<Vec<S>> {
        let n = self.0.dim();
        let (reduced, pivots) = eliminate(self.0.eval(q));
        let count = n.saturating_sub(self.0.constraints());
        if pivots.len() < self.0.constraints() {
            return vec![vec![S::constant(f64::NAN); n]; count];
        }
        (0..n)
            .filter(|j| !pivots.contains(j))
            .map(|free| {
                let mut field = vec![S::constant(0.0); n];
                field[free] = S::constant(1.0);
                for (k, &c) in pivots.iter().enumerate() {
                    field[c] = -reduced[k][free].clone();
                }
                field
            })
            .collect()
    }
    fn coordinate_names(&self) -> Vec<String> {
        self.0.coordinate_names()
    }
}

/// The derived flag at a point, as dimensions of the codistributions.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DerivedFlag {
    /// $\dim I_0, \dim I_1, \dots, \dim I_N$ with $I_N = I_{N+1}$ (each listed once, as the paper
    /// writes {2, 0}).
    pub dimensions: Vec<usize>,
    /// Dimension $n$ of the configuration space.
    pub dimension: usize,
}

impl DerivedFlag {
    /// Holonomic (paper Definition 4): $\dim I_N = \dim I_0 = p$ (the constraints are integrable).
    pub fn holonomic(&self) -> bool {
        self.dimensions.len() == 1
    }

    /// Fully nonholonomic (paper Definition 4): $\dim I_N = 0$.
    pub fn fully_nonholonomic(&self) -> bool {
        self.dimensions.last() == Some(&0)
    }
}

/// The derived flag (paper Appendix, Definition 3) of the codistribution annihilating the
/// distribution $\Delta = \operatorname{span}\{g_i\}$ of `system`, at `q`.
///
/// By $d\omega(X, Y) = X\omega(Y) - Y\omega(X) - \omega([X, Y])$, a form $\omega \in I_k$ has
/// $d\omega \equiv 0 \bmod I_k$ iff $\omega$ annihilates $[\Delta^{(k)}, \Delta^{(k)}]$, where
/// $\Delta^{(k)} = I_k^\perp$. Hence $I_{k+1} = (\Delta^{(k)} + [\Delta^{(k)}, \Delta^{(k)}])^\perp$
/// and $\dim I_k = n - \operatorname{rank}\Delta^{(k)}$. At each step a basis of $\Delta^{(k)}(q)$ is
/// selected among the brackets (valid where the ranks are locally constant), and all its pairwise
/// brackets are added. Ranks use [`rank`] with `tolerance`.
pub fn derived_flag(
    system: &dyn DynVectorFields,
    q: &[f64],
    tolerance: f64,
) -> Result<DerivedFlag> {
    let n = system.dim();
    let m = system.count();
    let steps = n.saturating_sub(m) + 1;
    let generators = generator_jets(system, q, steps)?;
    let (mut basis, mut current) = select_independent(Vec::new(), generators, tolerance)?;
    let mut dimensions = vec![n - current];
    for _ in 0..steps {
        let mut candidates = Vec::new();
        for i in 0..basis.len() {
            for j in i + 1..basis.len() {
                candidates.push(bracket_jets(&basis[i], &basis[j]));
            }
        }
        let (next, next_rank) = select_independent(basis, candidates, tolerance)?;
        basis = next;
        if next_rank == current {
            break;
        }
        current = next_rank;
        dimensions.push(n - current);
    }
    Ok(DerivedFlag {
        dimensions,
        dimension: n,
    })
}

/// Greedily appends to `basis` the `candidates` that raise its rank at the point.
fn select_independent(
    basis: Vec<Vec<Jet>>,
    candidates: Vec<Vec<Jet>>,
    tolerance: f64,
) -> Result<(Vec<Vec<Jet>>, usize)> {
    let mut columns: Vec<Vec<f64>> = basis.iter().map(|f| values(f)).collect();
    let mut current = rank(&columns, tolerance);
    let mut basis = basis;
    for candidate in candidates {
        let value = values(&candidate);
        if value.iter().any(|x| !x.is_finite()) {
            return Err(Error::field("q", "a bracket is not finite at this point"));
        }
        columns.push(value);
        let r = rank(&columns, tolerance);
        if r > current {
            current = r;
            basis.push(candidate);
        } else {
            columns.pop();
        }
    }
    Ok((basis, current))
}

/// The derived flag of a Pfaffian system $A(q)\dot q = 0$ at `q`: [`derived_flag`] of its
/// null-space distribution [`NullSpace`].
pub fn pfaffian_derived_flag<P: PfaffianSystem + Clone>(
    system: &P,
    q: &[f64],
    tolerance: f64,
) -> Result<DerivedFlag> {
    derived_flag(&NullSpace(system.clone()), q, tolerance)
}

/// The Frobenius test of a single Pfaffian form $a = \sum_j a_j dq_j$ at a point.
#[derive(Clone, Debug)]
pub struct FormTest {
    /// Largest component of $da$, $(da)_{jk} = \partial_j a_k - \partial_k a_j$.
    pub exterior_derivative: f64,
    /// Largest component of the 3-form $a \wedge da$,
    /// $(a\wedge da)_{ijk} = a_i (da)_{jk} + a_j (da)_{ki} + a_k (da)_{ij}$ (zero for $n = 2$).
    pub wedge: f64,
    /// Scale used for the tolerance: $\lVert a\rVert_\infty \cdot \max_{jk}|\partial_j a_k|$ (or 1).
    pub scale: f64,
    /// $da = 0$ to tolerance: the form is closed (exact on a star-shaped domain), $a = dh$.
    pub closed: bool,
    /// $a \wedge da = 0$ to tolerance: integrable (Frobenius), $a = \mu\, dh$ for some $\mu$.
    pub integrable: bool,
}

/// Frobenius test of the single form of `form` (which must have exactly one constraint) at `q`:
/// the form is integrable (holonomic) iff $a \wedge da = 0$; closed iff $da = 0$ (Bona, Examples 1, 2:
/// equality of the mixed partial derivatives). Components are compared with `tolerance` × scale.
pub fn frobenius(form: &dyn DynPfaffian, q: &[f64], tolerance: f64) -> Result<FormTest> {
    if form.constraints() != 1 {
        return Err(Error::field(
            "system",
            format!(
                "the Frobenius test takes one form, this system has {}",
                form.constraints()
            ),
        ));
    }
    let n = form.dim();
    check_point(q, n, "q")?;
    let space = JetSpace::new(n, 1);
    let row = form.eval_jet(&space.variables_at(q)).remove(0);
    let a: Vec<f64> = row.iter().map(Scalar::value).collect();
    let grad: Vec<Vec<f64>> = row
        .iter()
        .map(|c| (0..n).map(|j| c.gradient(j)).collect())
        .collect();
    if a.iter()
        .chain(grad.iter().flatten())
        .any(|x| !x.is_finite())
    {
        return Err(Error::field("q", "the form is not finite at this point"));
    }
    // da_{jk} = ∂_j a_k − ∂_k a_j, grad[k][j] = ∂_j a_k.
    let da = |j: usize, k: usize| grad[k][j] - grad[j][k];
    let mut exterior: f64 = 0.0;
    for j in 0..n {
        for k in j + 1..n {
            exterior = exterior.max(da(j, k).abs());
        }
    }
    let mut wedge: f64 = 0.0;
    for i in 0..n {
        for j in i + 1..n {
            for k in j + 1..n {
                let w = a[i] * da(j, k) + a[j] * da(k, i) + a[k] * da(i, j);
                wedge = wedge.max(w.abs());
            }
        }
    }
    let a_norm = a.iter().map(|x| x.abs()).fold(0.0, f64::max);
    let grad_norm = grad.iter().flatten().map(|x| x.abs()).fold(0.0, f64::max);
    let scale = if a_norm * grad_norm > 0.0 {
        a_norm * grad_norm
    } else {
        1.0
    };
    let grad_scale = if grad_norm > 0.0 { grad_norm } else { 1.0 };
    Ok(FormTest {
        exterior_derivative: exterior,
        wedge,
        scale,
        closed: exterior <= tolerance * grad_scale,
        integrable: wedge <= tolerance * scale,
    })
}

/// Number of Gauss–Legendre nodes per unit of path length used by [`integral`].
pub const QUADRATURE_NODES: usize = 40;

/// Largest number of unit pieces [`integral`] integrates: a segment longer than this many units
/// (|q − base| > 10⁴) is refused rather than integrated, which bounds the work to
/// 4·10⁵ evaluations of the form (about 0.1 s).
pub const MAX_QUADRATURE_PIECES: usize = 10_000;

/// The integral $h(q) - h(q_0) = \int_0^1 a(q_0 + t(q - q_0)) \cdot (q - q_0)\, dt$ of a closed form
/// $a = dh$ along the segment from `base` to `q` (Bona, Example 1: $h = x^2 + x\sin y + y e^{-x} +
/// \sin y$). The segment is cut into pieces of length ≤ 1, each integrated by 40-node Gauss–Legendre
/// quadrature, which is exact to rounding for the smooth (analytic) forms of the catalogue.
/// Errors if the form is not closed (to `tolerance`) at `base`, at `q` or at the midpoint: only an
/// exact form has a path-independent integral; and, naming `q`, if the segment is longer than
/// [`MAX_QUADRATURE_PIECES`] (a bound on the work).
pub fn integral(form: &dyn DynPfaffian, base: &[f64], q: &[f64], tolerance: f64) -> Result<f64> {
    check_point(base, form.dim(), "base")?;
    check_point(q, form.dim(), "q")?;
    let middle: Vec<f64> = base.iter().zip(q).map(|(a, b)| 0.5 * (a + b)).collect();
    for point in [base, q, &middle] {
        if !frobenius(form, point, tolerance)?.closed {
            return Err(Error::field(
                "system",
                "the form is not closed (da ≠ 0): it has no integral h",
            ));
        }
    }
    let delta: Vec<f64> = q.iter().zip(base).map(|(a, b)| a - b).collect();
    let length = delta.iter().map(|x| x * x).sum::<f64>().sqrt();
    // (the length is infinite when the squares of far-away coordinates overflow)
    if length.is_nan() || length > MAX_QUADRATURE_PIECES as f64 {
        return Err(Error::field(
            "q",
            format!(
                "is {length:.3e} from the base point of the integral; the integral h is computed \
                 in pieces of length ≤ 1, at most {MAX_QUADRATURE_PIECES} of them, so |q − base| ≤ \
                 {MAX_QUADRATURE_PIECES:e} (Euclidean norm) is supported"
            ),
        ));
    }
    let pieces = length.ceil().max(1.0) as usize;
    let rule = crate::quadrature::GaussLegendre::new(QUADRATURE_NODES);
    let mut sum = 0.0;
    for piece in 0..pieces {
        let (from, to) = (
            piece as f64 / pieces as f64,
            (piece + 1) as f64 / pieces as f64,
        );
        sum += rule.integrate(
            |s| {
                let point: Vec<f64> = base.iter().zip(&delta).map(|(b, d)| b + s * d).collect();
                let a = form.eval_f64(&point).remove(0);
                a.iter().zip(&delta).map(|(x, d)| x * d).sum()
            },
            from,
            to,
        );
    }
    Ok(sum)
}
