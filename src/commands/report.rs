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
    use geokeep_report::ReportError;
    if geokeep_experiments::grid::Manifest::path(dir).exists() {
        let merged = geokeep_experiments::grid::merge(dir)?;
        Ok(geokeep_report::grid::write_grid_report(
            dir,
            &merged.status,
            &merged.rows,
        )?)
    } else if dir.join("reproduce.json").exists() {
        Ok(geokeep_report::reproduction::rewrite_reproduction_report(
            dir,
        )?)
    } else if dir.join("summary.json").exists() {
        Ok(geokeep_report::run::rewrite_run_report(dir)?)
    } else {
        Err(ReportError::NotAResultDirectory(dir.to_path_buf()).into())
    }
}
