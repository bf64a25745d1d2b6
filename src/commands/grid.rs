//! `geokeep grid run | merge | status`: experiment grids run in parallel, resumable and
//! splittable into shards, merged into one table and a report.

use super::shared::{run_summary_line, Took};
use crate::values;
use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand};
use geokeep_experiments::grid::{CellState, GridStatus, Shard};
use indicatif::{ProgressBar, ProgressStyle};
use std::num::NonZeroUsize;
use std::path::{Path, PathBuf};

#[derive(Subcommand, Debug)]
pub enum GridAction {
    /// Run the cells of SPEC, each into DIR/cells/<id>/; a rerun skips the finished cells.
    /// Without --shard, merges at the end (grid.csv, report.md).
    Run(GridRunArgs),
    /// Check that every cell of the grid in DIR is finished (lists the missing and the failed),
    /// then write DIR/grid.csv and DIR/report.md. Exits non-zero if any cell is missing or
    /// failed.
    Merge {
        /// A grid directory (holds grid.toml).
        dir: PathBuf,
    },
    /// Print the finished / failed / missing counts of the grid in DIR.
    Status {
        /// A grid directory (holds grid.toml).
        dir: PathBuf,
    },
}

#[derive(Args, Debug)]
pub struct GridRunArgs {
    /// The grid spec (TOML).
    spec: PathBuf,
    /// Output directory (shared by the shards of one grid).
    #[arg(long)]
    out: PathBuf,
    /// Worker threads (default: SLURM_CPUS_PER_TASK under Slurm, otherwise one per core).
    #[arg(long, value_parser = values::count)]
    jobs: Option<NonZeroUsize>,
    /// Run only shard K of N (1-based, round-robin over the cells: `K/N`), or `slurm` for
    /// task SLURM_ARRAY_TASK_ID of SLURM_ARRAY_TASK_COUNT (an array submitted with
    /// --array=1-N).
    #[arg(long, value_parser = values::shard)]
    shard: Option<Shard>,
}

pub fn run(action: GridAction) -> Result<()> {
    match action {
        GridAction::Run(args) => grid_run(args),
        GridAction::Merge { dir } => grid_merge(&dir),
        GridAction::Status { dir } => grid_status(&dir),
    }
}

fn grid_run(args: GridRunArgs) -> Result<()> {
    use geokeep_experiments::grid::{run::default_jobs, run_grid, Grid, GridEvent};
    use std::sync::atomic::{AtomicUsize, Ordering};
    let env = |name: &str| std::env::var(name).ok();
    let shard = args.shard.unwrap_or(Shard::All);
    let grid = Grid::load(&args.spec)?;
    let jobs = args
        .jobs
        .map_or_else(|| default_jobs(env), NonZeroUsize::get);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .context("starting the worker threads")?;
    let total = grid
        .cells
        .iter()
        .filter(|c| shard.contains(c.index))
        .count();
    let which = match shard {
        Shard::All => String::new(),
        Shard::Part { k, n } => format!(" (shard {k}/{n})"),
    };
    eprintln!(
        "grid {}{which}: {total} of {} cells, {} days each, {jobs} worker thread{}",
        grid.spec.name,
        grid.cells.len(),
        grid.protocol.days,
        if jobs == 1 { "" } else { "s" }
    );
    let pb = ProgressBar::new(1000 * total as u64);
    pb.set_style(
        ProgressStyle::with_template(
            "{msg} [{bar:40}] elapsed {elapsed_precise}, eta {eta_precise}",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    pb.set_message(format!("0/{total} cells"));
    let done = AtomicUsize::new(0);
    let width = total.to_string().len();
    let events = |e: GridEvent<'_>| match e {
        GridEvent::Progress { per_mille } => pb.inc(per_mille),
        GridEvent::Finished { cell, outcome } => {
            let n = done.fetch_add(1, Ordering::Relaxed) + 1;
            pb.set_message(format!("{n}/{total} cells"));
            let what = match &outcome.result {
                Ok(s) => run_summary_line(
                    &s.metrics,
                    if outcome.skipped {
                        Took::Earlier
                    } else {
                        Took::Seconds(outcome.wall_time_s)
                    },
                ),
                Err(e) => format!("FAILED: {}", e.lines().next().unwrap_or("")),
            };
            pb.suspend(|| eprintln!("[{n:>width$}/{total}] {}: {what}", cell.id));
            if outcome.skipped {
                pb.reset_eta();
            }
        }
    };
    let ran = pool.install(|| run_grid(&grid, &args.out, shard, &events))?;
    pb.finish_and_clear();
    let failed = ran.failed();
    let skipped = ran.outcomes.iter().filter(|o| o.skipped).count();
    eprintln!(
        "{} cells run, {skipped} finished earlier, {failed} failed, in {:.1} s",
        ran.outcomes.len() - skipped,
        ran.wall_time_s
    );
    match shard {
        Shard::All => {
            let merged = geokeep_experiments::grid::merge(&args.out)?;
            let report =
                geokeep_report::grid::write_grid_report(&args.out, &merged.status, &merged.rows)?;
            print_leftovers(&merged.status);
            eprintln!("wrote {} and {}", merged.csv.display(), report.display());
        }
        Shard::Part { .. } => eprintln!(
            "merge the shards with: geokeep grid merge {}",
            args.out.display()
        ),
    }
    if failed > 0 {
        bail!(
            "{failed} of {} cells failed (see their error.txt under {})",
            ran.outcomes.len(),
            args.out.join("cells").display()
        );
    }
    Ok(())
}

fn grid_merge(dir: &Path) -> Result<()> {
    let merged = geokeep_experiments::grid::merge(dir)?;
    let report = geokeep_report::grid::write_grid_report(dir, &merged.status, &merged.rows)?;
    let status = &merged.status;
    print_leftovers(status);
    eprintln!("wrote {} and {}", merged.csv.display(), report.display());
    let failed = status.failed();
    if failed > 0 {
        let ids = status.ids(|s| matches!(s, CellState::Failed(_)));
        bail!(
            "{failed} of {} cells failed: {}",
            status.states.len(),
            ids.join(", ")
        );
    }
    Ok(())
}

fn print_leftovers(status: &GridStatus) {
    if !status.leftovers.is_empty() {
        eprintln!(
            "note: {} director{} under cells/ belong to no cell of this spec (left over from an \
             earlier one; not in the table): {}",
            status.leftovers.len(),
            if status.leftovers.len() == 1 {
                "y"
            } else {
                "ies"
            },
            status.leftovers.join(", ")
        );
    }
}

fn grid_status(dir: &Path) -> Result<()> {
    let status = geokeep_experiments::grid::status(dir)?;
    println!(
        "{}: {} cells: {} finished, {} failed, {} missing",
        status.manifest.name,
        status.states.len(),
        status.finished(),
        status.failed(),
        status.missing()
    );
    for (label, ids) in [
        ("failed", status.ids(|s| matches!(s, CellState::Failed(_)))),
        ("missing", status.ids(|s| matches!(s, CellState::Missing))),
    ] {
        if !ids.is_empty() {
            println!("{label}: {}", ids.join(", "));
        }
    }
    print_leftovers(&status);
    Ok(())
}
