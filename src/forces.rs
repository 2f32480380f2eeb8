//! Contact force distribution: which forces the fingers apply so that the object follows its plan.
//!
//! The object's Newton–Euler equations (33)–(34) of seed 003 are linear in the contact forces,
//! $$B f = w,\qquad B = \begin{bmatrix} B_1 & \cdots & B_m \end{bmatrix},$$
//! with one block $B_i$ per contact — the identity for the force rows and $[r_i\times]$ for the moment
//! rows, $r_i$ the contact vector in the base frame (conventions.md, misprint 5) — and the wrench
//! $w$ that the planned motion requires (mass times acceleration plus gravity, inertia times angular
//! acceleration). Planar structures have 3 rows and 2 columns per contact ((73)); spatial ones 6 rows
//! and 3 columns per contact (Example 6).
//!
//! [`min_norm`] gives the forces of least Euclidean norm, $f = B^T (B B^T)^{-1} w$ (74): they carry no
//! internal (squeezing) force, so they may pull on the object — the reports say so.
//!
//! The computation works block by block on fixed-size nalgebra matrices: $B B^T = \sum_i B_i B_i^T$ is
//! $R \times R$ whatever the number of contacts, is factored by Cholesky, and $f_i = B_i^T \lambda$.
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
    let lambda = cholesky.solve(wrench);
    for (f, b) in forces.iter_mut().zip(blocks) {
        *f = b.transpose() * lambda;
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

    #[test]
    fn coincident_contacts_are_singular() {
        let r = Vector2::new(0.0, -0.05);
        let blocks = [planar_block(&r), planar_block(&r)];
        let mut f = [SVector::<f64, 2>::zeros(); 2];
        assert!(min_norm(&blocks, &SVector::<f64, 3>::zeros(), &mut f).is_none());
    }
}
