//! The typed columns of a special-hand trajectory (docs/output-contract.md, `special_hand`): one
//! [`Column`] handle per column, named once in [`SpecialHandColumns::layout`], used by the planner
//! that writes the rows, the verification and the pictures that read them.

use crate::schema::{derivative, Column, Layout, Schema};
use crate::Result;
use nalgebra::Vector3;

/// The columns of a special-hand trajectory of m fingers (the [`Schema::Shape`] is m), in the
/// order of the file: `t`, the object pose with its rates and accelerations, then group by group
/// the fingers' contact coordinates, joints, contact points, forces, torques and cosines, then the
/// additional columns.
///
/// Derived columns (`c{i}_*`, `cos_{i}`, `d{i}_*`, `n{i}_*`) are `Option`: the planner writes them,
/// a reader recomputes them when they are absent. The columns the contract marks *not checked*
/// (`omega_*`, `y{i}`) are `Option` too, since another tool may leave them out.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SpecialHandColumns {
    /// Time `t`, s.
    pub t: Column,
    /// $p_o$, $\dot p_o$, $\ddot p_o$: `x_o y_o z_o` with their `_dot` and `_ddot` (m, m/s, m/s²).
    pub position: [[Column; 3]; 3],
    /// The RPY angles (79) `phi theta psi` with their `_dot` and `_ddot` (rad, rad/s, rad/s²).
    pub angles: [[Column; 3]; 3],
    /// Each finger's columns, finger 1 first.
    pub fingers: Vec<FingerColumns>,
    /// `omega_x omega_y omega_z`, the object's spatial angular velocity (10), rad/s (not checked).
    pub omega: Option<[Column; 3]>,
}

/// The columns of finger i of a [`SpecialHandColumns`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FingerColumns {
    /// `sigma{i}_1 sigma{i}_2` of (77) with their `_dot` and `_ddot` (rad, rad/s, rad/s²).
    pub sigma: [[Column; 2]; 3],
    /// `q{i}_1 … q{i}_5` with their `_dot` and `_ddot`: prismatic joints along z, y, x (m) and
    /// the roller angles (rad).
    pub joints: [[Column; 5]; 3],
    /// `c{i}_x c{i}_y c{i}_z`, the contact point $c_i$, m (derived).
    pub contact: Option<[Column; 3]>,
    /// `f{i}_x f{i}_y f{i}_z`, the force of the finger on the object, N.
    pub force: [Column; 3],
    /// `tau{i}_1 … tau{i}_5`: joint forces (N) and roller torques (N m).
    pub torques: [Column; 5],
    /// `cos_{i}`, $f_i\cdot n_i/\lVert f_i\rVert$ (derived).
    pub cosine: Option<Column>,
    /// `d{i}_x d{i}_y d{i}_z`, the tip centre $d_i$, m (derived).
    pub tip: Option<[Column; 3]>,
    /// `n{i}_x n{i}_y n{i}_z`, the inward unit normal $n_i$ (derived).
    pub normal: Option<[Column; 3]>,
    /// `y{i}` $= \lVert f_i\rVert^2$, N² (not checked).
    pub squared_force: Option<Column>,
}

const AXES: [&str; 3] = ["x", "y", "z"];

/// `each(layout, m, f)`: `f(layout, i)` for the fingers i = 1 … m, in order.
fn each<L: Layout, T>(
    layout: &mut L,
    fingers: usize,
    mut f: impl FnMut(&mut L, usize) -> Result<T>,
) -> Result<Vec<T>> {
    (1..=fingers).map(|i| f(layout, i)).collect()
}

impl Schema for SpecialHandColumns {
    type Shape = usize;

