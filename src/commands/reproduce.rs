//! `geokeep reproduce`: the paper's cases in parallel, each in its own directory, and the
//! report comparing them with the paper.

use super::shared::{
    print_warnings, progress_bar, run_summary_line, ConfigSource, Finished, ProtocolArgs, Took,
    EXIT_WARNINGS,
};
use crate::values;
use anyhow::{bail, Context, Result};
use clap::Args;
use indicatif::ProgressBar;
use std::num::NonZeroUsize;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct ReproduceArgs {
    #[command(flatten)]
    source: ConfigSource,
    #[command(flatten)]
    protocol: ProtocolArgs,
    /// Exit with status 3 when any case has health warnings.
    #[arg(long)]
    fail_on_warning: bool,
    /// Comma-separated subset of the cases (default: all of them).
    #[arg(long, value_delimiter = ',', value_parser = values::case())]
    cases: Vec<String>,
    /// Worker threads (default: one per core).
    #[arg(long, value_parser = values::count)]
    jobs: Option<NonZeroUsize>,
    /// Output directory.
    #[arg(long, default_value = "out/reproduce")]
    out: PathBuf,
}

pub fn run(args: ReproduceArgs) -> Result<()> {
    use geokeep_experiments::reproduce::{paper_cases, reproduce, select_cases};
    let base = args.source.load()?.into_inner();
    let protocol = args.protocol.protocol()?;
    let cases = select_cases(paper_cases(&base), &args.cases)?;
    // rayon's 0 is its default: one thread per core.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.jobs.map_or(0, NonZeroUsize::get))
        .build()
        .context("starting the worker threads")?;
    let multi = indicatif::MultiProgress::new();
    let bars: Vec<ProgressBar> = cases
        .iter()
        .map(|c| {
            let pb = multi.add(progress_bar(1000, c.name));
            pb.tick();
            pb
        })
        .collect();
    let progress = |i: usize, f: f64| bars[i].set_position((f * 1000.0) as u64);
    let rep = pool.install(|| reproduce(&args.out, &cases, protocol, &progress))?;
    for pb in &bars {
        pb.finish_and_clear();
    }
    let report = geokeep_report::reproduction::write_reproduction_report(&args.out, &rep)?;
    for o in &rep.cases {
        match (&o.summary, &o.error) {
            (Some(s), _) => eprintln!(
                "{:>18}: {}",
                o.name,
                run_summary_line(&s.metrics, Took::Seconds(o.wall_time_s))
            ),
            (None, e) => eprintln!("{:>18}: failed: {}", o.name, e.as_deref().unwrap_or("")),
        }
    }
    let mut warned = false;
    for o in &rep.cases {
        if let Some(s) = &o.summary {
            print_warnings(&o.name, &s.warnings);
            warned |= !s.warnings.is_empty();
        }
    }
    eprintln!("wrote {} ({:.1} s)", report.display(), rep.wall_time_s);
    if rep.cases.iter().any(|o| o.error.is_some()) {
        bail!("some cases failed; see {}", report.display());
    }
    if warned && args.fail_on_warning {
        return Err(Finished(EXIT_WARNINGS).into());
    }
    Ok(())
}
