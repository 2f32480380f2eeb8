//! Which contact forces the fingers apply: the one place where the force method is chosen.
//!
//! [`contact_forces`] takes the contact vectors $r_i = c_i - p_o$ (in $K_b$, misprint 5), which
//! define the blocks $B_i = [I;\ [r_i\times]]$ of Example 6, the inward normals and the wrench the
//! motion requires, and writes one force per finger. Minimum-norm forces ($f = B^T(BB^T)^{-1}w$,
//! [`crate::forces::spatial_min_norm`], the block form of [`crate::forces::min_norm`]) are the
//! method of Example 6; a friction-cone method is a new arm of the `match`, with the normals it
//! needs already passed in.
//!
//! # Two fingers
//! With two point contacts $B$ is 6×6 but never invertible: a force applied on the line through the
//! two contacts has no moment about that line, so $\operatorname{rank} B = 5$. The null space of $B$
//! is the squeeze $f_1 = s e$, $f_2 = -s e$ along $e = (r_1 - r_2)/\lVert r_1 - r_2\rVert$ (one
//! internal force, not the $3m - 6 = 0$ of the count), and a motion is feasible only if its wrench
//! has no moment about that line. When the Cholesky factorisation of $BB^T$ refuses (a pivot below
//! 10⁻¹⁰ of the diagonal), the minimum-norm solution is computed with the pseudo-inverse of the Gram
//! matrix (symmetric eigendecomposition, moment rows scaled by the contact size so that the matrix is
//! unit-free) and accepted only if $w$ lies in the range of $B$ to 10⁻⁹.

use crate::forces::spatial_block;
use crate::hand::ForceMethod;
use crate::{Error, Result};
use nalgebra::{SMatrix, SVector, Vector3};

/// Relative eigenvalue below which a direction of $BB^T$ counts as missing (rank deficiency).
pub const RANK_TOLERANCE: f64 = 1e-10;

/// Largest relative part of the wrench outside the range of $B$ that a rank-deficient contact set
/// accepts (the verification's dynamics tolerance).
pub const RANGE_TOLERANCE: f64 = 1e-9;

/// The contact forces $f_i$ (N, $K_b$, applied to the object) that produce `wrench` (N, N m) from
/// the contacts at `levers` ($r_i = c_i - p_o$, m, $K_b$; the blocks $B_i$ of Example 6), by the
/// method of the hand file, at time `time` (s, for error messages).
///
/// # Errors
/// [`Error::Singular`] when the contacts cannot produce the wrench (rank-deficient $B$ and a wrench
/// outside its range, e.g. two fingers and a moment about the line through their contacts).
pub fn contact_forces(
    method: &ForceMethod,
    levers: &[Vector3<f64>],
    normals: &[Vector3<f64>],
    wrench: &SVector<f64, 6>,
    forces: &mut [Vector3<f64>],
    time: f64,
) -> Result<()> {
    debug_assert_eq!(levers.len(), normals.len());
    match method {
        ForceMethod::MinNorm {} => {
            if crate::forces::spatial_min_norm(levers, wrench, forces).is_some() {
                return Ok(());
            }
            pseudo_inverse_min_norm(levers, wrench, forces, time)
        }
        ForceMethod::FrictionCone(_) => {
            // one sample through the shared cone program (plans solve all samples at once)
            let samples = crate::forces::ForceSamples {
                contacts: levers.len(),
                times: vec![time],
                blocks: levers.iter().map(spatial_block).collect(),
                normals: normals.to_vec(),
                wrenches: vec![*wrench],
            };
            let (solved, _) = crate::forces::distribute(method, &samples)?;
            forces.copy_from_slice(&solved);
            Ok(())
        }
    }
}

/// Minimum-norm forces of a rank-deficient $B$: $f_i = B_i^T (BB^T)^+ w$, refusing a wrench outside
/// the range of $B$. No allocation (fixed-size 6×6 eigendecomposition).
#[cold]
fn pseudo_inverse_min_norm(
    levers: &[Vector3<f64>],
    wrench: &SVector<f64, 6>,
    forces: &mut [Vector3<f64>],
    time: f64,
) -> Result<()> {
    // Scale the moment rows by 1/L (L the largest contact distance) so that every row is a force.
    let size = levers.iter().map(|r| r.norm()).fold(0.0_f64, f64::max);
    let size = if size > 0.0 { size } else { 1.0 };
    let mut scale = SVector::<f64, 6>::repeat(1.0);
    for k in 3..6 {
        scale[k] = 1.0 / size;
    }
    let scaled = |r: &Vector3<f64>| SMatrix::<f64, 6, 6>::from_diagonal(&scale) * spatial_block(r);
    let mut gram = SMatrix::<f64, 6, 6>::zeros();
    for r in levers {
        let s = scaled(r);
        gram += s * s.transpose();
    }
    let w = wrench.component_mul(&scale);
    let eigen = gram.symmetric_eigen();
    let largest = eigen.eigenvalues.max();
    let mut lambda = SVector::<f64, 6>::zeros();
    let mut outside = SVector::<f64, 6>::zeros();
    let mut rank = 0;
    for k in 0..6 {
        let v = eigen.eigenvectors.column(k);
        let component = v.dot(&w);
        if eigen.eigenvalues[k] > RANK_TOLERANCE * largest {
            lambda += v * (component / eigen.eigenvalues[k]);
            rank += 1;
        } else {
            outside += v * component;
        }
    }
    let relative = outside.norm() / w.norm().max(f64::MIN_POSITIVE);
    if relative.is_nan() || relative > RANGE_TOLERANCE {
        return Err(Error::Singular {
            time,
            reason: format!(
                "the {} contacts cannot produce the wrench the motion requires: B of Example 6 has \
                 rank {rank} of 6 and {relative:.3e} of the wrench lies outside its range (two \
                 point contacts cannot exert a moment about the line through them)",
                levers.len()
            ),
        });
    }
    for (f, r) in forces.iter_mut().zip(levers) {
        *f = scaled(r).transpose() * lambda;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_antipodal_contacts_squeeze_free_and_refuse_a_twist() {
        let r = [Vector3::new(0.1, 0.0, 0.0), Vector3::new(-0.1, 0.0, 0.0)];
        let blocks = r.map(|r| spatial_block(&r));
        let normals = r.map(|r| -r / r.norm());
        let mut f = [Vector3::zeros(); 2];
        // weight and a moment about z: feasible
        let w = SVector::<f64, 6>::new(0.0, 0.0, 2.0, 0.0, 0.0, 0.01);
        contact_forces(&ForceMethod::MinNorm {}, &r, &normals, &w, &mut f, 0.0).unwrap();
        let balance = blocks[0] * f[0] + blocks[1] * f[1];
        assert!((balance - w).norm() < 1e-14);
        // no squeeze: the components along the grasp axis are opposite and zero
        assert!((f[0].x).abs() < 1e-14 && (f[1].x).abs() < 1e-14);
        // a moment about the grasp axis (x) cannot be produced
        let twist = SVector::<f64, 6>::new(0.0, 0.0, 2.0, 0.01, 0.0, 0.0);
        let e = contact_forces(&ForceMethod::MinNorm {}, &r, &normals, &twist, &mut f, 0.5)
            .unwrap_err();
        assert!(
            matches!(e, Error::Singular { time, .. } if time == 0.5),
            "{e}"
        );
    }
}
