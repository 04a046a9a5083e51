//! The columns of a table ([`super::table`]) and the cells of its rows.

#[cfg(feature = "parquet")]
use std::path::Path;

#[cfg(feature = "parquet")]
use crate::error::Error;

/// The type of a column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A number, always written (NaN and infinities as they are).
    Float,
    /// A number that may be undefined: an empty CSV cell, a Parquet null.
    OptFloat,
    /// An index or a count.
    Int,
    /// A flag.
    Bool,
}

/// A column: its name (the CSV header's) and type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Column {
    /// Header name.
    pub name: &'static str,
    /// Type.
    pub kind: Kind,
}

impl Column {
    /// A column named `name` of type `kind`.
    pub const fn new(name: &'static str, kind: Kind) -> Self {
        Column { name, kind }
    }
}

/// One cell of a row, of its column's [`Kind`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Cell {
    /// For [`Kind::Float`].
    Float(f64),
    /// For [`Kind::OptFloat`]: `None`, or a value that is not finite, is undefined.
    OptFloat(Option<f64>),
    /// For [`Kind::Int`].
    Int(i64),
    /// For [`Kind::Bool`].
    Bool(bool),
}

/// The error of a cell whose kind is not its column's.
#[cfg(feature = "parquet")]
pub(super) fn mismatch(path: &Path, column: &Column, cell: &Cell) -> Error {
    Error::Write {
        path: path.to_path_buf(),
        source: std::io::Error::other(format!(
            "column `{}` ({:?}) got the cell {cell:?}",
            column.name, column.kind
        )),
    }
}
