//! The friction-cone program of one sample reduced to its internal forces, and its fast solution.
//!
//! # Reduction
//! With $g_i = \sqrt{w_i} f_i$ the objective $\lVert f - f_{\mathrm{ref}}\rVert_W^2$ is the Euclidean
//! $\lVert g - g_{\mathrm{ref}}\rVert^2$ and the balance is $A g = w$ with $A = B W^{-1/2}$
//! ($R \times Km$). A Householder QR factorisation $A^T = Q \begin{bmatrix} U \\ 0\end{bmatrix}$
//! (nalgebra) gives the particular solution
//! $g_p = g_{\mathrm{ref}} + Q_1 U^{-T}(w - B f_{\mathrm{ref}})$ — the balancing forces nearest to the
//! reference — and an orthonormal basis $Q_2$ of the null space of $A$: the internal forces, of
//! dimension $d = Km - R$ (1 for the planar disc, 3 for three spatial fingers). Every balancing force
//! is $f = p + N z$ with $p = W^{-1/2} g_p$, $N = W^{-1/2} Q_2$, and since $g_p - g_{\mathrm{ref}}$
//! lies in the range of $A^T$, orthogonal to $Q_2$,
//! $$\lVert f - f_{\mathrm{ref}}\rVert_W^2 = \lVert g_p - g_{\mathrm{ref}}\rVert^2 + \lVert z\rVert^2 .$$
//! The program becomes the projection of the origin of $\mathbb R^d$ onto the convex set of the
//! constraints: $\min \tfrac12\lVert z\rVert^2$ s.t. $s_j = G_j z + h_j \in \mathcal K_j$, with per
//! contact $i$ the bound row $n_i^T f_i - f_{\min} \ge 0$ ($\mathcal K = \mathbb R_+$) and the cone
//! rows $(\mu_i n_i^T f_i,\ t_{i1}^T f_i,\ t_{i2}^T f_i)$ in the second-order cone (in the plane the
//! one tangent $t_i$; the two-dimensional second-order cone $|x| \le t$ is the planar friction cone).
//! The rows and tangents are those of the Clarabel program, so that the multipliers of the two are
//! the same numbers. A QR pivot $U_{kk}^2$ at or below $10^{-10}$ of the largest diagonal entry of
//! $AA^T$ (the criterion of [`super::min_norm`]) refuses the reduction: the caller falls back to
//! Clarabel.
//!
//! # Solution
//! - **One internal force and planar cones** (the planar disc): every constraint is linear in the
//!   scalar $z$, $a + b z \ge 0$; their intersection is an interval $[z_-, z_+]$ and the optimum is
//!   the projection of 0 onto it, in closed form. An empty interval reports the sample infeasible.
//! - **Otherwise** (spatial fingers): a semismooth Newton method on the KKT conditions written with
//!   the projections $\Pi_{\mathcal K}$ onto the cones (the "natural residual" of Kanzow, Ferenczi
//!   and Fukushima 2009, *SIAM J. Optim.* 20(1), who prove its local quadratic convergence for
//!   second-order-cone programs even without strict complementarity). With the multipliers
//!   $\lambda$, stationarity gives $z = G^T\lambda$ and complementarity
//!   $s \in \mathcal K,\ \lambda \in \mathcal K,\ s^T\lambda = 0$ is
//!   $F(\lambda) = s - \Pi_{\mathcal K}(s - \lambda) = 0$ with $s = GG^T\lambda + h$ (Moreau's
//!   decomposition of $s - \lambda$). Newton's step solves $\big((I - D)GG^T + D\big)\Delta\lambda
//!   = -F$, with $D$ an element of the generalised Jacobian of $\Pi_{\mathcal K}$ (block diagonal:
//!   0 or 1 for a bound row; for a cone block $x = (x_0, \bar x)$ with $|x_0| < \lVert\bar x\rVert$,
//!   $D = \tfrac12\begin{bmatrix}1 & \bar u^T\\ \bar u & (1 + x_0/\lVert\bar x\rVert) I - (x_0 /
//!   \lVert\bar x\rVert)\bar u\bar u^T\end{bmatrix}$, $\bar u = \bar x/\lVert\bar x\rVert$), by
//!   nalgebra's LU factorisation ($(1 + K)m$ unknowns: 12 for three fingers), and a backtracking
//!   line search on $\lVert F\rVert$ globalises it. Started from the previous sample's multipliers
//!   (the solution moves little between samples and the set of active constraints rarely changes),
//!   it converges quadratically, in two or three steps.
//!
//! Why this method: the program is strictly convex in $z$ (a unique optimum), it has very few
//! variables, and consecutive samples are close; a Newton method on the exact KKT conditions
//! reaches them to rounding ($\lVert F\rVert_\infty \le 10^{-12}$ of the force scale: the forces are
//! then within rounding of an exactly complementary primal–dual pair), warm-starts without the
//! centring an interior-point method needs, and its residual is a certificate: a result is accepted
//! only when $F$ vanishes to that tolerance and the forces satisfy their cones and bounds to it.
//! Otherwise (no convergence in [`MAX_NEWTON_STEPS`] steps from the previous multipliers nor from
//! zero, a singular Newton matrix, an infeasible sample) the caller solves the sample with Clarabel,
//! whose certificate of infeasibility names the contact.

