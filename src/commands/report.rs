//! `geokeep report`: a `run`, `reproduce` or `grid` directory's report written again from its
//! finished outputs, without running anything.

use anyhow::Result;
use std::path::{Path, PathBuf};

pub fn run(dir: &Path) -> Result<()> {
    let path = regenerate_report(dir)?;
    eprintln!("wrote {}", path.display());
    Ok(())
}

/// Rewrites the report of a `grid`, `reproduce` or `run` directory from its files.
fn regenerate_report(dir: &Path) -> Result<PathBuf> {
    use geokeep_experiments::report::{write_run_report, ReportError};
    if geokeep_experiments::grid::Manifest::path(dir).exists() {
        Ok(geokeep_experiments::grid::merge(dir)?.report)
    } else if dir.join("reproduce.json").exists() {
        Ok(geokeep_experiments::reproduce::write_reproduction_report(
            dir,
        )?)
    } else if dir.join("summary.json").exists() {
        Ok(write_run_report(dir)?)
    } else {
        Err(ReportError::NotAResultDirectory(dir.to_path_buf()).into())
    }
}
