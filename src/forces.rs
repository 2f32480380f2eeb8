//! Contact force distribution: which forces the fingers apply so that the object follows its plan.
//!
//! The object's Newton–Euler equations (33)–(34) of seed 003 are linear in the contact forces,
//! $$B f = w,\qquad B = \begin{bmatrix} B_1 & \cdots & B_m \end{bmatrix},$$
//! with one block $B_i$ per contact — the identity for the force rows and $[r_i\times]$ for the moment
//! rows, $r_i$ the contact vector in the base frame (docs/output-contract.md, misprint 5) — and the wrench
//! $w$ that the planned motion requires (mass times acceleration plus gravity, inertia times angular
//! acceleration). Planar structures have 3 rows and 2 columns per contact ((73)); spatial ones 6 rows
//! and 3 columns per contact (Example 6).
//!
//! [`min_norm`] gives the forces of least Euclidean norm, $f = B^T (B B^T)^{-1} w$ (74): they carry no
//! internal (squeezing) force, so they may pull on the object — the reports say so.
//!
//! The computation works block by block on fixed-size nalgebra matrices: $B B^T = \sum_i B_i B_i^T$ is
//! $R \times R$ whatever the number of contacts, is factored by Cholesky, and $f_i = B_i^T \lambda$.
//! For spatial point contacts [`spatial_min_norm`] gives the same forces from the contact vectors
//! alone, by the block structure of $BB^T$ (a 3×3 Schur complement about the contacts' centroid).
//! Nothing is allocated.

use nalgebra::{SMatrix, SVector};

/// Minimum-norm contact forces (74): solves $B B^T \lambda = w$ by Cholesky and writes
/// $f_i = B_i^T \lambda$ into `forces` (one entry per block).
///
/// `blocks[i]` is $B_i$ (R × K: R equation rows, K force components per contact). Returns `None`
/// when $B B^T$ is not positive definite — a Cholesky pivot below 1e-10 of the largest diagonal
/// entry — i.e. the contacts cannot resist every wrench (e.g. two contacts at the same point).
pub fn min_norm<const R: usize, const K: usize>(
    blocks: &[SMatrix<f64, R, K>],
    wrench: &SVector<f64, R>,
    forces: &mut [SVector<f64, K>],
) -> Option<()> {
    debug_assert_eq!(blocks.len(), forces.len());
    let lambda = min_norm_multiplier(blocks, wrench)?;
    for (f, b) in forces.iter_mut().zip(blocks) {
        *f = b.transpose() * lambda;
    }
    Some(())
}

/// The multiplier $\lambda = (B B^T)^{-1} w$ of the minimum-norm forces $f_i = B_i^T\lambda$, or
/// `None` when $B B^T$ is singular (see [`min_norm`]).
pub fn min_norm_multiplier<const R: usize, const K: usize>(
    blocks: &[SMatrix<f64, R, K>],
    wrench: &SVector<f64, R>,
) -> Option<SVector<f64, R>> {
    let mut gram = SMatrix::<f64, R, R>::zeros();
    for b in blocks {
        gram += b * b.transpose();
    }
    let cholesky = gram.cholesky()?;
    // A Gram matrix that is singular to rounding (coincident contacts) can still factor with a tiny
    // pivot; refuse it when a pivot is below 1e-10 of the largest diagonal entry (relative).
    let largest = gram.diagonal().max();
    let l = cholesky.l_dirty();
    if (0..R).any(|i| l[(i, i)] * l[(i, i)] <= 1e-10 * largest) {
        return None;
    }
    Some(cholesky.solve(wrench))
}

/// Minimum-norm contact forces (74) of spatial point contacts (Example 6), $f = B^T(BB^T)^{-1}w$ with
/// $B_i = [I;\ [r_i\times]]$, from the contact vectors `levers` ($r_i = c_i - p_o$, m, $K_b$) and the
/// wrench $w = (w_f, w_m)$ (N, N m), into `forces` (N, $K_b$, one per contact).
///
/// The same forces as [`min_norm`] with the blocks [`spatial_block`]`(r_i)`, by the structure of
/// $B$ instead of a 6×6 factorisation. With $\bar r = \frac1m\sum_i r_i$ and $\rho_i = r_i - \bar r$,
/// $$BB^T = \begin{bmatrix} mI & -[m\bar r\times] \\
/// [m\bar r\times] & \sum_i [r_i\times]\,[r_i\times]^T \end{bmatrix},$$
/// whose Schur complement is $C = \sum_i [\rho_i\times]\,[\rho_i\times]^T
/// = \sum_i(\lVert\rho_i\rVert^2 I - \rho_i\rho_i^T)$ (3×3). Eliminating the force block,
/// $C\mu = w_m - \bar r\times w_f$ (the moment about the centroid of the contacts) and
/// $$f_i = \frac{w_f}{m} + \mu\times\rho_i:$$
/// an equal share of the net force plus the forces that turn the object about the centroid.
///
/// Returns `None` under the criterion of [`min_norm`]: a pivot of the Cholesky factorisation of
/// $BB^T$ (in row order, the first three are $m$, the last three those of $C$) at or below 1e-10 of
/// the largest diagonal entry of $BB^T$. This is the case of two fingers, where $C$ has rank 2
/// (no moment about the line through the contacts), and of coincident contacts.
pub fn spatial_min_norm(
    levers: &[nalgebra::Vector3<f64>],
    wrench: &SVector<f64, 6>,
    forces: &mut [nalgebra::Vector3<f64>],
) -> Option<()> {
    use nalgebra::Vector3;
    debug_assert_eq!(levers.len(), forces.len());
    let m = levers.len() as f64;
    let mut sum = Vector3::zeros();
    let mut squares = Vector3::zeros();
    for r in levers {
        sum += r;
        squares += r.component_mul(r);
    }
    let centroid = sum / m;
    // the diagonal of BBᵀ: m three times, then Σ(|r_i|² − r_ik²)
    let total = squares.x + squares.y + squares.z;
    let largest = m.max(total - squares.min());
    let tolerance = 1e-10 * largest;
    // C, upper triangle
    let (mut c00, mut c11, mut c22, mut c01, mut c02, mut c12) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for r in levers {
        let rho = r - centroid;
        let (x, y, z) = (rho.x, rho.y, rho.z);
        c00 += y * y + z * z;
        c11 += x * x + z * z;
        c22 += x * x + y * y;
        c01 -= x * y;
        c02 -= x * z;
        c12 -= y * z;
    }
    // Cholesky C = L Lᵀ, refusing small pivots (written so that NaN refuses too)
    let positive = |pivot: f64| pivot > tolerance;
    if !positive(m) || !positive(c00) {
        return None;
    }
    let l00 = c00.sqrt();
    let (l10, l20) = (c01 / l00, c02 / l00);
    let d1 = c11 - l10 * l10;
    if !positive(d1) {
        return None;
    }
    let l11 = d1.sqrt();
    let l21 = (c12 - l20 * l10) / l11;
    let d2 = c22 - l20 * l20 - l21 * l21;
    if !positive(d2) {
        return None;
    }
    let l22 = d2.sqrt();
    let force = Vector3::new(wrench[0], wrench[1], wrench[2]);
    let moment = Vector3::new(wrench[3], wrench[4], wrench[5]);
    let b = moment - centroid.cross(&force);
    let y0 = b.x / l00;
    let y1 = (b.y - l10 * y0) / l11;
    let y2 = (b.z - l20 * y0 - l21 * y1) / l22;
    let mu2 = y2 / l22;
    let mu1 = (y1 - l21 * mu2) / l11;
    let mu0 = (y0 - l10 * mu1 - l20 * mu2) / l00;
    let mu = Vector3::new(mu0, mu1, mu2);
    let share = force / m;
    for (f, r) in forces.iter_mut().zip(levers) {
        *f = share + mu.cross(&(r - centroid));
    }
    Some(())
}