// The negated comparisons refuse NaN on purpose; the index loops run over small dense matrices
// stored row-major, where the indices are the equations' own.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

use nalgebra::{DMatrix, DVector, SVector};

/// Newton steps allowed from one starting point.
pub const MAX_NEWTON_STEPS: usize = 40;

/// Relative size of the KKT residual $\lVert F\rVert_\infty$ accepted as converged, relative to the
/// force scale (the largest of $\lVert h\rVert_\infty$, $\lVert s\rVert_\infty$ and $f_{\min}$).
pub const RESIDUAL_TOLERANCE: f64 = 1e-12;

/// The data of one sample's friction-cone program that the reduced solver needs, per contact:
/// friction coefficient $\mu_i$ (margin applied), weight $w_i$, reference force, and the smallest
/// normal force.
#[derive(Debug, Clone)]
pub struct ConeData<const K: usize> {
    /// $\mu_i$ of each contact (the cone the forces must lie in).
    pub friction: Vec<f64>,
    /// $f_{\min}$, N.
    pub min_normal_force: f64,
    /// $w_i$ of each contact.
    pub weights: Vec<f64>,
    /// $f_{\mathrm{ref},i}$ of each contact, N.
    pub reference: Vec<SVector<f64, K>>,
}

/// The balancing forces of one sample as an affine function of the internal-force coordinates:
/// $f_i(z) = p_i + \sum_j N_{ij} z_j$, with $N$ orthonormal in the metric $W$.
#[derive(Debug, Clone)]
pub struct Reduction<const K: usize> {
    /// $p_i$, N.
    pub particular: Vec<SVector<f64, K>>,
    /// $N_{ij}$ at `basis[j * contacts + i]`, N per unit of $z_j$.
    pub basis: Vec<SVector<f64, K>>,
    /// $d$, the number of internal forces.
    pub dimension: usize,
}

impl<const K: usize> Reduction<K> {
    /// The forces $f_i(z)$ into `forces`.
    pub fn forces(&self, z: &[f64], forces: &mut [SVector<f64, K>]) {
        let m = forces.len();
        for (i, f) in forces.iter_mut().enumerate() {
            *f = self.particular[i];
            for (j, zj) in z.iter().enumerate() {
                *f += self.basis[j * m + i] * *zj;
            }
        }
    }
}

