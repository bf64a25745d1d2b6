//! `geokeep` — thrust scheduling of GEO satellites with on-off electric thrusters.
//!
//! This file is the command line itself: the commands, their dispatch and the exit statuses.
//! Each command lives in its own module under [`commands`]; the values its flags accept are
//! declared in [`values`], most of them from the registries.
//!
//! Exit statuses: 0 done; 1 an error (reported on stderr); 2 a command line clap refuses (an
//! unknown flag, or a value outside what the flag accepts); 3 a finished run with health
//! warnings under `--fail-on-warning`.

mod commands;
mod values;

use clap::{Parser, Subcommand};
use commands::shared::Finished;
use commands::{config, ephemeris, grid, model, propagate, qp_sample, report, reproduce, run};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser, Debug)]
#[command(
    name = "geokeep",
    version,
    about = "Thrust scheduling of GEO satellites with on-off electric thrusters"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Inspect configurations.
    Config {
        #[command(subcommand)]
        action: config::ConfigAction,
    },
    /// Propagate the truth with thrusters off and the attitude loop on; write a CSV.
    Propagate(propagate::PropagateArgs),
    /// One closed-loop run (truth + controller + quantizer); writes config.toml,
    /// timeseries.csv, firings.csv and summary.json into DIR.
    Run(run::RunArgs),
    /// Reproduce the paper: its cases in parallel, each in DIR/<case>/, and DIR/report.md
    /// with the figures of its Fig. 2–5 and a paper-vs-geokeep table.
    Reproduce(reproduce::ReproduceArgs),
    /// Write DIR/report.md and its figures again from the finished outputs of a `run`,
    /// `reproduce` or `grid` directory, without running anything.
    Report {
        /// A `run`, `reproduce` or `grid` output directory.
        dir: PathBuf,
    },
    /// Experiment grids: a TOML spec of axes over any configuration field, run in parallel,
    /// resumable, splittable into shards (Slurm job arrays), merged into grid.csv and a report.
    Grid {
        #[command(subcommand)]
        action: grid::GridAction,
    },
    /// The linear model (eq. 7) and the controller matrices.
    Model {
        #[command(subcommand)]
        action: model::ModelAction,
    },
    /// Run the QP MPC on the discrete linear model and write every QP it solved as JSON.
    QpSample(qp_sample::QpSampleArgs),
    /// Print the analytic Sun and Moon positions (geocentric, J2000) and the Earth's
    /// orientation of date as JSON.
    #[command(long_about = ephemeris::LONG_ABOUT)]
    Ephemeris(ephemeris::EphemerisArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match dispatch(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            if let Some(Finished(code)) = e.downcast_ref::<Finished>() {
                return ExitCode::from(*code);
            }
            eprintln!("error: {}", error_chain(&e));
            ExitCode::FAILURE
        }
    }
}

/// The error and its causes, each stated once: a cause whose text its parent's message already
/// contains (many errors print their source) is not repeated.
fn error_chain(e: &anyhow::Error) -> String {
    let mut out = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if out.contains(&text) {
            continue;
        }
        if !out.is_empty() {
            out.push_str(": ");
        }
        out.push_str(&text);
    }
    out
}

fn dispatch(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Config { action } => config::run(action),
        Command::Propagate(args) => propagate::run(args),
        Command::Run(args) => run::run(args),
        Command::Reproduce(args) => reproduce::run(args),
        Command::Report { dir } => report::run(&dir),
        Command::Grid { action } => grid::run(action),
        Command::Model { action } => model::run(action),
        Command::QpSample(args) => qp_sample::run(args),
        Command::Ephemeris(args) => ephemeris::run(args),
    }
}