/// The block $B_i$ of a planar contact (73): force rows $(f_x, f_z)$ and the moment about +y,
/// $r_z f_x - r_x f_z$, for the contact vector $r_i = (r_x, r_z)$ in the base frame.
pub fn planar_block(r: &nalgebra::Vector2<f64>) -> SMatrix<f64, 3, 2> {
    SMatrix::<f64, 3, 2>::new(1.0, 0.0, 0.0, 1.0, r.y, -r.x)
}

/// The block $B_i$ of a spatial contact (Example 6): identity for the force rows and $[r_i\times]$ for
/// the moment rows, with $r_i$ in the base frame.
pub fn spatial_block(r: &nalgebra::Vector3<f64>) -> SMatrix<f64, 6, 3> {
    let mut b = SMatrix::<f64, 6, 3>::zeros();
    b.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&nalgebra::Matrix3::identity());
    b.fixed_view_mut::<3, 3>(3, 0).copy_from(&r.cross_matrix());
    b
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Vector2, Vector3};

    #[test]
    fn planar_min_norm_balances_and_is_orthogonal_to_the_internal_force() {
        let r = [Vector2::new(-0.04, -0.03), Vector2::new(0.05, -0.01)];
        let blocks = [planar_block(&r[0]), planar_block(&r[1])];
        let w = SVector::<f64, 3>::new(0.3, 2.0, -0.01);
        let mut f = [SVector::<f64, 2>::zeros(); 2];
        min_norm(&blocks, &w, &mut f).unwrap();
        let balance = blocks[0] * f[0] + blocks[1] * f[1];
        assert!((balance - w).norm() < 1e-14);
        // the internal force squeezes along the line between the contacts: f1 = e, f2 = −e
        let e = (r[1] - r[0]).normalize();
        assert!((blocks[0] * e - blocks[1] * e).norm() < 1e-15);
        assert!((f[0].dot(&e) - f[1].dot(&e)).abs() < 1e-14);
    }

    #[test]
    fn moment_rows_are_r_cross_f() {
        let r = Vector3::new(0.1, -0.2, 0.3);
        let f = Vector3::new(-1.0, 0.5, 2.0);
        let b = spatial_block(&r);
        let w = b * f;
        assert!((w.fixed_rows::<3>(3) - r.cross(&f)).norm() < 1e-15);
        let planar = planar_block(&Vector2::new(r.x, r.z)) * Vector2::new(f.x, f.z);
        // the y-moment of a force in the xz-plane: (r × f)_y = r_z f_x − r_x f_z
        let rf = Vector3::new(r.x, 0.0, r.z).cross(&Vector3::new(f.x, 0.0, f.z));
        assert!((planar[2] - rf.y).abs() < 1e-15);
    }

    /// The block solution of the spatial case is the 6×6 one, and refuses where it refuses.
    #[test]
    fn spatial_min_norm_is_min_norm_of_the_spatial_blocks() {
        let sets: [&[Vector3<f64>]; 3] = [
            &[
                Vector3::new(-0.07, -0.05, -0.05),
                Vector3::new(0.07, -0.05, -0.05),
                Vector3::new(0.0, 0.0, 0.1),
            ],
            &[
                Vector3::new(0.1, 0.02, -0.01),
                Vector3::new(-0.03, 0.09, 0.02),
                Vector3::new(-0.05, -0.08, 0.03),
                Vector3::new(0.01, 0.0, -0.1),
            ],
            &[
                Vector3::new(0.3, 0.1, -0.2),
                Vector3::new(-0.1, 0.2, 0.1),
                Vector3::new(0.05, -0.3, 0.0),
            ],
        ];
        let w = SVector::<f64, 6>::new(0.3, -0.2, 1.96, 0.01, -0.02, 0.005);
        for levers in sets {
            let blocks: Vec<_> = levers.iter().map(spatial_block).collect();
            let mut expected = vec![Vector3::zeros(); levers.len()];
            min_norm(&blocks, &w, &mut expected).unwrap();
            let mut f = vec![Vector3::zeros(); levers.len()];
            spatial_min_norm(levers, &w, &mut f).unwrap();
            let scale = expected.iter().map(|f| f.norm()).fold(0.0, f64::max);
            for (a, b) in f.iter().zip(&expected) {
                assert!((a - b).norm() <= 1e-14 * scale, "{a} {b}");
            }
            let mut balance = SVector::<f64, 6>::zeros();
            for (b, f) in blocks.iter().zip(&f) {
                balance += b * f;
            }
            assert!((balance - w).norm() <= 1e-15 * w.norm());
        }
        // two fingers (rank 5), coincident contacts, no contact vector at all
        let r = Vector3::new(0.1, 0.02, -0.03);
        let mut f = [Vector3::zeros(); 2];
        for levers in [[r, -r], [r, r]] {
            let blocks = levers.map(|r| spatial_block(&r));
            let mut g = [Vector3::zeros(); 2];
            assert!(min_norm(&blocks, &w, &mut g).is_none());
            assert!(spatial_min_norm(&levers, &w, &mut f).is_none());
        }
        let nan = [Vector3::new(f64::NAN, 0.0, 0.0), r, -r * 0.5];
        assert!(spatial_min_norm(&nan, &w, &mut [Vector3::zeros(); 3]).is_none());
    }

    #[test]
    fn coincident_contacts_are_singular() {
        let r = Vector2::new(0.0, -0.05);
        let blocks = [planar_block(&r), planar_block(&r)];
        let mut f = [SVector::<f64, 2>::zeros(); 2];
        assert!(min_norm(&blocks, &SVector::<f64, 3>::zeros(), &mut f).is_none());
    }
}

