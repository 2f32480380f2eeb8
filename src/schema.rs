//! Typed columns: a structure declares the columns of its trajectory once, and the planner that
//! writes them, the verification and the figures that read them use the same handles.
//!
//! A structure's columns are a plain struct of [`Column`] handles (one field per column, arrays for
//! per-finger or per-component groups) that implements [`Schema`]. Its one method,
//! [`Schema::layout`], names every column in the order of the file, asking a [`Layout`] for each:
//!
//! * [`Schema::declare`] runs it with a layout that appends the names — the planner gets the
//!   handles and the header of the table it writes;
//! * [`Schema::resolve`] runs it with a layout that looks the names up in a table's header — the
//!   verification and the figures get the handles of a table read from disk, written by flathand or
//!   by any tool that follows `docs/output-contract.md` (extra columns are ignored, their order is
//!   free).
//!
//! So a name is written in one place, a column is read by its handle (`row[columns.x_o]`,
//! `table.values(columns.x_o)`), and a missing or duplicated column is an [`Error::Column`] naming
//! it, never a panic. A column the contract marks as *derived* (recomputable from others) is asked
//! for with [`Layout::derived`]: the planner always writes it, a reader gets `None` when it is absent
//! and recomputes it.
//!
//! ```
//! use flathand::schema::{Column, Layout, Schema};
//! use flathand::Result;
//!
//! /// A disc rolling on a line: its position, its angle and their rates.
//! struct RollingDisc {
//!     t: Column,
//!     position: [Column; 2],
//!     rate: [Column; 2],
//!     contact: Option<Column>,
//! }
//!
//! impl Schema for RollingDisc {
//!     type Shape = ();
//!     fn layout<L: Layout>(layout: &mut L, _: &()) -> Result<Self> {
//!         Ok(RollingDisc {
//!             t: layout.required("t")?,
//!             position: layout.all(["x", "phi"])?,
//!             rate: layout.all(["x_dot", "phi_dot"])?,
//!             contact: layout.derived("c_x")?,
//!         })
//!     }
//! }
//!
//! // the writer: handles and header
//! let (columns, names) = RollingDisc::declare(&())?;
//! assert_eq!(&names[..], ["t", "x", "phi", "x_dot", "phi_dot", "c_x"]);
//! let mut row = vec![0.0; names.len()];
//! row[columns.position[0]] = 0.5;
//! assert_eq!(row[1], 0.5);
//!
//! // a reader of another tool's file: any order, extra columns ignored, the derived one absent
//! let header: Vec<String> = ["phi_dot", "t", "note", "x", "x_dot", "phi"].map(String::from).into();
//! let read = RollingDisc::resolve(&header, &())?;
//! assert_eq!((read.t.index(), read.position[0].index()), (1, 3));
//! assert!(read.contact.is_none());
//!
//! // a missing column is an error naming it
//! let short: Vec<String> = ["t", "x"].map(String::from).into();
//! let error = RollingDisc::resolve(&short, &()).err().unwrap();
//! assert!(error.to_string().contains("`phi`"));
//! # Ok::<(), flathand::Error>(())
//! ```

use crate::{Error, Result};
use std::collections::HashMap;
use std::sync::Arc;

/// A column of a trajectory table: its position in a row, resolved once by a [`Layout`].
///
/// Rows are read and written through it, `row[column]`, for any row of `f64` (a slice, an array or
/// a `Vec`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Column(usize);

impl Column {
    /// The handle of the column at position `index` of a header, for code that walks every column
    /// of a table (the derivative check); a structure's columns come from its [`Schema`].
    pub fn at(index: usize) -> Column {
        Column(index)
    }

    /// The column's position in a row (0 is the first column).
    pub fn index(self) -> usize {
        self.0
    }
}

impl std::ops::Index<Column> for [f64] {
    type Output = f64;
    fn index(&self, column: Column) -> &f64 {
        &self[column.0]
    }
}

impl std::ops::IndexMut<Column> for [f64] {
    fn index_mut(&mut self, column: Column) -> &mut f64 {
        &mut self[column.0]
    }
}