/// Reduces one sample: `blocks[i]` is $B_i$ ($R\times K$), `wrench` is $w$. `None` when
/// $A = BW^{-1/2}$ does not have full row rank (see the module documentation).
pub fn reduce<const R: usize, const K: usize>(
    blocks: &[nalgebra::SMatrix<f64, R, K>],
    wrench: &SVector<f64, R>,
    data: &ConeData<K>,
) -> Option<Reduction<K>> {
    let m = blocks.len();
    let n = K * m;
    if n <= R {
        return None;
    }
    let scale: Vec<f64> = data.weights.iter().map(|w| 1.0 / w.sqrt()).collect();
    // Aᵀ, n × R
    let mut at = DMatrix::<f64>::zeros(n, R);
    let mut residual = *wrench;
    for (i, b) in blocks.iter().enumerate() {
        residual -= b * data.reference[i];
        for c in 0..K {
            for r in 0..R {
                at[(i * K + c, r)] = b[(r, c)] * scale[i];
            }
        }
    }
    let largest = (0..R)
        .map(|r| at.column(r).norm_squared())
        .fold(0.0, f64::max);
    let qr = at.qr();
    let u = qr.r();
    if (0..R).any(|k| !(u[(k, k)] * u[(k, k)] > 1e-10 * largest)) {
        return None;
    }
    // x = U⁻ᵀ (w − B f_ref)
    let x = u.tr_solve_upper_triangular(&DVector::from_column_slice(residual.as_slice()))?;
    let mut qt = DMatrix::<f64>::identity(n, n);
    qr.q_tr_mul(&mut qt);
    let dimension = n - R;
    let mut particular = data.reference.clone();
    for (i, p) in particular.iter_mut().enumerate() {
        for c in 0..K {
            let mut g = 0.0;
            for r in 0..R {
                g += qt[(r, i * K + c)] * x[r];
            }
            p[c] += g * scale[i];
        }
    }
    let mut basis = vec![SVector::<f64, K>::zeros(); dimension * m];
    for j in 0..dimension {
        for i in 0..m {
            basis[j * m + i] = SVector::<f64, K>::from_fn(|c, _| qt[(R + j, i * K + c)] * scale[i]);
        }
    }
    if particular
        .iter()
        .chain(&basis)
        .any(|v| !v.iter().all(|x| x.is_finite()))
    {
        return None;
    }
    Some(Reduction {
        particular,
        basis,
        dimension,
    })
}

/// Tangent directions of a contact with inward normal `normal`: in space $t_1 = n\times e /
/// \lVert n \times e\rVert$ ($e = e_x$, or $e_y$ when $|n_x| \ge 0.9$) and $t_2 = n \times t_1$; in the
/// plane $t = (-n_z, n_x)$. The same as the Clarabel program's.
pub fn tangents<const K: usize>(normal: &SVector<f64, K>) -> [SVector<f64, K>; 2] {
    if K == 3 {
        let n = nalgebra::Vector3::new(normal[0], normal[1], normal[2]);
        let helper = if n.x.abs() < 0.9 {
            nalgebra::Vector3::x()
        } else {
            nalgebra::Vector3::y()
        };
        let t1 = n.cross(&helper).normalize();
        let t2 = n.cross(&t1);
        [
            SVector::<f64, K>::from_iterator(t1.iter().copied()),
            SVector::<f64, K>::from_iterator(t2.iter().copied()),
        ]
    } else {
        [
            SVector::<f64, K>::from_iterator([-normal[1], normal[0]]),
            SVector::<f64, K>::zeros(),
        ]
    }
}

/// The reduced conic constraints $s = Gz + h$: per contact the bound row, then the $K$ cone rows.
#[derive(Debug, Clone)]
pub struct Constraints {
    /// $G$, rows × d (row-major: `g[row * d + j]`).
    pub g: Vec<f64>,
    /// $h$.
    pub h: Vec<f64>,
    /// $d$.
    pub dimension: usize,
}

/// Rows per contact: the bound row and the $K$ cone rows.
pub const fn rows_per_contact(k: usize) -> usize {
    1 + k
}

/// The constraints of a reduced sample for the normals `normals` and the cone data.
pub fn constraints<const K: usize>(
    reduction: &Reduction<K>,
    normals: &[SVector<f64, K>],
    data: &ConeData<K>,
) -> Constraints {
    let m = normals.len();
    let d = reduction.dimension;
    let per = rows_per_contact(K);
    let mut g = vec![0.0; m * per * d];
    let mut h = vec![0.0; m * per];
    for (i, n) in normals.iter().enumerate() {
        let t = tangents(n);
        let mu = data.friction[i];
        let p = &reduction.particular[i];
        let first = i * per;
        let rows: [(SVector<f64, K>, f64); 4] = [(*n, 1.0), (*n, mu), (t[0], 1.0), (t[1], 1.0)];
        for (k, (direction, factor)) in rows.iter().take(per).enumerate() {
            let row = first + k;
            h[row] = factor * direction.dot(p);
            for j in 0..d {
                g[row * d + j] = factor * direction.dot(&reduction.basis[j * m + i]);
            }
        }
        h[first] -= data.min_normal_force;
    }
    Constraints { g, h, dimension: d }
}

