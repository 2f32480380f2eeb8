//! A plan: the sampled trajectory of every variable of a hand-object structure.
//!
//! The flatness method computes every variable — object pose, contact points, joints, forces,
//! torques — from the flat output and its derivatives at each sample time. A [`Plan`] holds those
//! samples as a [`Table`]: named columns (the output contract of `docs/output-contract.md`), one row per time,
//! `t` first. The same table is what [`crate::output`] writes and what [`crate::verification`] reads,
//! so that the checks see exactly what a user exports.

use crate::forces::SolverCounts;
use crate::hand::Hand;
use crate::schema::Column;
use crate::verification::Report;
use crate::Result;
use std::sync::Arc;

/// Named columns of samples, stored row-major (one row per time sample).
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// The column names, shared (a planner that makes many plans keeps one copy).
    names: Arc<[String]>,
    data: Vec<f64>,
}

impl Table {
    /// An empty table with these column names, with room for `rows` rows (one allocation).
    pub fn with_capacity(names: Vec<String>, rows: usize) -> Self {
        Self::with_shared_names(names.into(), rows)
    }

    /// [`Table::with_capacity`] with column names shared with other tables (no copy).
    pub fn with_shared_names(names: Arc<[String]>, rows: usize) -> Self {
        let data = Vec::with_capacity(names.len() * rows);
        Table { names, data }
    }

    /// Appends one row; its length must equal the number of columns.
    ///
    /// # Panics
    /// If the row length differs from the number of columns (a programming error of a planner).
    pub fn push_row(&mut self, row: &[f64]) {
        assert_eq!(
            row.len(),
            self.names.len(),
            "row length must match the columns"
        );
        self.data.extend_from_slice(row);
    }

    /// Appends a row of zeros and returns it, for a planner that writes its row in place.
    pub fn push_zeroed_row(&mut self) -> &mut [f64] {
        let (n, len) = (self.names.len(), self.data.len());
        self.data.resize(len + n, 0.0);
        &mut self.data[len..]
    }

    /// The column names, in order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Number of columns.
    pub fn columns(&self) -> usize {
        self.names.len()
    }

    /// Number of rows (samples).
    pub fn rows(&self) -> usize {
        self.data.len().checked_div(self.names.len()).unwrap_or(0)
    }

    /// Row `i` as a mutable slice, in column order (for planners that fill a row in passes).
    pub fn row_mut(&mut self, i: usize) -> &mut [f64] {
        let n = self.names.len();
        &mut self.data[i * n..(i + 1) * n]
    }

    /// Row `i` as a slice, in column order.
    pub fn row(&self, i: usize) -> &[f64] {
        let n = self.names.len();
        &self.data[i * n..(i + 1) * n]
    }

    /// Index of the column called `name`, if present.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// The samples of `column` (a handle of the table's [`crate::schema::Schema`]), in row order.
    pub fn values(&self, column: Column) -> Vec<f64> {
        let n = self.names.len();
        self.data
            .iter()
            .skip(column.index())
            .step_by(n)
            .copied()
            .collect()
    }

    /// The value of `column` in row `row`.
    pub fn value(&self, row: usize, column: Column) -> f64 {
        self.data[row * self.names.len() + column.index()]
    }

    /// The names shared by this table (a cheap clone), to build another table with the same columns.
    pub fn shared_names(&self) -> Arc<[String]> {
        Arc::clone(&self.names)
    }

    /// The column called `name` as a vector of samples, or `None` when absent.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let j = self.index(name)?;
        let n = self.names.len();
        Some(self.data.iter().skip(j).step_by(n).copied().collect())
    }
}

/// The result of planning a hand description: the resolved hand and the sampled trajectory.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The hand description as resolved (defaults filled in); written to `plan.json`.
    pub hand: Hand,
    /// Every variable at every sample time; written to `trajectory.csv` (and its `tau…` columns to
    /// `torques.csv`).
    pub trajectory: Table,
    /// How the contact forces were computed (dynamic structures): method and solver outcomes.
    pub force_solver: Option<SolverCounts>,
}

impl Plan {
    /// A plan of a kinematic structure (no force distribution).
    pub fn new(hand: Hand, trajectory: Table) -> Self {
        Plan {
            hand,
            trajectory,
            force_solver: None,
        }
    }

    /// The same plan with the outcomes of its force distribution.
    pub fn with_force_solver(mut self, counts: SolverCounts) -> Self {
        self.force_solver = Some(counts);
        self
    }

