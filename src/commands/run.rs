//! `geokeep run`: one closed-loop run (truth + controller + quantizer) and its outputs.

use super::shared::{
    print_warnings, progress_bar, run_summary_line, ConfigSource, Finished, ProtocolArgs, Took,
    EXIT_WARNINGS,
};
use crate::values;
use anyhow::Result;
use clap::Args;
use geokeep_experiments::config::ControllerKind;
use geokeep_quantizers::QuantizerKind;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct RunArgs {
    #[command(flatten)]
    source: ConfigSource,
    /// Controller, overriding controller.kind.
    #[arg(long, value_parser = values::kind::<ControllerKind>())]
    controller: Option<ControllerKind>,
    /// Quantizer, overriding quantizer.kind.
    #[arg(long, value_parser = values::kind::<QuantizerKind>())]
    quantizer: Option<QuantizerKind>,
    #[command(flatten)]
    protocol: ProtocolArgs,
    /// Exit with status 3 when the run has health warnings (for scripts and grids).
    #[arg(long)]
    fail_on_warning: bool,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
}

pub fn run(args: RunArgs) -> Result<()> {
    let mut cfg = args.source.load_unchecked()?;
    if let Some(kind) = args.controller {
        cfg.controller.kind = kind;
    }
    if let Some(kind) = args.quantizer {
        cfg.quantizer.kind = kind;
    }
    let cfg = cfg.check()?;
    let protocol = args.protocol.protocol()?;
    if args.protocol.scored_days.is_none() && protocol.scored_days < 365.0 {
        eprintln!(
            "scoring the last {:.3} days of {} (the paper's 365 of 425)",
            protocol.scored_days, protocol.days
        );
    }
    let pb = progress_bar(1000, "run");
    let (summary, out) =
        geokeep_experiments::run::run(&cfg, protocol, |f| pb.set_position((f * 1000.0) as u64))?;
    pb.finish_and_clear();
    geokeep_experiments::run::write_outputs(&args.out, &cfg, &summary, &out)?;
    let run = geokeep_report::run::CaseRun::from_output(summary.clone(), &out, cfg.into_inner());
    geokeep_report::run::write_run_report(&args.out, run)?;
    let m = &summary.metrics;
    let who = format!("{} + {}", summary.controller, summary.quantizer);
    eprintln!(
        "{who}: {}",
        run_summary_line(m, Took::Seconds(summary.wall_time_s))
    );
    eprintln!(
        "{who}: Δv {:.2} m/s over {} scored days; max wheel speed {:.2} rad/s",
        m.delta_v_m_s.total,
        // Two decimals: a default short run scores a fraction such as 25.764705… days.
        (summary.days_scored * 100.0).round() / 100.0,
        m.wheels.max_abs_speed_rad_s,
    );
    let nav = &summary.navigation;
    if nav.estimator != "perfect" {
        let e = nav.position_error_rms_m;
        let nees = nav
            .nees_mean
            .zip(nav.nees_interval)
            .map(|(m, [lo, hi])| format!(", mean NEES {m:.2} (consistent: {lo:.2} to {hi:.2})"))
            .unwrap_or_default();
        eprintln!(
            "{who}: navigation `{}`: RMS position error {:.1} / {:.1} / {:.1} m (radial / \
             along / cross){nees}, {} of {} fixes rejected",
            nav.estimator, e[0], e[1], e[2], nav.outliers_rejected, nav.fixes
        );
    }
    print_warnings(&who, &summary.warnings);
    eprintln!("wrote {}", args.out.display());
    if args.fail_on_warning && !summary.warnings.is_empty() {
        return Err(Finished(EXIT_WARNINGS).into());
    }
    Ok(())
}