/// Outcome of the fast solver on one sample.
#[derive(Debug, Clone, PartialEq)]
pub enum Fast {
    /// Solved: the internal-force coordinates $z$ (and the multipliers, for the next warm start),
    /// with the Newton steps taken (0 for the closed form).
    Solved {
        /// $z$.
        z: Vec<f64>,
        /// $\lambda$ (empty for the closed form).
        multipliers: Vec<f64>,
        /// Newton steps.
        steps: usize,
    },
    /// The closed form found no admissible $z$.
    Infeasible,
    /// The Newton method did not converge.
    NotConverged,
}

/// The closed form with one internal force and planar cones ($K = 2$, $d = 1$).
pub fn closed_form(constraints: &Constraints, contacts: usize) -> Fast {
    debug_assert_eq!(constraints.dimension, 1);
    let (g, h) = (&constraints.g, &constraints.h);
    let (mut low, mut high) = (f64::NEG_INFINITY, f64::INFINITY);
    let mut feasible = true;
    let mut bound = |a: f64, b: f64| {
        // a + b z ≥ 0
        if b > 0.0 {
            low = low.max(-a / b);
        } else if b < 0.0 {
            high = high.min(-a / b);
        } else if !(a >= 0.0) {
            feasible = false;
        }
    };
    for i in 0..contacts {
        let first = 3 * i;
        bound(h[first], g[first]);
        bound(h[first + 1] - h[first + 2], g[first + 1] - g[first + 2]);
        bound(h[first + 1] + h[first + 2], g[first + 1] + g[first + 2]);
    }
    if !feasible || !(low <= high) {
        return Fast::Infeasible;
    }
    Fast::Solved {
        z: vec![0.0_f64.clamp(low, high)],
        multipliers: Vec::new(),
        steps: 0,
    }
}

/// Projection of `x` onto the cone of the block starting at `x[0]` (length 1: $\mathbb R_+$;
/// otherwise the second-order cone $\lVert \bar x\rVert \le x_0$), into `projection`, and an element
/// of its generalised Jacobian into `jacobian` (row-major, `len × len`).
fn project(x: &[f64], projection: &mut [f64], jacobian: &mut [f64]) {
    let len = x.len();
    jacobian.iter_mut().for_each(|v| *v = 0.0);
    if len == 1 {
        if x[0] > 0.0 {
            projection[0] = x[0];
            jacobian[0] = 1.0;
        } else {
            projection[0] = 0.0;
        }
        return;
    }
    let x0 = x[0];
    let r = x[1..].iter().map(|v| v * v).sum::<f64>().sqrt();
    if r <= x0 {
        projection.copy_from_slice(x);
        for k in 0..len {
            jacobian[k * len + k] = 1.0;
        }
    } else if r <= -x0 {
        projection.iter_mut().for_each(|v| *v = 0.0);
    } else {
        let a = 0.5 * (x0 + r);
        projection[0] = a;
        for k in 1..len {
            projection[k] = a * x[k] / r;
        }
        jacobian[0] = 0.5;
        for k in 1..len {
            let u = x[k] / r;
            jacobian[k] = 0.5 * u;
            jacobian[k * len] = 0.5 * u;
            for l in 1..len {
                let ul = x[l] / r;
                jacobian[k * len + l] = -0.5 * (x0 / r) * u * ul;
            }
            jacobian[k * len + k] += a / r;
        }
    }
}

/// Newton's direction $J\Delta\lambda = $ `rhs`, with the rows of the blocks where $D = I$ (inactive
/// constraints: there $J$'s row is the unit row, so $\Delta\lambda_r = \mathrm{rhs}_r$) eliminated
/// first and nalgebra's LU factorisation on the rest. `block` holds the $D$ blocks as
/// [`Newton::evaluate`] writes them.
fn newton_direction(
    jacobian: &DMatrix<f64>,
    rhs: &DVector<f64>,
    block: &[f64],
    per: usize,
) -> Option<DVector<f64>> {
    let rows = rhs.len();
    let cone = per - 1;
    let mut unit = vec![false; rows];
    for i in 0..rows / per {
        let first = i * per;
        unit[first] = block[first * per] == 1.0;
        let d = &block[first * per + 1..first * per + 1 + cone * cone];
        let identity =
            (0..cone).all(|a| (0..cone).all(|b| d[a * cone + b] == if a == b { 1.0 } else { 0.0 }));
        for flag in &mut unit[first + 1..first + per] {
            *flag = identity;
        }
    }
    let rest: Vec<usize> = (0..rows).filter(|&r| !unit[r]).collect();
    let mut direction = DVector::<f64>::zeros(rows);
    for r in 0..rows {
        if unit[r] {
            direction[r] = rhs[r];
        }
    }
    if rest.is_empty() {
        return Some(direction);
    }
    let n = rest.len();
    let mut matrix = DMatrix::<f64>::zeros(n, n);
    let mut right = DVector::<f64>::zeros(n);
    for (a, &r) in rest.iter().enumerate() {
        let mut v = rhs[r];
        for c in 0..rows {
            if unit[c] {
                v -= jacobian[(r, c)] * direction[c];
            }
        }
        right[a] = v;
        for (b, &c) in rest.iter().enumerate() {
            matrix[(a, b)] = jacobian[(r, c)];
        }
    }
    let solved = matrix.lu().solve(&right)?;
    for (a, &r) in rest.iter().enumerate() {
        direction[r] = solved[a];
    }
    Some(direction)
}