impl std::ops::Index<Column> for Vec<f64> {
    type Output = f64;
    fn index(&self, column: Column) -> &f64 {
        &self[column.0]
    }
}

impl std::ops::IndexMut<Column> for Vec<f64> {
    fn index_mut(&mut self, column: Column) -> &mut f64 {
        &mut self[column.0]
    }
}

/// What a [`Schema`] asks for each of its columns, by name, in the order of the file.
pub trait Layout {
    /// A column the structure writes and its checks need; a reader without it fails with
    /// [`Error::Column`] naming it.
    fn required(&mut self, name: &str) -> Result<Column>;

    /// A column the contract marks as derived: the planner writes it (`Some`); a reader gets `None`
    /// when the table lacks it, and the checks recompute it from other columns.
    fn derived(&mut self, name: &str) -> Result<Option<Column>>;

    /// A column the planner writes for its users that no check reads (`not checked` in
    /// docs/output-contract.md): `Some` for the writer; a reader gets `None` when it is absent.
    fn optional(&mut self, name: &str) -> Result<Option<Column>> {
        self.derived(name)
    }

    /// [`Layout::required`] for each name, in order.
    fn all<const N: usize, S: AsRef<str>>(&mut self, names: [S; N]) -> Result<[Column; N]> {
        let mut columns = [Column(0); N];
        for (slot, name) in columns.iter_mut().zip(names) {
            *slot = self.required(name.as_ref())?;
        }
        Ok(columns)
    }

    /// [`Layout::derived`] for a group of names: `Some` only when every one is present.
    fn all_derived<const N: usize, S: AsRef<str>>(
        &mut self,
        names: [S; N],
    ) -> Result<Option<[Column; N]>> {
        let mut columns = [Column(0); N];
        let mut present = true;
        for (slot, name) in columns.iter_mut().zip(names) {
            match self.derived(name.as_ref())? {
                Some(column) => *slot = column,
                None => present = false,
            }
        }
        Ok(present.then_some(columns))
    }
}

/// The typed columns of a structure's trajectory (see the [module documentation](self)).
pub trait Schema: Sized {
    /// What the set of columns depends on: `()` for a fixed set, the number of fingers of a hand
    /// with any number of them, the planner's inputs…
    type Shape;

    /// Names every column, in the order the planner writes them, and returns their handles.
    fn layout<L: Layout>(layout: &mut L, shape: &Self::Shape) -> Result<Self>;

    /// The handles and the header of the table a planner writes (`t` first).
    ///
    /// # Errors
    /// [`Error::Column`] when the layout names a column twice (a mistake in the schema itself).
    fn declare(shape: &Self::Shape) -> Result<(Self, Arc<[String]>)> {
        let mut declare = Declare::default();
        let columns = Self::layout(&mut declare, shape)?;
        Ok((columns, declare.names.into()))
    }

    /// The handles of the columns of a table whose header is `names` (a table read from disk).
    ///
    /// # Errors
    /// [`Error::Column`] naming the first required column that is missing, or a column of the
    /// schema that the header holds twice.
    fn resolve(names: &[String], shape: &Self::Shape) -> Result<Self> {
        Self::layout(&mut Resolve::new(names), shape)
    }
}

/// The [`Layout`] of a writer: appends each name and hands out the next position.
#[derive(Debug, Default)]
struct Declare {
    names: Vec<String>,
    seen: HashMap<String, usize>,
}

impl Declare {
    fn push(&mut self, name: &str) -> Result<Column> {
        let at = self.names.len();
        if self.seen.insert(name.to_string(), at).is_some() {
            return Err(duplicated(name));
        }
        self.names.push(name.to_string());
        Ok(Column(at))
    }
}

impl Layout for Declare {
    fn required(&mut self, name: &str) -> Result<Column> {
        self.push(name)
    }

    fn derived(&mut self, name: &str) -> Result<Option<Column>> {
        self.push(name).map(Some)
    }
}

/// The [`Layout`] of a reader: finds each name in a table's header.
#[derive(Debug)]
struct Resolve<'a> {
    /// Position of each name of the header; `None` for a name the header holds more than once.
    positions: HashMap<&'a str, Option<usize>>,
}

