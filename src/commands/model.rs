//! `geokeep model export`: the linear model (eq. 7) and the controller matrices as JSON.

use super::shared::ConfigSource;
use anyhow::Result;
use clap::Subcommand;
use geokeep_experiments::scenario::Scenario;
use geokeep_model::constants::DAY_S;
use std::io::Write;
use std::path::{Path, PathBuf};

#[derive(Subcommand, Debug)]
pub enum ModelAction {
    /// Write A_c, B_c, Bw_c, A_d, B_d, Bw_d, Q, R, P, K_lqr and the thruster geometry as JSON.
    Export {
        #[command(flatten)]
        source: ConfigSource,
        /// Output JSON file.
        #[arg(long)]
        out: PathBuf,
    },
}

pub fn run(action: ModelAction) -> Result<()> {
    match action {
        ModelAction::Export { source, out } => export(&source, &out),
    }
}

fn export(source: &ConfigSource, out: &Path) -> Result<()> {
    let cfg = source.load()?;
    let sc = Scenario::new(&cfg, 2.0 * DAY_S);
    let v = geokeep_experiments::export::try_model_export(
        &sc,
        &cfg.controller.weights,
        cfg.controller.dt_s,
    )?;
    geokeep_experiments::atomic::write(out, |w| {
        serde_json::to_writer(&mut *w, &v)?;
        writeln!(w)?;
        Ok(())
    })?;
    eprintln!("wrote {}", out.display());
    Ok(())
}