/// Workspace of the Newton method (reused between samples).
#[derive(Debug, Clone, Default)]
pub struct Newton {
    gram: Vec<f64>,
    s: Vec<f64>,
    x: Vec<f64>,
    projection: Vec<f64>,
    residual: Vec<f64>,
    block: Vec<f64>,
    trial: Vec<f64>,
}

impl Newton {
    /// $s = GG^T\lambda + h$ and the residual $F = s - \Pi(s - \lambda)$ into the workspace; returns
    /// $\lVert F\rVert_\infty$ and the scale of the forces (for the tolerance). With `jacobian`,
    /// also the blocks of $D$.
    fn evaluate(
        &mut self,
        c: &Constraints,
        per: usize,
        lambda: &[f64],
        jacobian: bool,
    ) -> (f64, f64, f64) {
        let rows = c.h.len();
        for r in 0..rows {
            let mut v = c.h[r];
            for (l, lam) in lambda.iter().enumerate() {
                v += self.gram[r * rows + l] * lam;
            }
            self.s[r] = v;
            self.x[r] = v - lambda[r];
        }
        let mut scale: f64 = 0.0;
        for r in 0..rows {
            scale = scale.max(c.h[r].abs()).max(self.s[r].abs());
        }
        for i in 0..rows / per {
            let first = i * per;
            // bound row
            let mut scratch = [0.0; 16];
            project(
                &self.x[first..first + 1],
                &mut self.projection[first..first + 1],
                &mut scratch[..1],
            );
            if jacobian {
                self.block[first * per] = scratch[0];
            }
            let cone = per - 1;
            project(
                &self.x[first + 1..first + per],
                &mut self.projection[first + 1..first + per],
                &mut scratch[..cone * cone],
            );
            if jacobian {
                self.block[first * per + 1..first * per + 1 + cone * cone]
                    .copy_from_slice(&scratch[..cone * cone]);
            }
        }
        let mut norm: f64 = 0.0;
        let mut squared = 0.0;
        for r in 0..rows {
            self.residual[r] = self.s[r] - self.projection[r];
            norm = norm.max(self.residual[r].abs());
            squared += self.residual[r] * self.residual[r];
        }
        (norm, squared.sqrt(), scale)
    }