// ---------------------------------------------------------------------------------------------------
// Friction cones: a second-order-cone program per sample, solved with Clarabel.
// ---------------------------------------------------------------------------------------------------

pub mod friction_needed;
pub mod reduced;

use crate::hand::{in_range, Range};
use crate::{Error, Result};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use serde::{Deserialize, Serialize};

/// Settings of the friction-cone force distribution (`[forces]` with `method = "friction_cone"`).
///
/// At every sample the forces solve
/// $$\min_f \lVert f - f_{\mathrm{ref}}\rVert_W^2\quad\text{s.t.}\quad B f = w,\quad
/// \lVert f_i - (f_i\cdot n_i)\,n_i\rVert \le \mu\, f_i\cdot n_i,\quad f_i\cdot n_i \ge f_{\min},$$
/// a second-order-cone program (in the plane the cone is the pair of linear inequalities
/// $|f_{i,t}| \le \mu f_{i,n}$). $W$ is diagonal with one weight per contact.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrictionCone {
    /// Friction coefficient μ ≥ 0 of every contact.
    pub friction: f64,
    /// Smallest normal force $f_{\min}$ ≥ 0 each finger must apply, N (default 0).
    #[serde(default)]
    pub min_normal_force: f64,
    /// Weight of each contact in the objective (default 1 for every contact).
    #[serde(default)]
    pub weights: Vec<f64>,
    /// Reference force of each contact, N, in the base frame (default zero: least-norm forces
    /// inside the cones).
    #[serde(default)]
    pub reference: Vec<Vec<f64>>,
    /// When no admissible force exists at some sample, list every infeasible interval in the error
    /// instead of stopping at the first infeasible sample (default false).
    #[serde(default)]
    pub report_all_infeasible: bool,
    /// Safety margin $\delta$ in [`MARGIN_RANGE`] (default 0): every force is kept inside the cone
    /// of $(1 - \delta)\mu$ instead of $\mu$, so that the plan tolerates a friction coefficient
    /// (or a load) that is off by that fraction.
    #[serde(default)]
    pub margin: f64,
}

/// Friction coefficients μ accepted (dimensionless): from 0 (no tangential force) to 100, a cone of
/// half-angle 89.4° (beyond it the cone is a half-space to within 0.01 rad, and the cone
/// constraints lose their scale against the normal force).
pub const FRICTION_RANGE: Range = Range::new(0.0, 1e2, "");

/// Components of a reference force accepted in `[forces]`, newtons: up to 10⁶ N, ten times the
/// weight of the heaviest object (10⁴ kg).
pub const FORCE_RANGE: Range = Range::new(-1e6, 1e6, "N");

/// The smallest normal force accepted, newtons: 0 to 10⁶ N, as [`FORCE_RANGE`].
pub const NORMAL_FORCE_RANGE: Range = Range::new(0.0, 1e6, "N");

/// Weights of the contacts in the objective accepted (dimensionless): 10⁻⁶ to 10⁶, so that their
/// ratio stays below 10¹².
pub const WEIGHT_RANGE: Range = Range::new(1e-6, 1e6, "");

/// Friction margins accepted (dimensionless): 0 (the forces may reach the cone's edge) to 0.9 (the
/// forces stay in the cone of a tenth of μ); a margin of 1 would leave no tangential force at all,
/// which `friction = 0` says directly.
pub const MARGIN_RANGE: Range = Range::new(0.0, 0.9, "");

impl FrictionCone {
    /// The friction coefficient of the cones the forces are kept in, $(1 - \delta)\mu$ (the margin
    /// $\delta$ applied).
    pub fn effective_friction(&self) -> f64 {
        (1.0 - self.margin) * self.friction
    }

    /// The per-contact data of the program for `contacts` contacts: $(1 - \delta)\mu$ at every
    /// contact, the weights and reference forces (an entry the settings leave out has its default,
    /// weight 1 and reference 0, so that settings not yet validated give the documented problem
    /// rather than a panic).
    pub fn cone_data<const K: usize>(&self, contacts: usize) -> reduced::ConeData<K> {
        reduced::ConeData {
            friction: vec![self.effective_friction(); contacts],
            min_normal_force: self.min_normal_force,
            weights: (0..contacts)
                .map(|i| self.weights.get(i).copied().unwrap_or(1.0))
                .collect(),
            reference: (0..contacts)
                .map(|i| {
                    let given = self.reference.get(i);
                    SVector::<f64, K>::from_fn(|j, _| {
                        given.and_then(|f| f.get(j)).copied().unwrap_or(0.0)
                    })
                })
                .collect(),
        }
    }

