//! A plan: the sampled trajectory of every variable of a hand-object structure.
//!
//! The flatness method computes every variable — object pose, contact points, joints, forces,
//! torques — from the flat output and its derivatives at each sample time. A [`Plan`] holds those
//! samples as a [`Table`]: named columns (the output contract of `conventions.md`), one row per time,
//! `t` first. The same table is what [`crate::output`] writes and what [`crate::verification`] reads,
//! so that the checks see exactly what a user exports.

use crate::forces::SolverCounts;
use crate::hand::Hand;
use crate::lanes::LaneBlock;
use crate::verification::Report;
use crate::Result;
use std::ops::Range;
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

    /// Appends the first `count` rows of a block of samples given by columns:
    /// `columns[c].lane(j)` is column c of row j (what a planner that evaluates four or eight
    /// samples at once holds, [`crate::lanes::Lanes`] or [`crate::lanes::Lanes8`]). A full block
    /// is transposed by [`crate::lanes::write_rows`].
    ///
    /// # Panics
    /// If there are not as many columns as names, or `count` exceeds the block's width.
    #[inline(always)]
    pub fn push_lanes<L: LaneBlock>(&mut self, columns: &[L], count: usize) {
        let width = self.names.len();
        assert_eq!(columns.len(), width, "one lane column per name");
        assert!(count <= L::WIDTH, "at most {} rows from lanes", L::WIDTH);
        let (start, n) = (self.data.len(), count * width);
        if count == L::WIDTH && L::WIDTH == crate::lanes::WIDE_LANES {
            // a full block of eight straight into the spare capacity: no zeros written first
            // (a tenth of a plan; with four lanes, whose rows are not transposed in registers,
            // the zeros measured faster)
            self.data.reserve(n);
            let rows = &mut self.data.spare_capacity_mut()[..n];
            crate::lanes::write_rows(columns, rows);
            // SAFETY: `write_rows` writes every element of `rows` (its contract, and it panics
            // unless `rows` holds `L::WIDTH` rows of `columns.len()` values: `n`), so the first
            // `start + n` elements are initialised; `n` fits in the capacity reserved above.
            unsafe { self.data.set_len(start + n) };
            return;
        }
        self.data.resize(start + n, 0.0);
        let rows = &mut self.data[start..];
        if count == L::WIDTH {
            crate::lanes::write_rows(columns, rows);
        } else {
            for (c, column) in columns.iter().enumerate() {
                for (j, &value) in column.lanes().iter().enumerate().take(count) {
                    rows[j * width + c] = value;
                }
            }
        }
    }

    /// Asks the processor to bring into its cache the lines that the values `ahead` will be
    /// written to, counted from the next value to be appended (`0..n`: the next n values), as far
    /// as the capacity reaches: a hint, with no effect on the table.
    ///
    /// For a planner's loop, before it computes a block of rows: the lines then arrive while the
    /// block is computed. A plan writes its table once, into lines not in the first-level cache;
    /// without the hint each store of a block waits at the head of the store buffer for its line,
    /// and the stores of the next block's arithmetic wait behind it. The three planes (the widest
    /// rows, 43 values) ask for a block's lines in two halves: 21–25 % less time per plan on
    /// eight lanes (13–20 % asked for at once); the sphere on a plane, with rows of 18–21 values,
    /// measured no faster (docs/spheres.md §5).
    #[inline(always)]
    pub fn prefetch(&mut self, ahead: Range<usize>) {
        #[cfg(target_arch = "x86_64")]
        {
            use core::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
            let spare = self.data.spare_capacity_mut();
            let end = ahead.end.min(spare.len());
            let Some(values) = spare.get(ahead.start..end) else {
                return;
            };
            // SAFETY: `_mm_prefetch` needs SSE, which every x86-64 processor has; a prefetch
            // reads nothing into the program and cannot fault (and the address is in the
            // vector's allocation all the same).
            let prefetch = |value: &std::mem::MaybeUninit<f64>| unsafe {
                _mm_prefetch::<_MM_HINT_T0>(value.as_ptr().cast())
            };
            // an address every 64 bytes (a line), and the last value: every line the values touch
            let mut k = 0;
            while k < values.len() {
                prefetch(&values[k]);
                k += 8;
            }
            if let Some(last) = values.last() {
                prefetch(last);
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        let _ = ahead;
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

    /// The column called `name` as a vector of samples, or `None` when absent.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let j = self.index(name)?;
        let n = self.names.len();
        Some(self.data.iter().skip(j).step_by(n).copied().collect())
    }

    /// The column called `name`.
    ///
    /// # Panics
    /// If it is absent: for verification code that reads the columns its own structure writes.
    pub fn expect(&self, name: &str) -> Vec<f64> {
        self.column(name)
            .unwrap_or_else(|| panic!("the plan has no column `{name}`"))
    }

    /// The sample times (the `t` column).
    pub fn times(&self) -> Vec<f64> {
        self.expect("t")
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

/// A hand-object structure: a type built from its hand description that plans by flatness and checks
/// the plan with the shared verification harness.
pub trait Structure {
    /// Computes the plan: every variable from the flat output and its derivatives, plus quadratures
    /// of the integral variables. No differential equation is integrated.
    fn plan(&self) -> Result<Plan>;

    /// Checks a plan of this structure independently of the planning path (Newton–Euler, rolling
    /// velocities from both bodies, re-integration, boundary conditions, derivative consistency).
    fn verify(&self, plan: &Plan) -> Result<Report>;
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
    let report = structure.verify(&plan)?;
    report.ensure_passed()?;
    Ok(VerifiedPlan { plan, report })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lanes::{Lanes, Lanes8};

    /// Full and partial blocks of four and eight lanes, with AVX-512 where the processor has it
    /// and the portable code: every value lands in its row and column, and nothing else is
    /// appended (the full eight-lane blocks go through the table's spare capacity); the
    /// [`Table::prefetch`] hints between them change nothing.
    #[test]
    fn lanes_are_pushed_as_rows() {
        fn check<L: LaneBlock>(width: usize) {
            let names: Vec<String> = (0..width).map(|c| format!("c{c}")).collect();
            let value = |block: usize, c: usize, j: usize| (1000 * block + 10 * c + j) as f64;
            let mut table = Table::with_capacity(names, 0);
            let counts = [L::WIDTH, L::WIDTH, 3, L::WIDTH, 1];
            for (block, &count) in counts.iter().enumerate() {
                let columns: Vec<L> = (0..width)
                    .map(|c| L::from_fn(|j| value(block, c, j)))
                    .collect();
                // hints before each block (as the three planes' loop), past the capacity, empty
                // and reversed: none may change what is pushed, or panic
                let values = L::WIDTH * width;
                for ahead in [
                    0..values / 2,
                    values / 2..usize::MAX,
                    3..3,
                    Range { start: 5, end: 2 },
                ] {
                    table.prefetch(ahead);
                }
                table.push_lanes(&columns, count);
            }
            let mut row = 0;
            for (block, &count) in counts.iter().enumerate() {
                for j in 0..count {
                    let expected: Vec<f64> = (0..width).map(|c| value(block, c, j)).collect();
                    assert_eq!(table.row(row), &expected[..], "width {width}, row {row}");
                    row += 1;
                }
            }
            assert_eq!(table.data.len(), row * width);
        }
        for portable in [false, true] {
            crate::lanes::set_portable(portable);
            for width in 1..=17 {
                check::<Lanes>(width);
                check::<Lanes8>(width);
            }
        }
        crate::lanes::set_portable(false);
    }

    #[test]
    fn table_rows_and_columns() {
        let mut t = Table::with_capacity(vec!["t".into(), "x".into()], 2);
        t.push_row(&[0.0, 1.0]);
        t.push_row(&[0.5, 2.0]);
        assert_eq!(t.rows(), 2);
        assert_eq!(t.column("x").unwrap(), vec![1.0, 2.0]);
        assert_eq!(t.times(), vec![0.0, 0.5]);
        assert_eq!(t.row(1), &[0.5, 2.0]);
        t.push_zeroed_row()[1] = 3.0;
        assert_eq!(t.rows(), 3);
        assert_eq!(t.row(2), &[0.0, 3.0]);
        assert!(t.column("y").is_none());
    }
}