    /// Solves the reduced program from the multipliers `lambda` (updated in place) by semismooth
    /// Newton steps; the floor $f_{\min}$ enters the tolerance's scale.
    pub fn solve(&mut self, c: &Constraints, per: usize, floor: f64, lambda: &mut [f64]) -> Fast {
        let rows = c.h.len();
        let d = c.dimension;
        debug_assert_eq!(lambda.len(), rows);
        self.gram.resize(rows * rows, 0.0);
        for r in 0..rows {
            for l in 0..rows {
                let mut v = 0.0;
                for j in 0..d {
                    v += c.g[r * d + j] * c.g[l * d + j];
                }
                self.gram[r * rows + l] = v;
            }
        }
        for v in [
            &mut self.s,
            &mut self.x,
            &mut self.projection,
            &mut self.residual,
            &mut self.trial,
        ] {
            v.resize(rows, 0.0);
        }
        // per contact: 1 + (per − 1)² entries of D (bound, then the cone block)
        self.block.resize(rows * per, 0.0);
        let cone = per - 1;
        let mut jacobian = DMatrix::<f64>::zeros(rows, rows);
        let (mut norm, mut euclidean, mut scale) = self.evaluate(c, per, lambda, true);
        for step in 0..=MAX_NEWTON_STEPS {
            if norm <= RESIDUAL_TOLERANCE * scale.max(floor).max(f64::MIN_POSITIVE) {
                let mut z = vec![0.0; d];
                for (r, lam) in lambda.iter().enumerate() {
                    for j in 0..d {
                        z[j] += c.g[r * d + j] * lam;
                    }
                }
                return Fast::Solved {
                    z,
                    multipliers: lambda.to_vec(),
                    steps: step,
                };
            }
            if step == MAX_NEWTON_STEPS || !norm.is_finite() {
                break;
            }
            // J = (I − D) GGᵀ + D, block row by block row
            for i in 0..rows / per {
                let first = i * per;
                let mut dblock = [[0.0; 4]; 4];
                dblock[0][0] = self.block[first * per];
                for a in 0..cone {
                    for b in 0..cone {
                        dblock[1 + a][1 + b] = self.block[first * per + 1 + a * cone + b];
                    }
                }
                for a in 0..per {
                    for col in 0..rows {
                        let mut v = self.gram[(first + a) * rows + col];
                        for b in 0..per {
                            v -= dblock[a][b] * self.gram[(first + b) * rows + col];
                        }
                        jacobian[(first + a, col)] = v;
                    }
                    for b in 0..per {
                        jacobian[(first + a, first + b)] += dblock[a][b];
                    }
                }
            }
            let rhs = DVector::from_iterator(rows, self.residual.iter().map(|v| -v));
            // Newton's step; where it is not defined or does not decrease ‖F‖ (a singular element
            // of the generalised Jacobian, far from the solution), Levenberg–Marquardt steps
            // (JᵀJ + νI) Δλ = −JᵀF with ν = ‖F‖₂/scale, then 100 and 10⁴ times that
            let relative = euclidean / scale.max(floor).max(f64::MIN_POSITIVE);
            let mut accepted = false;
            for regularisation in [0.0, relative, 1e2 * relative, 1e4 * relative] {
                let direction = if regularisation == 0.0 {
                    newton_direction(&jacobian, &rhs, &self.block, per)
                } else {
                    let mut normal = jacobian.tr_mul(&jacobian);
                    for r in 0..rows {
                        normal[(r, r)] += regularisation;
                    }
                    normal.cholesky().map(|c| c.solve(&jacobian.tr_mul(&rhs)))
                };
                let Some(direction) = direction else {
                    continue;
                };
                if !direction.iter().all(|v| v.is_finite()) {
                    continue;
                }
                // backtracking on ‖F‖₂
                let mut alpha = 1.0;
                accepted = loop {
                    for r in 0..rows {
                        self.trial[r] = lambda[r] + alpha * direction[r];
                    }
                    let trial = std::mem::take(&mut self.trial);
                    let (n, e, s) = self.evaluate(c, per, &trial, true);
                    self.trial = trial;
                    if e <= (1.0 - 1e-4 * alpha) * euclidean
                        || n <= RESIDUAL_TOLERANCE * s.max(floor)
                    {
                        (norm, euclidean, scale) = (n, e, s);
                        break true;
                    }
                    alpha *= 0.5;
                    if alpha < 1.0 / 1024.0 {
                        break false;
                    }
                };
                if accepted {
                    break;
                }
            }
            if !accepted {
                break;
            }
            lambda.copy_from_slice(&self.trial);
        }
        Fast::NotConverged
    }
}

/// Barrier parameter growth between the centring steps of [`barrier_start`].
const BARRIER_GROWTH: f64 = 20.0;

