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
    if cfg.fleet.is_some() {
        return run_fleet(&args, cfg, protocol);
    }
    let pb = progress_bar(1000, "run");
    let (summary, out) =
        geokeep_experiments::run::run(&cfg, protocol, |f| pb.set_position((f * 1000.0) as u64))?;
    pb.finish_and_clear();
    geokeep_experiments::run::write_outputs(&args.out, &cfg, &summary, &out)?;
    let run = geokeep_report::run::CaseRun::from_written(
        summary.clone(),
        &out,
        cfg.into_inner(),
        &args.out,
    )?;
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

/// A `[fleet]` configuration: every satellite's folder with its report, `separation.csv` and
/// the fleet's summary and report.
fn run_fleet(
    args: &RunArgs,
    cfg: geokeep_experiments::config::CheckedConfig,
    protocol: geokeep_sim::Protocol,
) -> Result<()> {
    let n = cfg.fleet.as_ref().map_or(0, |f| f.size());
    let pb = progress_bar(1000, "fleet");
    pb.set_message(format!("fleet of {n}"));
    let (summary, run) = geokeep_experiments::fleet::run_fleet(&cfg, protocol, |f| {
        pb.set_position((f * 1000.0) as u64)
    })?;
    pb.finish_and_clear();
    geokeep_experiments::fleet::write_fleet_outputs(&args.out, &cfg, &summary, &run)?;
    for (((name, c), s), out) in run
        .configs
        .iter()
        .zip(&run.summaries)
        .zip(&run.output.members)
    {
        let case =
            geokeep_report::run::CaseRun::from_output(s.clone(), out, c.clone().into_inner());
        geokeep_report::run::write_run_report(&args.out.join(name), case)?;
    }
    geokeep_report::fleet::write_fleet_report(&args.out)?;
    let f = summary.fleet.as_ref().expect("a fleet summary");
    for s in &f.satellites {
        eprintln!(
            "{}: Δv {:.2} m/s/yr, outside the box {:.3} % and the attitude window {:.3} % of \
             the time, {} ignitions",
            s.name,
            s.delta_v_m_s_per_yr,
            100.0 * s.station_outside_time_fraction,
            100.0 * s.attitude_outside_time_fraction,
            s.ignitions
        );
    }
    let how = format!(
        "{}{}",
        f.strategy,
        if f.one_at_a_time {
            ", one at a time"
        } else {
            ""
        }
    );
    if f.closest_approach_km.is_finite() {
        eprintln!(
            "fleet of {n} ({how}): closest approach {:.3} km ({} and {}, day {:.2}), {:.0} s \
             below {} km; {:.1} s",
            f.closest_approach_km,
            f.closest_approach_pair[0],
            f.closest_approach_pair[1],
            f.closest_approach_t_s / 86_400.0,
            f.time_below_min_separation_s,
            f.min_separation_km,
            summary.wall_time_s
        );
    } else {
        eprintln!(
            "fleet of {n} ({how}): no pair to keep apart; {:.1} s",
            summary.wall_time_s
        );
    }
    print_warnings("fleet", &summary.warnings);
    eprintln!("wrote {}", args.out.display());
    if args.fail_on_warning && !summary.warnings.is_empty() {
        return Err(Finished(EXIT_WARNINGS).into());
    }
    Ok(())
}