    /// Validates the settings for `contacts` contacts with `components` force components each,
    /// filling the default weights and reference; `prefix` names the table in errors.
    ///
    /// Every number must be finite and within its range: μ in [`FRICTION_RANGE`],
    /// `min_normal_force` in [`NORMAL_FORCE_RANGE`], each weight in [`WEIGHT_RANGE`], each
    /// component of a reference force in [`FORCE_RANGE`] (docs/hand-format.md, "Accepted
    /// ranges").
    pub fn validate(&mut self, prefix: &str, contacts: usize, components: usize) -> Result<()> {
        crate::hand::non_negative(&format!("{prefix}.friction"), self.friction)?;
        in_range(
            format_args!("{prefix}.friction"),
            self.friction,
            &FRICTION_RANGE,
        )?;
        crate::hand::non_negative(&format!("{prefix}.margin"), self.margin)?;
        in_range(format_args!("{prefix}.margin"), self.margin, &MARGIN_RANGE)?;
        crate::hand::non_negative(&format!("{prefix}.min_normal_force"), self.min_normal_force)?;
        in_range(
            format_args!("{prefix}.min_normal_force"),
            self.min_normal_force,
            &NORMAL_FORCE_RANGE,
        )?;
        if self.weights.is_empty() {
            self.weights = vec![1.0; contacts];
        }
        if self.weights.len() != contacts {
            return Err(Error::field(
                format!("{prefix}.weights"),
                format!(
                    "has {} entries; give one weight per contact ({contacts})",
                    self.weights.len()
                ),
            ));
        }
        for (i, w) in self.weights.iter().enumerate() {
            crate::hand::positive(&format!("{prefix}.weights[{i}]"), *w)?;
            in_range(format_args!("{prefix}.weights[{i}]"), *w, &WEIGHT_RANGE)?;
        }
        if self.reference.is_empty() {
            self.reference = vec![vec![0.0; components]; contacts];
        }
        if self.reference.len() != contacts {
            return Err(Error::field(
                format!("{prefix}.reference"),
                format!(
                    "has {} entries; give one force per contact ({contacts})",
                    self.reference.len()
                ),
            ));
        }
        for (i, f) in self.reference.iter().enumerate() {
            if f.len() != components {
                return Err(Error::field(
                    format!("{prefix}.reference[{i}]"),
                    format!("has {} components; a force here has {components}", f.len()),
                ));
            }
            for (j, v) in f.iter().enumerate() {
                crate::hand::finite(format_args!("{prefix}.reference[{i}][{j}]"), *v)?;
                in_range(
                    format_args!("{prefix}.reference[{i}][{j}]"),
                    *v,
                    &FORCE_RANGE,
                )?;
            }
        }
        Ok(())
    }
}

/// The force-distribution problems of a whole plan: for every sample, its time, one block $B_i$ and
/// one inward normal $n_i$ per contact, and the wrench $w$ (stored flat, sample-major).
#[derive(Debug, Clone)]
pub struct ForceSamples<const R: usize, const K: usize> {
    /// Number of contacts m.
    pub contacts: usize,
    /// Sample times, s.
    pub times: Vec<f64>,
    /// $B_i$ of every sample: `blocks[k * contacts + i]`.
    pub blocks: Vec<SMatrix<f64, R, K>>,
    /// Inward unit normals: `normals[k * contacts + i]`.
    pub normals: Vec<SVector<f64, K>>,
    /// Required wrench $w$ of every sample.
    pub wrenches: Vec<SVector<f64, R>>,
}

/// The force-distribution problem of one sample with a fixed number `M` of contacts.
#[derive(Debug, Clone, Copy)]
pub struct SampleProblem<const R: usize, const K: usize, const M: usize> {
    /// $B_i$ of each contact.
    pub blocks: [SMatrix<f64, R, K>; M],
    /// Inward unit normal of each contact.
    pub normals: [SVector<f64, K>; M],
    /// The wrench $w$ the forces must produce.
    pub wrench: SVector<f64, R>,
}

impl<const R: usize, const K: usize> ForceSamples<R, K> {
    /// Appends one sample's problem (its number of contacts must be `contacts`).
    pub fn push<const M: usize>(&mut self, time: f64, problem: SampleProblem<R, K, M>) {
        debug_assert_eq!(M, self.contacts);
        self.times.push(time);
        self.blocks.extend_from_slice(&problem.blocks);
        self.normals.extend_from_slice(&problem.normals);
        self.wrenches.push(problem.wrench);
    }

    /// Empty problems for `contacts` contacts, with room for `samples` samples.
    pub fn with_capacity(contacts: usize, samples: usize) -> Self {
        ForceSamples {
            contacts,
            times: Vec::with_capacity(samples),
            blocks: Vec::with_capacity(samples * contacts),
            normals: Vec::with_capacity(samples * contacts),
            wrenches: Vec::with_capacity(samples),
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// Whether there is no sample.
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }
}

/// How the friction-cone programs are executed (for benchmarks; the default is the fastest).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Execution {
    /// Reuse one Clarabel solver for consecutive samples, updating its data in place (`update_A`,
    /// `update_b`), instead of building a fresh one per sample.
    pub reuse_solver: bool,
    /// Solve chunks of samples in parallel on rayon's thread pool (`RAYON_NUM_THREADS`); Clarabel
    /// alone (`fast` false).
    pub parallel: bool,
    /// Solve each sample by the reduced method ([`reduced`]) in time order, warm-started from the
    /// previous sample, with Clarabel where it does not return a certified optimum; `false`:
    /// Clarabel alone, the reference.
    pub fast: bool,
}

impl Default for Execution {
    fn default() -> Self {
        Execution {
            reuse_solver: true,
            parallel: false,
            fast: true,
        }
    }
}

impl Execution {
    /// Clarabel alone on every sample (the reference of the reduced method), one reused solver per
    /// chunk of [`CHUNK`] samples, serial.
    pub const CLARABEL: Execution = Execution {
        reuse_solver: true,
        parallel: false,
        fast: false,
    };
}

/// Samples per chunk of the parallel friction-cone solve. Fixed, so that the result does not depend
/// on the number of threads (each chunk starts its own solver).
pub const CHUNK: usize = 64;

/// Solver outcomes of a force distribution, written to `report.json`.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct SolverCounts {
    /// The method (`min_norm` or `friction_cone`).
    pub method: String,
    /// Samples solved to full accuracy.
    pub solved: usize,
    /// Samples solved to reduced accuracy (Clarabel's `AlmostSolved`; forces accurate to ≈ 1e-5 N).
    pub almost_solved: usize,
    /// Largest number of interior-point iterations of one sample solved by Clarabel.
    pub max_iterations: u32,
    /// Samples solved by the reduced method ([`reduced`]; counted in `solved` too); the others were
    /// solved by Clarabel.
    pub fast_solved: usize,
    /// Largest number of Newton steps of one sample solved by the reduced method (0 for the closed
    /// form).
    pub max_newton_steps: u32,
    /// Newton steps of all the samples solved by the reduced method.
    pub newton_steps: usize,
    /// The smallest friction coefficient the plan needs, for the plan and per contact (friction
    /// cones; [`distribute_plan`] fills it; `report.json` writes it beside the checks, not here).
    #[serde(skip)]
    pub friction_needed: Option<friction_needed::FrictionNeededReport>,
}

