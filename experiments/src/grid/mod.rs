//! Experiment grids (docs/architecture.md §8): a TOML spec of axes over any configuration field,
//! run cell by cell in parallel, resumable, splittable into shards for a Slurm job array, and
//! merged into one table and a comparative report.
//!
//! ```toml
//! name = "quantizers"
//! base = "paper"              # a built-in scenario, or: base_config = "my.toml"
//! days = 425                  # optional; defaults as `geokeep run`
//! scored_days = 365
//!
//! [axes]                      # cartesian product; the last axis varies fastest
//! "quantizer.kind" = ["continuous", "pwm", "sigma-delta", "milp-exact"]
//! "controller.weights.r_torque" = [0.0, 1e4]
//!
//! [[zip]]                     # axes that vary together instead of multiplying
//! "scenario.epoch_utc" = ["2017-01-01T00:00:00Z", "2026-06-01T00:00:00Z"]
//! "scenario.station_longitude_deg" = [0.0, 75.0]
//! ```
//!
//! - [`spec`]: the spec file and its checks; the factors of the product.
//! - [`cell`]: the cells: their configurations, ids, directories and state on disk, and how
//!   one cell is run and recorded.
//! - [`run`]: running the cells of a grid (or of one shard of it) in parallel.
//! - [`merge`]: `grid.toml`, the status of a grid directory, `grid.csv` and its rows.
//!
//! `report.md`, with the table of cells, the Pareto figures and one figure per numeric axis, is
//! `geokeep-report`'s (`geokeep_report::grid`), drawn from the merged rows.
//!
//! A grid directory `DIR` holds `grid.toml` (the spec as resolved, with the cell list),
//! `cells/<id>/` (each cell's `run` outputs, or its `error.txt`), and after a merge
//! `grid.csv`, `report.md` and `figures/`. Every file is written atomically; the shards of one
//! grid write only their own cells and identical copies of `grid.toml`, so they can share
//! `DIR` on a shared file system.

pub mod cell;
pub mod merge;
pub mod run;
pub mod spec;

pub use cell::{Cell, CellState};
pub use merge::{merge, status, GridStatus, Manifest};
pub use run::{run_grid, CellOutcome, GridEvent, Shard};
pub use spec::{Factor, Grid, GridSpec};

use std::path::PathBuf;
use thiserror::Error;

/// Why a grid could not be resolved, run or merged. A cell that fails is not an error of the
/// grid: it is recorded and counted ([`CellOutcome`]).
#[derive(Debug, Error)]
pub enum GridError {
    /// A file could not be read or written.
    #[error(transparent)]
    File(#[from] geokeep_model::error::FileError),
    /// The spec file (or `grid.toml`) is not a valid spec: malformed TOML, an unknown key, a
    /// value of the wrong type.
    #[error("{}: {message}", .path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// The parser's message.
        message: String,
    },
    /// A top-level field of the spec is wrong (`base`, `base_config`, `days`, …).
    #[error("{field}: {message}")]
    Spec {
        /// The field.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// An axis is malformed, or one of its values is not a valid value of its field.
    #[error("axis \"{axis}\"{}: {message}", value.as_ref().map(|v| format!(" = {v}")).unwrap_or_default())]
    Axis {
        /// The axis (a dotted configuration path).
        axis: String,
        /// The value, when one value is at fault.
        value: Option<String>,
        /// What is wrong.
        message: String,
    },
    /// A combination of axis values is not a valid configuration.
    #[error("cell {index} ({overrides}): {message}")]
    Cell {
        /// Position of the cell in the canonical order.
        index: usize,
        /// Its overrides, `path = value, …`.
        overrides: String,
        /// What is wrong.
        message: String,
    },
    /// A bad `--shard` or `--jobs`.
    #[error("{0}")]
    Usage(String),
    /// The directory holds no grid (no `grid.toml`).
    #[error("{}: not a grid directory (no grid.toml)", .0.display())]
    NotAGrid(PathBuf),
    /// `merge`: cells of the spec are not finished (listed).
    #[error("{count} of {total} cells are not finished: {list}")]
    Unfinished {
        /// How many.
        count: usize,
        /// Cells in the spec.
        total: usize,
        /// Their ids (the first few).
        list: String,
    },
}

impl GridError {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::File(geokeep_model::error::FileError::new(path, source))
    }
}