    /// Every variable of the plan at time `t` ∈ $[t_I, t_F]$, as one row of its table (same columns,
    /// `t` first): the flat output's polynomials evaluated at `t` and everything computed from them
    /// as the planner computes a sample; integral variables continue from the sample before `t`
    /// with the planner's quadrature rule. At a sample time it is that row of the table (the
    /// kinematics exactly, friction-cone forces to the solver's tolerance). It builds the structure
    /// from the plan's description on each call: a controller that asks often builds it once with
    /// [`Plan::evaluator`].
    ///
    /// # Errors
    /// [`crate::Error::OutsidePlan`] for a `t` outside the plan; the errors of building the
    /// structure and of computing the sample (a singular configuration, infeasible forces at `t`).
    pub fn at(&self, t: f64) -> Result<Vec<f64>> {
        self.evaluator()?.at(t)
    }

    /// The plan as a function of time, with its structure built once ([`Plan::at`]).
    pub fn evaluator(&self) -> Result<Evaluator<'_>> {
        Ok(Evaluator {
            structure: crate::structures::build(&self.hand)?,
            plan: self,
        })
    }

    /// Names of the joint-torque columns (those starting with `tau`), in order.
    pub fn torque_columns(&self) -> Vec<&str> {
        self.trajectory
            .names()
            .iter()
            .filter(|n| n.starts_with("tau"))
            .map(String::as_str)
            .collect()
    }
}

/// A plan as a function of time: its structure, built once from the plan's description
/// ([`Plan::evaluator`]).
pub struct Evaluator<'a> {
    structure: Box<dyn Structure>,
    plan: &'a Plan,
}

impl Evaluator<'_> {
    /// [`Plan::at`] with the structure already built.
    pub fn at(&self, t: f64) -> Result<Vec<f64>> {
        let motion = self.plan.hand.motion();
        let (start, end) = (motion.start_time, motion.end_time());
        if !(t >= start && t <= end) {
            return Err(crate::Error::OutsidePlan {
                time: t,
                start,
                end,
            });
        }
        self.structure.row_at(t, &self.plan.trajectory)
    }
}

/// A hand-object structure: a type built from its hand description that plans by flatness and checks
/// the plan with the shared verification harness.
pub trait Structure: Send + Sync {
    /// Computes the plan: every variable from the flat output and its derivatives, plus quadratures
    /// of the integral variables. No differential equation is integrated.
    fn plan(&self) -> Result<Plan>;

    /// Every variable at time `t` (in the plan's interval, which the caller checks), as one row of
    /// the table the planner writes; `plan` is that table, from which integral variables continue
    /// (from the last sample at or before `t`). See [`Plan::at`].
    fn row_at(&self, t: f64, plan: &Table) -> Result<Vec<f64>>;

    /// Checks a plan of this structure independently of the planning path (Newton–Euler, rolling
    /// velocities from both bodies, re-integration, boundary conditions, derivative consistency):
    /// the one harness of [`crate::verification::verify`], which reads the plan's columns and
    /// hand description only.
    fn verify(&self, plan: &Plan) -> Result<Report> {
        crate::verification::verify_plan(plan)
    }
}

/// A plan together with its verification report, as the CLI writes it.
#[derive(Debug, Clone)]
pub struct VerifiedPlan {
    /// The plan.
    pub plan: Plan,
    /// Its verification figures.
    pub report: Report,
}

/// Plans and verifies a hand description; fails when a verification figure exceeds its tolerance.
pub fn plan_and_verify(hand: &Hand) -> Result<VerifiedPlan> {
    let structure = crate::structures::build(hand)?;
    let plan = structure.plan()?;
    let mut report = structure.verify(&plan)?;
    report.ensure_passed()?;
    add_peak_torques(&plan, &mut report)?;
    Ok(VerifiedPlan { plan, report })
}

/// Puts the peak |τ| of every joint of a verified plan into its report
/// ([`crate::verification::Report::peak_joint_torques`]).
///
/// # Errors
/// The errors of [`crate::figures::peak_torques`].
pub(crate) fn add_peak_torques(
    plan: &Plan,
    report: &mut crate::verification::Report,
) -> Result<()> {
    let parameters: serde_json::Value =
        serde_json::from_str(&plan.hand.to_json()).unwrap_or_default();
    report.peak_joint_torques =
        crate::figures::peak_torques(plan.hand.structure_name(), &parameters, &plan.trajectory)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_rows_and_columns() {
        let mut t = Table::with_capacity(vec!["t".into(), "x".into()], 2);
        t.push_row(&[0.0, 1.0]);
        t.push_row(&[0.5, 2.0]);
        assert_eq!(t.rows(), 2);
        assert_eq!(t.column("x").unwrap(), vec![1.0, 2.0]);
        assert_eq!(t.column("t").unwrap(), vec![0.0, 0.5]);
        assert_eq!(t.row(1), &[0.5, 2.0]);
        t.push_zeroed_row()[1] = 3.0;
        assert_eq!(t.rows(), 3);
        assert_eq!(t.row(2), &[0.0, 3.0]);
        assert!(t.column("y").is_none());
    }
}