/// Contact forces of every sample by the chosen method; `forces[k * contacts + i]` is $f_i$ at sample
/// k. Errors name the first time (and contact) where no admissible force exists.
pub fn distribute<const R: usize, const K: usize>(
    method: &crate::hand::ForceMethod,
    samples: &ForceSamples<R, K>,
) -> Result<(Vec<SVector<f64, K>>, SolverCounts)> {
    distribute_with(method, samples, Execution::default())
}

/// As [`distribute`] for the samples of a whole plan, with, for friction cones, the friction the
/// plan needs ([`friction_needed::friction_needed`]) in the counts.
pub fn distribute_plan<const R: usize, const K: usize>(
    method: &crate::hand::ForceMethod,
    samples: &ForceSamples<R, K>,
) -> Result<(Vec<SVector<f64, K>>, SolverCounts)> {
    let (forces, mut counts) = distribute(method, samples)?;
    if let crate::hand::ForceMethod::FrictionCone(settings) = method {
        counts.friction_needed = Some(friction_needed::friction_needed(settings, samples, &forces));
    }
    Ok((forces, counts))
}

/// As [`distribute`], with an explicit [`Execution`] strategy.
pub fn distribute_with<const R: usize, const K: usize>(
    method: &crate::hand::ForceMethod,
    samples: &ForceSamples<R, K>,
    execution: Execution,
) -> Result<(Vec<SVector<f64, K>>, SolverCounts)> {
    let m = samples.contacts;
    let mut forces = vec![SVector::<f64, K>::zeros(); samples.len() * m];
    match method {
        crate::hand::ForceMethod::MinNorm {} => {
            for (k, f) in forces.chunks_mut(m).enumerate() {
                min_norm(&samples.blocks[k * m..(k + 1) * m], &samples.wrenches[k], f)
                    .ok_or_else(|| singular_gram(samples.times[k]))?;
            }
            let counts = SolverCounts {
                method: "min_norm".into(),
                solved: samples.len(),
                ..SolverCounts::default()
            };
            Ok((forces, counts))
        }
        crate::hand::ForceMethod::FrictionCone(settings) => {
            let counts = friction_cone_forces(settings, samples, execution, &mut forces)?;
            Ok((forces, counts))
        }
    }
}

/// One sample's friction-cone solution, as [`friction_cone_each`] gives it.
#[derive(Debug, Clone, PartialEq)]
pub enum SampleSolution<const K: usize> {
    /// The forces, one per contact, and whether the reduced method found them (`fast`) or Clarabel.
    Solved {
        /// $f_i$, N.
        forces: Vec<SVector<f64, K>>,
        /// Found by the reduced method.
        fast: bool,
    },
    /// No admissible force (Clarabel's certificate), blaming contact `contact` (0-based).
    Infeasible {
        /// The contact whose constraints carry the largest part of the certificate.
        contact: usize,
    },
    /// Clarabel stopped without a solution or a certificate.
    Failed,
}

/// The friction-cone program of every sample solved on its own terms — the samples are not
/// stopped at the first infeasible one — by `execution` (the reduced method warm-started along the
/// samples, or Clarabel alone): for comparing the two.
pub fn friction_cone_each<const R: usize, const K: usize>(
    settings: &FrictionCone,
    samples: &ForceSamples<R, K>,
    execution: Execution,
) -> Vec<SampleSolution<K>> {
    let m = samples.contacts;
    let data = settings.cone_data::<K>(m);
    let mut solver = SampleSolver::<R, K>::new(data.clone(), m, execution.reuse_solver);
    let mut program = ConeProgram::<R, K>::new(&data, m);
    (0..samples.len())
        .map(|k| {
            let mut forces = vec![SVector::<f64, K>::zeros(); m];
            let sample = samples.sample(k);
            let outcome = if execution.fast {
                solver.solve(sample, &mut forces)
            } else {
                if !execution.reuse_solver {
                    program = ConeProgram::<R, K>::new(&data, m);
                }
                program.solve(sample.blocks, sample.normals, sample.wrench, &mut forces)
            };
            match outcome {
                SampleOutcome::Solved { fast, .. } => SampleSolution::Solved { forces, fast },
                SampleOutcome::Infeasible { contact } => SampleSolution::Infeasible { contact },
                SampleOutcome::Failed { .. } => SampleSolution::Failed,
            }
        })
        .collect()
}

fn singular_gram(time: f64) -> Error {
    Error::Singular {
        time,
        reason: "B Bᵀ is singular: the contacts cannot balance every wrench (coincident contacts?)"
            .into(),
    }
}

/// Outcome of one sample's cone program.
#[derive(Debug, Clone, Copy, PartialEq)]
enum SampleOutcome {
    /// Solved by Clarabel (`fast` false: `iterations` interior-point iterations, `almost` for
    /// reduced accuracy) or by the reduced method (`fast` true: `iterations` Newton steps).
    Solved {
        almost: bool,
        iterations: u32,
        fast: bool,
    },
    /// No admissible force: the contact most responsible (by the infeasibility certificate).
    Infeasible {
        contact: usize,
    },
    Failed {
        status: SolverStatus,
    },
}

