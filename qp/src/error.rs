//! Malformed input: [`QpError`] and the position of an offending entry.

use std::fmt;

use thiserror::Error;

/// Position of an offending entry in a vector or a matrix.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Entry {
    /// `[i]` of a vector.
    Vector(usize),
    /// `[i, j]` of a matrix.
    Matrix(usize, usize),
    /// `[j]` of row `i` of a JSON array of rows.
    Row(usize),
}

impl fmt::Display for Entry {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Entry::Vector(i) => write!(f, "[{i}]"),
            Entry::Matrix(i, j) => write!(f, "[{i}, {j}]"),
            Entry::Row(i) => write!(f, " row {i}"),
        }
    }
}

/// Malformed QP data. Each variant names the offending field and value.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum QpError {
    /// A vector or matrix has the wrong size.
    #[error("dimension mismatch: {field} has {found} {what}, expected {expected}")]
    DimensionMismatch {
        field: &'static str,
        what: &'static str,
        expected: usize,
        found: usize,
    },
    /// NaN (anywhere) or ±∞ (in H, A, f, cones).
    #[error("{field}{entry} = {value} is not a finite number")]
    NotFinite {
        field: &'static str,
        entry: Entry,
        value: f64,
    },
    /// H is not symmetric.
    #[error("H is not symmetric: H[{i}, {j}] = {hij} but H[{j}, {i}] = {hji}")]
    NotSymmetric {
        i: usize,
        j: usize,
        hij: f64,
        hji: f64,
    },
    /// The Cholesky factorisation of H met a non-positive pivot.
    #[error(
        "H is not positive definite: pivot {pivot} of its Cholesky factorisation is {value:e}"
    )]
    NotPositiveDefinite { pivot: usize, value: f64 },
    /// A lower bound exceeds its upper bound.
    #[error("{lower}[{index}] = {lo} exceeds {upper}[{index}] = {hi}")]
    InconsistentBounds {
        lower: &'static str,
        upper: &'static str,
        index: usize,
        lo: f64,
        hi: f64,
    },
    /// A lower bound of +∞ or an upper bound of −∞.
    #[error("{field}[{index}] = {value} cannot be met by any point")]
    ImpossibleBound {
        field: &'static str,
        index: usize,
        value: f64,
    },
    /// A malformed second-order cone.
    #[error("socs[{index}]: {reason}")]
    InvalidCone { index: usize, reason: String },
    /// The back-end cannot handle second-order cones.
    #[error("the {backend} back-end does not accept second-order cones (socs has {count})")]
    ConesNotSupported { backend: &'static str, count: usize },
    /// A JSON array of rows is ragged.
    #[error("{field} row {row} has {found} entries, expected {expected}")]
    RaggedRows {
        field: &'static str,
        row: usize,
        expected: usize,
        found: usize,
    },
    /// A solver setting is out of range.
    #[error("setting {field} = {value} is invalid: {reason}")]
    InvalidSetting {
        field: &'static str,
        value: f64,
        reason: &'static str,
    },
    /// A working set given to start a solve from names a constraint that does not exist or
    /// names one twice.
    #[error("working set entry {position} (constraint {index}): {reason}")]
    InvalidWorkingSet {
        position: usize,
        index: usize,
        reason: &'static str,
    },
    /// The back-end library refused the data.
    #[error("{backend} rejected the problem: {message}")]
    Backend {
        backend: &'static str,
        message: String,
    },
}
