//! What several commands share: where the configuration comes from (`--scenario`, `--config`),
//! the simulated and scored span (`--days`, `--scored-days`), progress bars, warnings, the
//! one-line summary of a finished run, and the exit status of a run whose warnings were asked
//! to fail it.

use crate::values;
use anyhow::{bail, Result};
use clap::Args;
use geokeep_experiments::config::{CheckedConfig, Config};
use geokeep_sim::metrics::MetricsSummary;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;

#[derive(Args, Debug, Clone)]
pub struct ConfigSource {
    /// Built-in scenario.
    #[arg(long, conflicts_with = "config", value_parser = values::scenario())]
    scenario: Option<String>,
    /// A TOML file on top of the scenario it names (`[scenario] name = ...`, default paper).
    #[arg(long)]
    config: Option<PathBuf>,
}

impl ConfigSource {
    /// The configuration as named, validated and checked.
    pub fn load(&self) -> Result<CheckedConfig> {
        Ok(self.load_unchecked()?.check()?)
    }

    /// The configuration as named, to be changed and then checked.
    pub fn load_unchecked(&self) -> Result<Config> {
        Ok(match (&self.scenario, &self.config) {
            (_, Some(path)) => Config::from_file(path)?,
            (Some(name), None) => Config::builtin(name)?,
            (None, None) => Config::builtin("paper")?,
        })
    }
}

#[derive(Args, Debug, Clone, Copy)]
pub struct ProtocolArgs {
    /// Simulated days (the paper: 425).
    #[arg(
        long,
        default_value_t = 425.0,
        allow_negative_numbers = true,
        value_parser = values::positive
    )]
    pub days: f64,
    /// Days scored at the end of the run. Default: the paper's 365 when the run has at least
    /// 425 days, otherwise the paper's fraction of it, 365/425 of --days.
    #[arg(long, allow_negative_numbers = true, value_parser = values::positive)]
    pub scored_days: Option<f64>,
}

impl ProtocolArgs {
    /// The protocol, with the scored span defaulted as the help text says.
    pub fn protocol(self) -> Result<geokeep_sim::Protocol> {
        use geokeep_sim::Protocol;
        let Some(scored_days) = self.scored_days else {
            return Ok(Protocol::scored_by_default(self.days));
        };
        if scored_days > self.days {
            bail!(
                "--scored-days = {scored_days}: must not exceed --days = {}",
                self.days
            );
        }
        Ok(Protocol {
            days: self.days,
            scored_days,
        })
    }
}

/// How long a run took, as its summary line says it.
#[derive(Debug, Clone, Copy)]
pub enum Took {
    /// Ran for this wall time (s).
    Seconds(f64),
    /// Found finished by an earlier invocation and not run again (a grid cell).
    Earlier,
}

impl std::fmt::Display for Took {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Took::Seconds(s) => write!(f, "{s:.1} s"),
            Took::Earlier => f.write_str("finished earlier"),
        }
    }
}

/// The one-line summary of a finished run, the same for `run`, each case of `reproduce` and
/// each cell of `grid run` so that their lines compare at a glance:
/// `Δv 84.31 m/s/yr, outside station 0.000 %, attitude 0.012 %; 12.3 s`.
pub fn run_summary_line(m: &MetricsSummary, took: Took) -> String {
    format!(
        "Δv {:.2} m/s/yr, outside station {:.3} %, attitude {:.3} %; {took}",
        m.delta_v_m_s.total_per_year,
        100.0 * m.station_keeping.time_outside_fraction,
        100.0 * m.attitude.time_outside_fraction,
    )
}

/// Exit status of a finished run whose warnings were asked to fail it (`--fail-on-warning`).
pub const EXIT_WARNINGS: u8 = 3;

/// A command that finished but must exit non-zero with this status (already reported).
#[derive(Debug)]
pub struct Finished(pub u8);

impl std::fmt::Display for Finished {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "exit status {}", self.0)
    }
}

impl std::error::Error for Finished {}

/// Prints a run's warnings on stderr.
pub fn print_warnings(who: &str, warnings: &[String]) {
    for w in warnings {
        eprintln!("warning: {who}: {w}");
    }
}

/// A progress bar of `len` steps labelled `msg`, drawn on stderr (which a script may discard)
/// so that stdout keeps only what a command prints as its result.
pub fn progress_bar(len: u64, msg: &'static str) -> ProgressBar {
    let pb = ProgressBar::new(len);
    pb.set_style(
        ProgressStyle::with_template("{msg:>10} [{bar:40}] {percent:>3}% eta {eta}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    pb.set_message(msg);
    pb
}