fn friction_cone_forces<const R: usize, const K: usize>(
    settings: &FrictionCone,
    samples: &ForceSamples<R, K>,
    execution: Execution,
    forces: &mut [SVector<f64, K>],
) -> Result<SolverCounts> {
    use rayon::prelude::*;
    let m = samples.contacts;
    let data = settings.cone_data::<K>(m);
    let solve_chunk = |(chunk, out): (usize, &mut [SVector<f64, K>])| {
        let mut program = ConeProgram::<R, K>::new(&data, m);
        let first = chunk * CHUNK;
        let mut outcomes = Vec::with_capacity(out.len() / m.max(1));
        for (j, f) in out.chunks_mut(m).enumerate() {
            let k = first + j;
            if !execution.reuse_solver {
                program = ConeProgram::<R, K>::new(&data, m);
            }
            let outcome = program.solve(
                &samples.blocks[k * m..(k + 1) * m],
                &samples.normals[k * m..(k + 1) * m],
                &samples.wrenches[k],
                f,
            );
            outcomes.push((k, outcome));
        }
        outcomes
    };
    let outcomes: Vec<(usize, SampleOutcome)> = if execution.fast {
        // one pass in time order, each sample warm-started from the one before
        let mut solver = SampleSolver::<R, K>::new(data.clone(), m, execution.reuse_solver);
        forces
            .chunks_mut(m.max(1))
            .enumerate()
            .map(|(k, f)| (k, solver.solve(samples.sample(k), f)))
            .collect()
    } else if execution.parallel {
        forces
            .par_chunks_mut(CHUNK * m)
            .enumerate()
            .flat_map_iter(solve_chunk)
            .collect()
    } else {
        forces
            .chunks_mut(CHUNK * m)
            .enumerate()
            .flat_map(solve_chunk)
            .collect()
    };
    let mut counts = SolverCounts {
        method: "friction_cone".into(),
        ..SolverCounts::default()
    };
    let mut infeasible: Vec<(usize, usize)> = Vec::new();
    for (k, outcome) in outcomes {
        let t = samples.times[k];
        match outcome {
            SampleOutcome::Solved {
                almost,
                iterations,
                fast,
            } => {
                if almost {
                    counts.almost_solved += 1;
                } else {
                    counts.solved += 1;
                }
                if fast {
                    counts.fast_solved += 1;
                    counts.max_newton_steps = counts.max_newton_steps.max(iterations);
                    counts.newton_steps += iterations as usize;
                } else {
                    counts.max_iterations = counts.max_iterations.max(iterations);
                }
            }
            SampleOutcome::Infeasible { contact } => {
                if !settings.report_all_infeasible {
                    return Err(cannot_hold(settings, t, contact, None));
                }
                infeasible.push((k, contact));
            }
            SampleOutcome::Failed { status } => {
                return Err(Error::Infeasible {
                    time: t,
                    contact: 0,
                    reason: format!(
                        "the friction-cone program ended with status {status:?} (not solved); \
                         check friction and min_normal_force"
                    ),
                })
            }
        }
    }
    if let Some(&(first, contact)) = infeasible.first() {
        // merge consecutive infeasible samples into intervals
        let mut intervals: Vec<(usize, usize, usize)> = Vec::new();
        for &(k, c) in &infeasible {
            match intervals.last_mut() {
                Some((_, end, _)) if *end + 1 == k => *end = k,
                _ => intervals.push((k, k, c)),
            }
        }
        let list = intervals
            .iter()
            .map(|(a, b, c)| {
                format!(
                    "[{:.4}, {:.4}] s (finger {})",
                    samples.times[*a],
                    samples.times[*b],
                    c + 1
                )
            })
            .collect::<Vec<_>>()
            .join(", ");
        return Err(cannot_hold(
            settings,
            samples.times[first],
            contact,
            Some(format!("infeasible on {list}")),
        ));
    }
    Ok(counts)
}

/// Clarabel's tolerances on the duality gap (absolute and relative), on primal and dual feasibility
/// and on the KKT ratio (its defaults are 1e-8, 1e-8, 1e-8 and 1e-6): tighter, so that its forces
/// — the reference of the reduced method and its fallback — are accurate to about 1e-9 of their
/// size.
pub const CLARABEL_TOLERANCE: f64 = 1e-11;

/// One sample's problem, borrowed from [`ForceSamples`]: blocks, normals and wrench.
#[derive(Debug, Clone, Copy)]
struct SampleRef<'a, const R: usize, const K: usize> {
    blocks: &'a [SMatrix<f64, R, K>],
    normals: &'a [SVector<f64, K>],
    wrench: &'a SVector<f64, R>,
}

impl<const R: usize, const K: usize> ForceSamples<R, K> {
    fn sample(&self, k: usize) -> SampleRef<'_, R, K> {
        let m = self.contacts;
        SampleRef {
            blocks: &self.blocks[k * m..(k + 1) * m],
            normals: &self.normals[k * m..(k + 1) * m],
            wrench: &self.wrenches[k],
        }
    }
}

/// Largest violation of a cone or of the normal-force bound, relative to the force scale, that the
/// reduced method's forces may have (a defensive check after its own residual test).
const FAST_ADMISSIBLE: f64 = 1e-10;

/// The friction-cone forces of consecutive samples: the reduced method ([`reduced`]), warm-started
/// from the previous sample, and Clarabel where the reduced method does not return a certified
/// optimum (no reduction, no convergence, an infeasible sample).
struct SampleSolver<const R: usize, const K: usize> {
    data: reduced::ConeData<K>,
    contacts: usize,
    newton: reduced::Newton,
    /// Multipliers of the last solved sample (empty: none yet).
    warm: Vec<f64>,
    /// Multipliers of the sample solved before it (empty: none, or not by the reduced method).
    earlier: Vec<f64>,
    scratch: Vec<f64>,
    clarabel: Option<ConeProgram<R, K>>,
    reuse_clarabel: bool,
}

impl<const R: usize, const K: usize> SampleSolver<R, K> {
    fn new(data: reduced::ConeData<K>, contacts: usize, reuse_clarabel: bool) -> Self {
        SampleSolver {
            data,
            contacts,
            newton: reduced::Newton::default(),
            warm: Vec::new(),
            earlier: Vec::new(),
            scratch: Vec::new(),
            clarabel: None,
            reuse_clarabel,
        }
    }

    /// Whether `forces` lie in their cones and above the floor to [`FAST_ADMISSIBLE`].
    fn admissible(&self, normals: &[SVector<f64, K>], forces: &[SVector<f64, K>]) -> bool {
        let scale = forces
            .iter()
            .map(|f| f.norm())
            .fold(self.data.min_normal_force, f64::max);
        let tolerance = FAST_ADMISSIBLE * scale;
        forces.iter().zip(normals).enumerate().all(|(i, (f, n))| {
            let normal = f.dot(n);
            let tangential = (f - n * normal).norm();
            normal >= self.data.min_normal_force - tolerance
                && tangential <= self.data.friction[i] * normal + tolerance
        })
    }

