//! `geokeep report`: a `run`, `reproduce` or `grid` directory's report written again from its
//! finished outputs, without running anything. A fleet run (`[fleet]`) has every satellite's
//! report written again, then the fleet's.

use anyhow::Result;
use std::path::{Path, PathBuf};

pub fn run(dir: &Path) -> Result<()> {
    let path = regenerate_report(dir)?;
    eprintln!("wrote {}", path.display());
    Ok(())
}

/// Rewrites the report of a `grid`, `reproduce` or `run` directory (a fleet run's included)
/// from its files.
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
    } else if dir.join("separation.csv").exists() && is_fleet_summary(&dir.join("summary.json"))? {
        Ok(geokeep_report::fleet::rewrite_fleet_report(dir)?)
    } else if dir.join("summary.json").exists() {
        Ok(geokeep_report::run::rewrite_run_report(dir)?)
    } else {
        Err(ReportError::NotAResultDirectory(dir.to_path_buf()).into())
    }
}

/// Whether `path` is the `summary.json` of a fleet run (it has a `fleet` object).
fn is_fleet_summary(path: &Path) -> Result<bool> {
    Ok(path.exists()
        && geokeep_experiments::summary::Summary::read(path)?
            .fleet
            .is_some())
}