impl<'a> Resolve<'a> {
    fn new(names: &'a [String]) -> Self {
        let mut positions = HashMap::with_capacity(names.len());
        for (at, name) in names.iter().enumerate() {
            positions
                .entry(name.as_str())
                .and_modify(|slot| *slot = None)
                .or_insert(Some(at));
        }
        Resolve { positions }
    }

    fn find(&self, name: &str) -> Result<Option<Column>> {
        match self.positions.get(name) {
            None => Ok(None),
            Some(Some(at)) => Ok(Some(Column(*at))),
            Some(None) => Err(duplicated(name)),
        }
    }
}

impl Layout for Resolve<'_> {
    fn required(&mut self, name: &str) -> Result<Column> {
        self.find(name)?.ok_or_else(|| Error::Column {
            column: name.to_string(),
            reason: "is missing: the checks of this structure need it (docs/output-contract.md)"
                .into(),
        })
    }

    fn derived(&mut self, name: &str) -> Result<Option<Column>> {
        self.find(name)
    }
}

fn duplicated(name: &str) -> Error {
    Error::Column {
        column: name.to_string(),
        reason: "appears more than once in the header: which one is meant is ambiguous".into(),
    }
}

/// The vector of the three `columns` of `row` (a position, a rate, a force…).
#[inline]
pub fn vector(row: &[f64], columns: [Column; 3]) -> nalgebra::Vector3<f64> {
    nalgebra::Vector3::new(row[columns[0]], row[columns[1]], row[columns[2]])
}

/// Writes `values` into `row` at `columns`; given an `Option` of columns (a derived or optional
/// group), nothing for a group the table does not have.
#[inline]
pub fn put<const N: usize>(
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

/// `name` with the suffix of its `order`-th time derivative (`_dot`, `_ddot`; order 0 is `name`),
/// as docs/output-contract.md spells rates and accelerations.
pub fn derivative(name: &str, order: usize) -> String {
    match order {
        0 => name.to_string(),
        1 => format!("{name}_dot"),
        2 => format!("{name}_ddot"),
        n => format!("{name}_d{n}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Two {
        a: Column,
        b: [Column; 2],
        c: Option<Column>,
    }

    impl Schema for Two {
        type Shape = usize;
        fn layout<L: Layout>(layout: &mut L, finger: &usize) -> Result<Self> {
            Ok(Two {
                a: layout.required("t")?,
                b: layout.all([1, 2].map(|j| format!("q{finger}_{j}")))?,
                c: layout.derived("c")?,
            })
        }
    }

    #[test]
    fn declare_and_resolve_agree_and_errors_name_the_column() {
        let (written, names) = Two::declare(&3).unwrap();
        assert_eq!(&names[..], ["t", "q3_1", "q3_2", "c"]);
        assert_eq!(written.b[1].index(), 2);
        let read = Two::resolve(&names, &3).unwrap();
        assert_eq!((read.a, read.b, read.c), (written.a, written.b, written.c));

        let header: Vec<String> = ["q3_2", "t", "q3_1", "q3_1"].map(String::from).into();
        let error = Two::resolve(&header, &3).err().unwrap();
        assert!(
            matches!(&error, Error::Column { column, .. } if column == "q3_1"),
            "{error}"
        );
        let header: Vec<String> = ["t", "q3_1"].map(String::from).into();
        let error = Two::resolve(&header, &3).err().unwrap();
        assert!(
            matches!(&error, Error::Column { column, reason } if column == "q3_2" && reason.contains("missing"))
        );
    }

    #[test]
    fn a_schema_naming_a_column_twice_is_an_error() {
        struct Twice;
        impl Schema for Twice {
            type Shape = ();
            fn layout<L: Layout>(layout: &mut L, _: &()) -> Result<Self> {
                layout.all(["t", "x", "t"])?;
                Ok(Twice)
            }
        }
        assert!(matches!(Twice::declare(&()), Err(Error::Column { column, .. }) if column == "t"));
    }
}