    /// The reduced method alone: `Some(steps)` with the forces written when it returns a certified
    /// optimum.
    fn solve_fast(
        &mut self,
        sample: SampleRef<'_, R, K>,
        forces: &mut [SVector<f64, K>],
    ) -> Option<u32> {
        let reduction = reduced::reduce(sample.blocks, sample.wrench, &self.data)?;
        let constraints = reduced::constraints(&reduction, sample.normals, &self.data);
        let per = reduced::rows_per_contact(K);
        let rows = constraints.h.len();
        let outcome = if K == 2 && reduction.dimension == 1 {
            reduced::closed_form(&constraints, self.contacts)
        } else {
            // start from the multipliers extrapolated from the last two samples, else from the
            // last sample's, else from the barrier method's
            let floor = self.data.min_normal_force;
            let mut outcome = reduced::Fast::NotConverged;
            if self.warm.len() == rows && self.earlier.len() == rows {
                self.scratch.clear();
                self.scratch.extend(
                    self.warm
                        .iter()
                        .zip(&self.earlier)
                        .map(|(a, b)| 2.0 * a - b),
                );
                outcome = self
                    .newton
                    .solve(&constraints, per, floor, &mut self.scratch);
            }
            if !matches!(outcome, reduced::Fast::Solved { .. }) && self.warm.len() == rows {
                self.scratch.clear();
                self.scratch.extend_from_slice(&self.warm);
                outcome = self
                    .newton
                    .solve(&constraints, per, floor, &mut self.scratch);
            }
            if !matches!(outcome, reduced::Fast::Solved { .. }) {
                // no usable warm start: the barrier method's multipliers
                let scale = reduction
                    .particular
                    .iter()
                    .map(|p| p.norm())
                    .fold(floor, f64::max);
                if let Some(start) = reduced::barrier_start(&constraints, per, scale) {
                    self.scratch = start;
                    outcome = self
                        .newton
                        .solve(&constraints, per, floor, &mut self.scratch);
                }
            }
            outcome
        };
        let reduced::Fast::Solved {
            z,
            multipliers,
            steps,
        } = outcome
        else {
            return None;
        };
        reduction.forces(&z, forces);
        if !self.admissible(sample.normals, forces) {
            return None;
        }
        if !multipliers.is_empty() {
            self.earlier = std::mem::replace(&mut self.warm, multipliers);
        }
        Some(steps as u32)
    }

    fn solve(
        &mut self,
        sample: SampleRef<'_, R, K>,
        forces: &mut [SVector<f64, K>],
    ) -> SampleOutcome {
        if let Some(steps) = self.solve_fast(sample, forces) {
            return SampleOutcome::Solved {
                almost: false,
                iterations: steps,
                fast: true,
            };
        }
        if !self.reuse_clarabel {
            self.clarabel = None;
        }
        let program = self
            .clarabel
            .get_or_insert_with(|| ConeProgram::new(&self.data, self.contacts));
        let outcome = program.solve(sample.blocks, sample.normals, sample.wrench, forces);
        self.earlier.clear();
        if let SampleOutcome::Solved { .. } = outcome {
            program.multipliers(&mut self.warm);
        }
        outcome
    }
}

fn cannot_hold(
    settings: &FrictionCone,
    time: f64,
    contact: usize,
    intervals: Option<String>,
) -> Error {
    let mut reason = format!(
        "μ = {} cannot hold the object: no force in finger {}'s cone (with f·n ≥ {} N) balances the \
         load",
        settings.friction,
        contact + 1,
        settings.min_normal_force
    );
    if let Some(list) = intervals {
        reason.push_str("; ");
        reason.push_str(&list);
    }
    Error::Infeasible {
        time,
        contact: contact + 1,
        reason,
    }
}

/// One sample's second-order-cone program in Clarabel's form
/// $\min \tfrac12 x^T P x + q^T x$ s.t. $s = b - A x \in \mathcal K$, with $x = f$ stacked by contact.
///
/// Rows of A, in this order (the cone list follows it exactly — Clarabel does not check):
/// R equality rows $B f = w$ (zero cone); then per contact one row $f_i\cdot n_i \ge f_{\min}$
/// (nonnegative cone, $A = -n_i^T$, $b = -f_{\min}$) and the friction cone: in space the 3 rows
/// $(\mu n_i, t_{i1}, t_{i2})^T f_i$ of a second-order cone, in the plane the 2 rows
/// $(\mu n_i \mp t_i)^T f_i \ge 0$ of a nonnegative cone (with $A$ the negated rows, $b = 0$).
/// The sparsity pattern is fixed once — every entry of a contact's column block is structural,
/// zeros included — so that a reused solver can take new values in place.
struct ConeProgram<const R: usize, const K: usize> {
    contacts: usize,
    data: reduced::ConeData<K>,
    settings: DefaultSettings<f64>,
    /// Non-zero values of A in CSC order (rebuilt per sample).
    a_values: Vec<f64>,
    a_colptr: Vec<usize>,
    a_rowval: Vec<usize>,
    b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
    solver: Option<DefaultSolver<f64>>,
}

impl<const R: usize, const K: usize> ConeProgram<R, K> {
    /// Rows of one contact's friction cone: 3 in space, 2 in the plane.
    const CONE_ROWS: usize = if K == 3 { 3 } else { 2 };
    /// Rows per contact: the normal-force bound and the cone.
    const CONTACT_ROWS: usize = 1 + Self::CONE_ROWS;

    fn new(data: &reduced::ConeData<K>, contacts: usize) -> Self {
        let n = K * contacts;
        let rows = R + contacts * Self::CONTACT_ROWS;
        let mut a_colptr = Vec::with_capacity(n + 1);
        let mut a_rowval = Vec::new();
        a_colptr.push(0);
        for i in 0..contacts {
            for _ in 0..K {
                a_rowval.extend(0..R);
                let first = R + i * Self::CONTACT_ROWS;
                a_rowval.extend(first..first + Self::CONTACT_ROWS);
                a_colptr.push(a_rowval.len());
            }
        }
        let mut cones = vec![SupportedConeT::ZeroConeT(R)];
        for _ in 0..contacts {
            cones.push(SupportedConeT::NonnegativeConeT(1));
            cones.push(if K == 3 {
                SupportedConeT::SecondOrderConeT(3)
            } else {
                SupportedConeT::NonnegativeConeT(2)
            });
        }
        let solver_settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .presolve_enable(false)
            .tol_gap_abs(CLARABEL_TOLERANCE)
            .tol_gap_rel(CLARABEL_TOLERANCE)
            .tol_feas(CLARABEL_TOLERANCE)
            .tol_ktratio(CLARABEL_TOLERANCE)
            .build()
            .expect("the friction-cone solver settings are valid");
        ConeProgram {
            contacts,
            data: data.clone(),
            settings: solver_settings,
            a_values: vec![0.0; a_rowval.len()],
            a_colptr,
            a_rowval,
            b: vec![0.0; rows],
            cones,
            solver: None,
        }
    }

