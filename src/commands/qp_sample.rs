//! `geokeep qp-sample`: the QP MPC (or the MILP MPC) run on the discrete linear model, every
//! problem it solved written as JSON.

use super::shared::{progress_bar, ConfigSource};
use anyhow::{bail, Context, Result};
use clap::Args;
use std::io::Write;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct QpSampleArgs {
    #[command(flatten)]
    source: ConfigSource,
    /// Number of closed-loop steps (one QP each).
    #[arg(long)]
    count: usize,
    /// Whose problems: qp-mpc (qp_0000.json, …) or milp-mpc (miqp_0000.json, …, the relaxed
    /// QP with its SOS1 groups).
    #[arg(long, default_value = "qp-mpc")]
    controller: String,
    /// Output directory (qp_0000.json, qp_0001.json, …).
    #[arg(long)]
    out: PathBuf,
}

pub fn run(args: QpSampleArgs) -> Result<()> {
    let cfg = args.source.load()?;
    if args.count == 0 {
        bail!("--count = 0: must be at least 1");
    }
    let milp = match args.controller.as_str() {
        "qp-mpc" => false,
        "milp-mpc" => true,
        other => bail!("--controller = \"{other}\": qp-sample knows qp-mpc and milp-mpc"),
    };
    if !milp && cfg.controller.qp_mpc.magnitude_cone {
        bail!("controller.qp_mpc.magnitude_cone = true: qp-sample writes QPs without cones");
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let pb = progress_bar(args.count as u64, "qp-sample");
    fn write<T: serde::Serialize>(path: PathBuf, value: &T) -> std::io::Result<()> {
        geokeep_experiments::atomic::write(&path, |w| {
            serde_json::to_writer(&mut *w, value)?;
            writeln!(w)?;
            Ok(())
        })
        .map_err(std::io::Error::other)
    }
    if milp {
        geokeep_experiments::qp_sample::sample_miqps(&cfg, args.count, |k, qp| {
            pb.inc(1);
            write(args.out.join(format!("miqp_{k:04}.json")), &qp)
        })?;
    } else {
        geokeep_experiments::qp_sample::sample_qps(&cfg, args.count, |k, qp| {
            pb.inc(1);
            write(args.out.join(format!("qp_{k:04}.json")), &qp)
        })?;
    }
    pb.finish_and_clear();
    let what = if milp { "MIQPs" } else { "QPs" };
    eprintln!("wrote {} {what} to {}", args.count, args.out.display());
    Ok(())
}