/// The logarithmic barrier of the constraints $s = \tilde G y + h$ — $-\log s$ for a bound row and
/// $-\log(x_0^2 - \lVert\bar x\rVert^2)$ for a cone block — with its gradient and Hessian in $y$
/// added to `gradient` and `hessian` (row-major, p × p). `None` outside the interior.
fn barrier_terms(
    g: &[f64],
    h: &[f64],
    per: usize,
    y: &[f64],
    mut derivatives: Option<(&mut [f64], &mut [f64])>,
) -> Option<f64> {
    let p = y.len();
    let rows = h.len();
    let mut value = 0.0;
    let mut x = [0.0; 4];
    for i in 0..rows / per {
        let first = i * per;
        for (k, xk) in x.iter_mut().take(per).enumerate() {
            let row = first + k;
            *xk = h[row] + (0..p).map(|j| g[row * p + j] * y[j]).sum::<f64>();
        }
        // the bound row
        if !(x[0] > 0.0) {
            return None;
        }
        value -= x[0].ln();
        let cone = &x[1..per];
        let psi = cone[0] * cone[0] - cone[1..].iter().map(|v| v * v).sum::<f64>();
        if !(cone[0] > 0.0 && psi > 0.0) {
            return None;
        }
        value -= psi.ln();
        if let Some((gradient, hessian)) = derivatives.as_mut() {
            let a = &g[first * p..(first + 1) * p];
            for j in 0..p {
                gradient[j] -= a[j] / x[0];
                for l in 0..p {
                    hessian[j * p + l] += a[j] * a[l] / (x[0] * x[0]);
                }
            }
            // ∇ₓ(−log ψ) = −2Jx/ψ, ∇²ₓ = −2J/ψ + 4(Jx)(Jx)ᵀ/ψ², J = diag(1, −1, …)
            let k = per - 1;
            let mut jx = [0.0; 3];
            for r in 0..k {
                jx[r] = if r == 0 { cone[0] } else { -cone[r] };
            }
            let rows_g = |r: usize| &g[(first + 1 + r) * p..(first + 2 + r) * p];
            for r in 0..k {
                let gr = rows_g(r);
                for j in 0..p {
                    gradient[j] -= 2.0 * jx[r] * gr[j] / psi;
                }
            }
            for r in 0..k {
                for q in 0..k {
                    let j_rq = if r == q {
                        if r == 0 {
                            1.0
                        } else {
                            -1.0
                        }
                    } else {
                        0.0
                    };
                    let coefficient = -2.0 * j_rq / psi + 4.0 * jx[r] * jx[q] / (psi * psi);
                    if coefficient == 0.0 {
                        continue;
                    }
                    let (gr, gq) = (rows_g(r), rows_g(q));
                    for j in 0..p {
                        for l in 0..p {
                            hessian[j * p + l] += coefficient * gr[j] * gq[l];
                        }
                    }
                }
            }
        }
    }
    Some(value)
}

/// Minimises $t\,(c^Ty + \tfrac{q}{2}\lVert y\rVert^2) + \text{barrier}(y)$ by damped Newton steps
/// from the interior point `y` (updated), to a Newton decrement of 1e-9 or 50 steps. `false` when a
/// Newton system cannot be solved.
#[allow(clippy::too_many_arguments)]
fn centre(
    g: &[f64],
    h: &[f64],
    per: usize,
    linear: &[f64],
    quadratic: f64,
    t: f64,
    y: &mut [f64],
    mut stop: impl FnMut(&[f64]) -> bool,
) -> bool {
    let p = y.len();
    let objective = |y: &[f64]| {
        barrier_terms(g, h, per, y, None).map(|b| {
            let own: f64 = (0..p)
                .map(|j| linear[j] * y[j] + 0.5 * quadratic * y[j] * y[j])
                .sum();
            t * own + b
        })
    };
    let mut gradient = vec![0.0; p];
    let mut hessian = vec![0.0; p * p];
    let mut trial = vec![0.0; p];
    for _ in 0..50 {
        if stop(y) {
            return true;
        }
        gradient.iter_mut().for_each(|v| *v = 0.0);
        hessian.iter_mut().for_each(|v| *v = 0.0);
        let Some(barrier) =
            barrier_terms(g, h, per, y, Some((&mut gradient[..], &mut hessian[..])))
        else {
            return false;
        };
        let current = t
            * (0..p)
                .map(|j| linear[j] * y[j] + 0.5 * quadratic * y[j] * y[j])
                .sum::<f64>()
            + barrier;
        for j in 0..p {
            gradient[j] += t * (linear[j] + quadratic * y[j]);
            hessian[j * p + j] += t * quadratic;
        }
        let matrix = DMatrix::from_row_slice(p, p, &hessian);
        let Some(cholesky) = matrix.cholesky() else {
            return false;
        };
        let step = cholesky.solve(&DVector::from_column_slice(&gradient));
        let decrement: f64 = step.dot(&DVector::from_column_slice(&gradient));
        if !decrement.is_finite() {
            return false;
        }
        if decrement <= 2e-9 {
            return true;
        }
        let mut alpha = 1.0;
        loop {
            for j in 0..p {
                trial[j] = y[j] - alpha * step[j];
            }
            if let Some(value) = objective(&trial) {
                if value <= current - 0.25 * alpha * decrement {
                    break;
                }
            }
            alpha *= 0.5;
            if alpha < 1e-12 {
                return false;
            }
        }
        y.copy_from_slice(&trial);
    }
    true
}