    /// The cone rows of contact i (before negation): μ_i n, then the tangent directions
    /// ([`reduced::tangents`]); in the plane the two rows μ_i n ∓ t.
    fn cone_rows(&self, i: usize, normal: &SVector<f64, K>) -> [SVector<f64, K>; 3] {
        let mu_n = self.data.friction[i] * normal;
        let [t1, t2] = reduced::tangents(normal);
        if K == 3 {
            [mu_n, t1, t2]
        } else {
            [mu_n - t1, mu_n + t1, t2]
        }
    }

    fn solve(
        &mut self,
        blocks: &[SMatrix<f64, R, K>],
        normals: &[SVector<f64, K>],
        wrench: &SVector<f64, R>,
        forces: &mut [SVector<f64, K>],
    ) -> SampleOutcome {
        // A's values, column by column, in the pattern's order
        let mut at = 0;
        for i in 0..self.contacts {
            let cone = self.cone_rows(i, &normals[i]);
            for c in 0..K {
                for r in 0..R {
                    self.a_values[at] = blocks[i][(r, c)];
                    at += 1;
                }
                self.a_values[at] = -normals[i][c];
                at += 1;
                for row in cone.iter().take(Self::CONE_ROWS) {
                    self.a_values[at] = -row[c];
                    at += 1;
                }
            }
        }
        self.b[..R].copy_from_slice(wrench.as_slice());
        for i in 0..self.contacts {
            let first = R + i * Self::CONTACT_ROWS;
            self.b[first] = -self.data.min_normal_force;
            for v in &mut self.b[first + 1..first + Self::CONTACT_ROWS] {
                *v = 0.0;
            }
        }
        let solver = match self.solver.as_mut() {
            Some(solver) => {
                let updated = solver
                    .update_A(&self.a_values)
                    .and_then(|_| solver.update_b(&self.b));
                if updated.is_err() {
                    self.solver = None;
                    return self.solve(blocks, normals, wrench, forces);
                }
                solver
            }
            None => {
                let n = K * self.contacts;
                let (p, q) = self.objective();
                let a = CscMatrix::new(
                    self.b.len(),
                    n,
                    self.a_colptr.clone(),
                    self.a_rowval.clone(),
                    self.a_values.clone(),
                );
                match DefaultSolver::new(&p, &q, &a, &self.b, &self.cones, self.settings.clone()) {
                    Ok(solver) => self.solver.insert(solver),
                    Err(_) => {
                        return SampleOutcome::Failed {
                            status: SolverStatus::NumericalError,
                        }
                    }
                }
            }
        };
        solver.solve();
        let solution = &solver.solution;
        match solution.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {
                for (i, f) in forces.iter_mut().enumerate() {
                    *f = SVector::<f64, K>::from_iterator(
                        solution.x[i * K..(i + 1) * K].iter().copied(),
                    );
                }
                polish_equality(blocks, wrench, forces);
                SampleOutcome::Solved {
                    almost: solution.status == SolverStatus::AlmostSolved,
                    iterations: solution.iterations,
                    fast: false,
                }
            }
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                // the certificate z weighs the constraints that cannot hold together; blame the
                // contact whose bound and cone rows carry the most of it
                let z = &solution.z;
                let contact = (0..self.contacts)
                    .map(|i| {
                        let first = R + i * Self::CONTACT_ROWS;
                        let weight: f64 = z[first..first + Self::CONTACT_ROWS]
                            .iter()
                            .map(|v| v * v)
                            .sum();
                        (i, weight)
                    })
                    .max_by(|a, b| a.1.total_cmp(&b.1))
                    .map_or(0, |(i, _)| i);
                SampleOutcome::Infeasible { contact }
            }
            status => SampleOutcome::Failed { status },
        }
    }

    /// The multipliers of the last solution's bound and cone rows in the layout of
    /// [`reduced::constraints`] (Clarabel's $z$; in the plane, the rows $\mu n \mp t$ with
    /// multipliers $z_1, z_2$ are the cone block $(\mu n, t)$ with $(z_1 + z_2, z_2 - z_1)$).
    fn multipliers(&self, out: &mut Vec<f64>) {
        out.clear();
        let Some(solver) = self.solver.as_ref() else {
            return;
        };
        let z = &solver.solution.z;
        for i in 0..self.contacts {
            let first = R + i * Self::CONTACT_ROWS;
            out.push(z[first]);
            if K == 3 {
                out.extend_from_slice(&z[first + 1..first + 4]);
            } else {
                out.push(z[first + 1] + z[first + 2]);
                out.push(z[first + 2] - z[first + 1]);
            }
        }
    }

    /// $P = W$ (diagonal, upper triangle) and $q = -W f_{\mathrm{ref}}$.
    fn objective(&self) -> (CscMatrix<f64>, Vec<f64>) {
        let n = K * self.contacts;
        let diagonal: Vec<f64> = (0..n).map(|j| self.data.weights[j / K]).collect();
        let p = CscMatrix::new(n, n, (0..=n).collect(), (0..n).collect(), diagonal.clone());
        let q = (0..n)
            .map(|j| -diagonal[j] * self.data.reference[j / K][j % K])
            .collect();
        (p, q)
    }
}

/// Removes the interior-point method's residual from $B f = w$ by the least-norm correction
/// $f \leftarrow f + B^T (B B^T)^{-1}(w - B f)$: the equality then holds to rounding while the forces
/// move by the solver's own tolerance (≈ 1e-9 of their size), inside the cones' margin of accuracy.
fn polish_equality<const R: usize, const K: usize>(
    blocks: &[SMatrix<f64, R, K>],
    wrench: &SVector<f64, R>,
    forces: &mut [SVector<f64, K>],
) {
    let mut residual = *wrench;
    for (b, f) in blocks.iter().zip(forces.iter()) {
        residual -= b * f;
    }
    if let Some(lambda) = min_norm_multiplier(blocks, &residual) {
        for (f, b) in forces.iter_mut().zip(blocks) {
            *f += b.transpose() * lambda;
        }
    }
}
