//! `geokeep propagate`: the truth with thrusters off and the attitude loop on, as a CSV.

use super::shared::{progress_bar, ConfigSource};
use crate::values;
use anyhow::{Context, Result};
use clap::Args;
use geokeep_experiments::propagate::propagate_csv;
use geokeep_experiments::scenario::Scenario;
use geokeep_model::constants::DAY_S;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct PropagateArgs {
    #[command(flatten)]
    source: ConfigSource,
    /// Override the scenario epoch (UTC, ISO 8601).
    #[arg(long, value_parser = values::epoch)]
    epoch: Option<String>,
    /// Days to propagate.
    #[arg(
        long,
        default_value_t = 10.0,
        allow_negative_numbers = true,
        value_parser = values::positive
    )]
    days: f64,
    /// Output sample spacing (s).
    #[arg(
        long,
        default_value_t = 3600.0,
        allow_negative_numbers = true,
        value_parser = values::positive
    )]
    out_step: f64,
    /// Output CSV file.
    #[arg(long)]
    out: PathBuf,
}

pub fn run(args: PropagateArgs) -> Result<()> {
    let mut cfg = args.source.load_unchecked()?;
    if let Some(epoch) = &args.epoch {
        cfg.scenario.epoch_utc = epoch.clone();
    }
    let cfg = cfg.check().context("--epoch")?;
    let sc = Scenario::new(&cfg, args.days * DAY_S);
    let pb = progress_bar(1000, "propagate");
    geokeep_experiments::atomic::write(&args.out, |w| {
        propagate_csv(&sc, args.days, args.out_step, w, |f| {
            pb.set_position((f * 1000.0) as u64)
        })?;
        Ok(())
    })?;
    pb.finish_and_clear();
    eprintln!("wrote {}", args.out.display());
    Ok(())
}