    fn layout<L: Layout>(layout: &mut L, &fingers: &usize) -> Result<Self> {
        let t = layout.required("t")?;
        let (mut position, mut angles) = ([[t; 3]; 3], [[t; 3]; 3]);
        for order in 0..3 {
            position[order] = layout.all(["x_o", "y_o", "z_o"].map(|n| derivative(n, order)))?;
            angles[order] = layout.all(["phi", "theta", "psi"].map(|n| derivative(n, order)))?;
        }
        let sigma = |order| {
            move |l: &mut L, i| l.all([1, 2].map(|j| derivative(&format!("sigma{i}_{j}"), order)))
        };
        let joints = |order| {
            move |l: &mut L, i| {
                l.all([1, 2, 3, 4, 5].map(|j| derivative(&format!("q{i}_{j}"), order)))
            }
        };
        let vector = |prefix: &'static str| {
            move |l: &mut L, i| l.all_derived(AXES.map(|a| format!("{prefix}{i}_{a}")))
        };
        let sigma_values = each(layout, fingers, sigma(0))?;
        let sigma_rates = each(layout, fingers, sigma(1))?;
        let joints: [Vec<[Column; 5]>; 3] = [
            each(layout, fingers, joints(0))?,
            each(layout, fingers, joints(1))?,
            each(layout, fingers, joints(2))?,
        ];
        let contact = each(layout, fingers, vector("c"))?;
        let force = each(layout, fingers, |l, i| {
            l.all(AXES.map(|a| format!("f{i}_{a}")))
        })?;
        let torques = each(layout, fingers, |l, i| {
            l.all([1, 2, 3, 4, 5].map(|j| format!("tau{i}_{j}")))
        })?;
        let cosine = each(layout, fingers, |l, i| l.derived(&format!("cos_{i}")))?;
        let sigma_accelerations = each(layout, fingers, sigma(2))?;
        let tip = each(layout, fingers, vector("d"))?;
        let normal = each(layout, fingers, vector("n"))?;
        let omega = layout.all_derived(["omega_x", "omega_y", "omega_z"])?;
        let squared_force = each(layout, fingers, |l, i| l.derived(&format!("y{i}")))?;
        let fingers = (0..fingers)
            .map(|i| FingerColumns {
                sigma: [sigma_values[i], sigma_rates[i], sigma_accelerations[i]],
                joints: [joints[0][i], joints[1][i], joints[2][i]],
                contact: contact[i],
                force: force[i],
                torques: torques[i],
                cosine: cosine[i],
                tip: tip[i],
                normal: normal[i],
                squared_force: squared_force[i],
            })
            .collect();
        Ok(SpecialHandColumns {
            t,
            position,
            angles,
            fingers,
            omega,
        })
    }
}

/// The vector of the three columns `columns` of `row`.
#[inline]
pub fn vector(row: &[f64], columns: [Column; 3]) -> Vector3<f64> {
    Vector3::new(row[columns[0]], row[columns[1]], row[columns[2]])
}

/// Writes `values` into `row` at `columns` (nothing for a group the table does not have).
#[inline]
pub(super) fn put<const N: usize>(
    row: &mut [f64],
    columns: impl Into<Option<[Column; N]>>,
    values: [f64; N],
) {
    if let Some(columns) = columns.into() {
        for (column, value) in columns.into_iter().zip(values) {
            row[column] = value;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 21 + 40 m columns after `t`, every name once, the derived ones optional for a reader.
    #[test]
    fn the_layout_has_every_column_once_and_derived_ones_may_be_absent() {
        for m in [2, 3, 7] {
            let (written, names) = SpecialHandColumns::declare(&m).unwrap();
            assert_eq!(names.len(), 1 + 21 + 40 * m);
            assert_eq!(
                names[written.fingers[m - 1].torques[4].index()],
                format!("tau{m}_5")
            );
            let kept: Vec<String> = names
                .iter()
                .filter(|n| !(n.starts_with("cos_") || n.starts_with('d')))
                .cloned()
                .collect();
            let read = SpecialHandColumns::resolve(&kept, &m).unwrap();
            assert!(read
                .fingers
                .iter()
                .all(|f| f.cosine.is_none() && f.tip.is_none()));
            assert!(read.fingers[0].contact.is_some() && read.omega.is_some());
            let short = &names[..names.len() - 1];
            let read = SpecialHandColumns::resolve(short, &m).unwrap();
            assert!(read.fingers[m - 1].squared_force.is_none());
        }
    }
}
