//! The typed columns of a special-hand trajectory (docs/output-contract.md, `special_hand`): one
//! [`Column`] handle per column, named once in [`SpecialHandColumns::layout`], used by the planner
//! that writes the rows, the verification and the pictures that read them.

use super::surface::Surface;
use crate::rotations::rpy_matrix;
use crate::schema::{derivative, vector, Column, Layout, Schema};
use crate::Result;
use nalgebra::{Vector2, Vector3};
use std::sync::{Arc, Mutex, PoisonError};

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

impl Schema for SpecialHandColumns {
    type Shape = usize;

    fn layout<L: Layout>(layout: &mut L, &fingers: &usize) -> Result<Self> {
        let t = layout.required("t")?;
        let (mut position, mut angles) = ([[t; 3]; 3], [[t; 3]; 3]);
        for order in 0..3 {
            position[order] = layout.all(["x_o", "y_o", "z_o"].map(|n| derivative(n, order)))?;
            angles[order] = layout.all(["phi", "theta", "psi"].map(|n| derivative(n, order)))?;
        }
        // each group in turn, its fingers in order (the handles of `t` stand for those to come)
        let mut all = vec![
            FingerColumns {
                sigma: [[t; 2]; 3],
                joints: [[t; 5]; 3],
                contact: None,
                force: [t; 3],
                torques: [t; 5],
                cosine: None,
                tip: None,
                normal: None,
                squared_force: None,
            };
            fingers
        ];
        let sigma = |i, order| [1, 2].map(|j| derivative(&format!("sigma{i}_{j}"), order));
        for order in 0..2 {
            for (f, i) in all.iter_mut().zip(1..) {
                f.sigma[order] = layout.all(sigma(i, order))?;
            }
        }
        for order in 0..3 {
            for (f, i) in all.iter_mut().zip(1..) {
                let names = [1, 2, 3, 4, 5].map(|j| derivative(&format!("q{i}_{j}"), order));
                f.joints[order] = layout.all(names)?;
            }
        }
        for (f, i) in all.iter_mut().zip(1..) {
            f.contact = layout.all_derived(AXES.map(|a| format!("c{i}_{a}")))?;
        }
        for (f, i) in all.iter_mut().zip(1..) {
            f.force = layout.all(AXES.map(|a| format!("f{i}_{a}")))?;
        }
        for (f, i) in all.iter_mut().zip(1..) {
            f.torques = layout.all([1, 2, 3, 4, 5].map(|j| format!("tau{i}_{j}")))?;
        }
        for (f, i) in all.iter_mut().zip(1..) {
            f.cosine = layout.derived(&format!("cos_{i}"))?;
        }
        for (f, i) in all.iter_mut().zip(1..) {
            f.sigma[2] = layout.all(sigma(i, 2))?;
        }
        for (f, i) in all.iter_mut().zip(1..) {
            f.tip = layout.all_derived(AXES.map(|a| format!("d{i}_{a}")))?;
        }
        for (f, i) in all.iter_mut().zip(1..) {
            f.normal = layout.all_derived(AXES.map(|a| format!("n{i}_{a}")))?;
        }
        let omega = layout.all_derived(["omega_x", "omega_y", "omega_z"])?;
        for (f, i) in all.iter_mut().zip(1..) {
            f.squared_force = layout.derived(&format!("y{i}"))?;
        }
        Ok(SpecialHandColumns {
            t,
            position,
            angles,
            fingers: all,
            omega,
        })
    }
}

impl SpecialHandColumns {
    /// [`Schema::declare`] for `fingers` fingers, once per process: the handles and the header are
    /// the same for every structure and plan with that many fingers, which share them.
    ///
    /// # Errors
    /// As [`Schema::declare`].
    pub fn shared(fingers: usize) -> Result<(Self, Arc<[String]>)> {
        static DECLARED: Mutex<Vec<(SpecialHandColumns, Arc<[String]>)>> = Mutex::new(Vec::new());
        let mut declared = DECLARED.lock().unwrap_or_else(PoisonError::into_inner);
        if let Some((columns, names)) = declared.iter().find(|(c, _)| c.fingers.len() == fingers) {
            return Ok((columns.clone(), Arc::clone(names)));
        }
        let (columns, names) = Self::declare(&fingers)?;
        declared.push((columns.clone(), Arc::clone(&names)));
        Ok((columns, names))
    }

    /// The contact point $c_i$ (m) and the inward normal $n_i$ of finger `i` (0-based) in `row`:
    /// the `c{i}_*` and `n{i}_*` columns where the table has them, else (77) at the row's pose and
    /// $\sigma_i$ on `surface`: $c_i = p_o + \Omega p^o(\sigma_i)$, $n_i = \Omega n^o(\sigma_i)$.
    pub fn contact_and_normal(
        &self,
        row: &[f64],
        i: usize,
        surface: &impl Surface,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let finger = &self.fingers[i];
        let sigma = Vector2::from(finger.sigma[0].map(|c| row[c]));
        let rotation = rpy_matrix(&vector(row, self.angles[0]));
        let contact = finger.contact.map_or_else(
            || vector(row, self.position[0]) + rotation * surface.point(&sigma).value,
            |c| vector(row, c),
        );
        let normal = finger.normal.map_or_else(
            || rotation * surface.inward_normal(&sigma).value,
            |c| vector(row, c),
        );
        (contact, normal)
    }

    /// $\cos\angle(f_i, n_i) = f_i\cdot n_i/\lVert f_i\rVert$ of finger `i` (0-based) in `row`
    /// (0 where $f_i = 0$; Figure 13): the `cos_{i}` column where the table has it, else from the
    /// force and [`SpecialHandColumns::contact_and_normal`].
    pub fn cosine(&self, row: &[f64], i: usize, surface: &impl Surface) -> f64 {
        if let Some(column) = self.fingers[i].cosine {
            return row[column];
        }
        let force = vector(row, self.fingers[i].force);
        let normal = self.contact_and_normal(row, i, surface).1;
        let norm = force.norm();
        if norm > 0.0 {
            force.dot(&normal) / norm
        } else {
            0.0
        }
    }
}
