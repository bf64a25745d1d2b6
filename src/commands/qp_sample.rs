//! `geokeep qp-sample`: the QP MPC (or the MILP MPC) run on the discrete linear model, every
//! problem it solved written as JSON.

use super::shared::{progress_bar, ConfigSource};
use crate::values;
use anyhow::{bail, Context, Result};
use clap::Args;
use geokeep_experiments::config::ControllerKind;
use std::io::Write;
use std::num::NonZeroUsize;
use std::path::PathBuf;

/// The controllers whose problems qp-sample can write.
const SAMPLED: &[ControllerKind] = &[ControllerKind::QpMpc, ControllerKind::MilpMpc];

#[derive(Args, Debug)]
pub struct QpSampleArgs {
    #[command(flatten)]
    source: ConfigSource,
    /// Number of closed-loop steps (one QP each).
    #[arg(long, value_parser = values::count)]
    count: NonZeroUsize,
    /// Whose problems: qp-mpc (qp_0000.json, …) or milp-mpc (miqp_0000.json, …, the relaxed
    /// QP with its SOS1 groups).
    #[arg(long, default_value = "qp-mpc", value_parser = values::kind_of(SAMPLED))]
    controller: ControllerKind,
    /// Output directory (qp_0000.json, qp_0001.json, …).
    #[arg(long)]
    out: PathBuf,
}

pub fn run(args: QpSampleArgs) -> Result<()> {
    let cfg = args.source.load()?;
    let count = args.count.get();
    let milp = args.controller == ControllerKind::MilpMpc;
    if !milp && cfg.controller.qp_mpc.magnitude_cone {
        bail!("controller.qp_mpc.magnitude_cone = true: qp-sample writes QPs without cones");
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let pb = progress_bar(count as u64, "qp-sample");
    fn write<T: serde::Serialize>(path: PathBuf, value: &T) -> std::io::Result<()> {
        geokeep_experiments::atomic::write(&path, |w| {
            serde_json::to_writer(&mut *w, value)?;
            writeln!(w)?;
            Ok(())
        })
        .map_err(std::io::Error::other)
    }
    if milp {
        geokeep_experiments::qp_sample::sample_miqps(&cfg, count, |k, qp| {
            pb.inc(1);
            write(args.out.join(format!("miqp_{k:04}.json")), &qp)
        })?;
    } else {
        geokeep_experiments::qp_sample::sample_qps(&cfg, count, |k, qp| {
            pb.inc(1);
            write(args.out.join(format!("qp_{k:04}.json")), &qp)
        })?;
    }
    pb.finish_and_clear();
    let what = if milp { "MIQPs" } else { "QPs" };
    eprintln!("wrote {count} {what} to {}", args.out.display());
    Ok(())
}