/// A starting point for [`Newton::solve`] when no earlier sample gives one: a barrier method on the
/// reduced program. Phase I minimises $\sigma$ over $(z, \sigma)$ with every constraint relaxed by
/// $\sigma$ (bound rows $s + \sigma$, cone blocks $(x_0 + \sigma, \bar x)$) until $\sigma < 0$, an
/// interior point; when $\sigma - \nu/t > 0$ ($\nu = 3m$ the barrier parameter) no admissible
/// force exists. Phase II follows the central path of $\tfrac t2\lVert z\rVert^2 +$ barrier, $t$ grown
/// by 20, to a duality gap $\nu/t$ of $10^{-8}$ of the squared force scale; the barrier's dual
/// estimates ($1/(ts)$ for a bound row, $\tfrac{2}{t\psi}(x_0, -\bar x)$ for a cone block,
/// $\psi = x_0^2 - \lVert\bar x\rVert^2$) are the multipliers returned, which Newton's method then
/// refines to the exact optimum. `None`: no interior point found (infeasible, or the Newton
/// systems failed).
pub fn barrier_start(c: &Constraints, per: usize, scale: f64) -> Option<Vec<f64>> {
    let d = c.dimension;
    let rows = c.h.len();
    let contacts = rows / per;
    let nu = 3.0 * contacts as f64;
    let scale = scale.max(f64::MIN_POSITIVE);
    // phase I: y = (z, σ), G̃ = [G | e] with e = 1 on bound rows and x₀ rows
    let p = d + 1;
    let mut extended = vec![0.0; rows * p];
    for r in 0..rows {
        extended[r * p..r * p + d].copy_from_slice(&c.g[r * d..(r + 1) * d]);
        let k = r % per;
        extended[r * p + d] = if k <= 1 { 1.0 } else { 0.0 };
    }
    let mut worst: f64 = 0.0;
    for i in 0..contacts {
        let first = i * per;
        let x0 = c.h[first + 1];
        let tangential = c.h[first + 2..first + per]
            .iter()
            .map(|v| v * v)
            .sum::<f64>()
            .sqrt();
        worst = worst.max(-c.h[first]).max(tangential - x0);
    }
    let mut y = vec![0.0; p];
    y[d] = worst + scale;
    let mut linear = vec![0.0; p];
    linear[d] = 1.0;
    let mut t = 1.0 / scale;
    let mut interior = false;
    for _ in 0..40 {
        let ok = centre(&extended, &c.h, per, &linear, 0.0, t, &mut y, |y| {
            y[d] < 0.0
        });
        if !ok {
            return None;
        }
        if y[d] < 0.0 {
            interior = true;
            break;
        }
        if y[d] - nu / t > 0.0 {
            return None;
        }
        t *= BARRIER_GROWTH;
    }
    if !interior {
        return None;
    }
    // phase II
    let mut z = y[..d].to_vec();
    let zero = vec![0.0; d];
    let mut t = 1.0 / (scale * scale);
    loop {
        if !centre(&c.g, &c.h, per, &zero, 1.0, t, &mut z, |_| false) {
            return None;
        }
        if nu / t <= 1e-8 * scale * scale {
            break;
        }
        t *= BARRIER_GROWTH;
    }
    // dual estimates
    let mut lambda = vec![0.0; rows];
    for i in 0..contacts {
        let first = i * per;
        let mut x = [0.0; 4];
        for (k, xk) in x.iter_mut().take(per).enumerate() {
            let row = first + k;
            *xk = c.h[row] + (0..d).map(|j| c.g[row * d + j] * z[j]).sum::<f64>();
        }
        lambda[first] = 1.0 / (t * x[0]);
        let psi = x[1] * x[1] - x[2..per].iter().map(|v| v * v).sum::<f64>();
        lambda[first + 1] = 2.0 * x[1] / (t * psi);
        for k in 2..per {
            lambda[first + k] = -2.0 * x[k] / (t * psi);
        }
    }
    Some(lambda)
}
