//! `geokeep` — thrust scheduling of GEO satellites with on-off electric thrusters.

use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand};
use geokeep_experiments::config::{CheckedConfig, Config};
use geokeep_experiments::propagate::propagate_csv;
use geokeep_experiments::scenario::Scenario;
use geokeep_model::constants::DAY_S;
use geokeep_model::ephemeris::sun_moon_j2000;
use geokeep_model::time::{format_utc, parse_utc};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::Write;
use std::path::{Path, PathBuf};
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
        action: ConfigAction,
    },
    /// Propagate the truth with thrusters off and the attitude loop on; write a CSV.
    Propagate(PropagateArgs),
    /// One closed-loop run (truth + controller + quantizer); writes config.toml,
    /// timeseries.csv, firings.csv and summary.json into DIR.
    Run(RunArgs),
    /// Reproduce the paper: its cases in parallel, each in DIR/<case>/, and DIR/report.md
    /// with the figures of its Fig. 2–5 and a paper-vs-geokeep table.
    Reproduce(ReproduceArgs),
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
        action: GridAction,
    },
    /// The linear model (eq. 7) and the controller matrices.
    Model {
        #[command(subcommand)]
        action: ModelAction,
    },
    /// Run the QP MPC on the discrete linear model and write every QP it solved as JSON.
    QpSample(QpSampleArgs),
    /// Print the analytic Sun and Moon positions (geocentric, J2000) as JSON.
    Ephemeris {
        /// Epoch in UTC, ISO 8601 (e.g. 2017-01-01T00:00:00Z).
        #[arg(long)]
        epoch: String,
    },
}

#[derive(Subcommand, Debug)]
enum ConfigAction {
    /// Print the resolved configuration as TOML.
    Show(ConfigSource),
}

#[derive(Subcommand, Debug)]
enum GridAction {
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
struct GridRunArgs {
    /// The grid spec (TOML).
    spec: PathBuf,
    /// Output directory (shared by the shards of one grid).
    #[arg(long)]
    out: PathBuf,
    /// Worker threads (default: SLURM_CPUS_PER_TASK under Slurm, otherwise one per core).
    #[arg(long)]
    jobs: Option<usize>,
    /// Run only shard K of N (1-based, round-robin over the cells: `K/N`), or `slurm` for
    /// task SLURM_ARRAY_TASK_ID of SLURM_ARRAY_TASK_COUNT (an array submitted with
    /// --array=1-N).
    #[arg(long)]
    shard: Option<String>,
}

#[derive(Subcommand, Debug)]
enum ModelAction {
    /// Write A_c, B_c, Bw_c, A_d, B_d, Bw_d, Q, R, P, K_lqr and the thruster geometry as JSON.
    Export {
        #[command(flatten)]
        source: ConfigSource,
        /// Output JSON file.
        #[arg(long)]
        out: PathBuf,
    },
}

#[derive(Args, Debug)]
struct RunArgs {
    #[command(flatten)]
    source: ConfigSource,
    #[arg(long, help = controller_help())]
    controller: Option<String>,
    #[arg(long, help = quantizer_help())]
    quantizer: Option<String>,
    #[command(flatten)]
    protocol: ProtocolArgs,
    /// Exit with status 3 when the run has health warnings (for scripts and grids).
    #[arg(long)]
    fail_on_warning: bool,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
}

#[derive(Args, Debug, Clone, Copy)]
struct ProtocolArgs {
    /// Simulated days (the paper: 425).
    #[arg(long, default_value_t = 425.0, allow_negative_numbers = true)]
    days: f64,
    /// Days scored at the end of the run. Default: the paper's 365 when the run has at least
    /// 425 days, otherwise the paper's fraction of it, 365/425 of --days.
    #[arg(long, allow_negative_numbers = true)]
    scored_days: Option<f64>,
}

#[derive(Args, Debug)]
struct ReproduceArgs {
    #[command(flatten)]
    source: ConfigSource,
    #[command(flatten)]
    protocol: ProtocolArgs,
    /// Exit with status 3 when any case has health warnings.
    #[arg(long)]
    fail_on_warning: bool,
    /// Comma-separated subset of the cases (default: all of continuous, continuous-si,
    /// no-torque-penalty, pwm, sk-only, sigma-delta, milp-exact, milp-mpc).
    #[arg(long, value_delimiter = ',')]
    cases: Vec<String>,
    /// Worker threads (default: one per core).
    #[arg(long)]
    jobs: Option<usize>,
    /// Output directory.
    #[arg(long, default_value = "out/reproduce")]
    out: PathBuf,
}

#[derive(Args, Debug)]
struct QpSampleArgs {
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

#[derive(Args, Debug, Clone)]
struct ConfigSource {
    /// Built-in scenario: paper, realistic or efficient.
    #[arg(long, conflicts_with = "config")]
    scenario: Option<String>,
    /// A TOML file on top of the scenario it names (`[scenario] name = ...`, default paper).
    #[arg(long)]
    config: Option<PathBuf>,
}

impl ConfigSource {
    /// The configuration as named, validated and checked.
    fn load(&self) -> Result<CheckedConfig> {
        Ok(self.load_unchecked()?.check()?)
    }

    /// The configuration as named, to be changed and then checked.
    fn load_unchecked(&self) -> Result<Config> {
        Ok(match (&self.scenario, &self.config) {
            (_, Some(path)) => Config::from_file(path)?,
            (Some(name), None) => Config::builtin(name)?,
            (None, None) => Config::builtin("paper")?,
        })
    }
}

#[derive(Args, Debug)]
struct PropagateArgs {
    #[command(flatten)]
    source: ConfigSource,
    /// Override the scenario epoch (UTC, ISO 8601).
    #[arg(long)]
    epoch: Option<String>,
    /// Days to propagate.
    #[arg(long, default_value_t = 10.0, allow_negative_numbers = true)]
    days: f64,
    /// Output sample spacing (s).
    #[arg(long, default_value_t = 3600.0, allow_negative_numbers = true)]
    out_step: f64,
    /// Output CSV file.
    #[arg(long)]
    out: PathBuf,
}

/// The help of `--controller`, from the registry.
fn controller_help() -> String {
    use geokeep_experiments::config::ControllerKind;
    let kinds: Vec<String> = ControllerKind::ALL
        .iter()
        .map(|k| format!("{} ({})", k.as_str(), k.help()))
        .collect();
    format!(
        "Controller, overriding controller.kind: {}",
        kinds.join("; ")
    )
}

/// The help of `--quantizer`, from the registry.
fn quantizer_help() -> String {
    use geokeep_quantizers::QuantizerKind;
    let kinds: Vec<String> = QuantizerKind::ALL
        .iter()
        .map(|k| format!("{} ({})", k.as_str(), k.help()))
        .collect();
    format!("Quantizer, overriding quantizer.kind: {}", kinds.join("; "))
}

/// Exit status of a finished run whose warnings were asked to fail it (`--fail-on-warning`).
const EXIT_WARNINGS: u8 = 3;

/// A command that finished but must exit non-zero with this status (already reported).
#[derive(Debug)]
struct Finished(u8);

impl std::fmt::Display for Finished {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "exit status {}", self.0)
    }
}

impl std::error::Error for Finished {}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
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

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Config {
            action: ConfigAction::Show(src),
        } => {
            print!("{}", src.load()?.to_toml());
            Ok(())
        }
        Command::Propagate(args) => propagate(args),
        Command::Model {
            action: ModelAction::Export { source, out },
        } => {
            let cfg = source.load()?;
            let sc = Scenario::new(&cfg, 2.0 * DAY_S);
            let v = geokeep_experiments::export::try_model_export(
                &sc,
                &cfg.controller.weights,
                cfg.controller.dt_s,
            )?;
            geokeep_experiments::atomic::write(&out, |w| {
                serde_json::to_writer(&mut *w, &v)?;
                writeln!(w)?;
                Ok(())
            })?;
            eprintln!("wrote {}", out.display());
            Ok(())
        }
        Command::QpSample(args) => qp_sample(args),
        Command::Run(args) => run_one(args),
        Command::Reproduce(args) => reproduce(args),
        Command::Report { dir } => {
            let path = regenerate_report(&dir)?;
            eprintln!("wrote {}", path.display());
            Ok(())
        }
        Command::Grid { action } => match action {
            GridAction::Run(args) => grid_run(args),
            GridAction::Merge { dir } => grid_merge(&dir),
            GridAction::Status { dir } => grid_status(&dir),
        },
        Command::Ephemeris { epoch } => {
            let e = parse_utc(&epoch).map_err(|e| anyhow::anyhow!("--epoch: {e}"))?;
            let (sun, moon) = sun_moon_j2000(&e);
            let v = serde_json::json!({
                "epoch_utc": format_utc(&e),
                "frame": "J2000",
                "sun_m": [sun.x, sun.y, sun.z],
                "moon_m": [moon.x, moon.y, moon.z],
            });
            println!("{}", serde_json::to_string(&v)?);
            Ok(())
        }
    }
}

/// Rewrites the report of a `reproduce` or `run` directory from its files.
fn regenerate_report(dir: &Path) -> Result<PathBuf> {
    use geokeep_experiments::report::{write_run_report, ReportError};
    if geokeep_experiments::grid::Manifest::path(dir).exists() {
        Ok(geokeep_experiments::grid::merge(dir)?.report)
    } else if dir.join("reproduce.json").exists() {
        Ok(geokeep_experiments::reproduce::write_reproduction_report(
            dir,
        )?)
    } else if dir.join("summary.json").exists() {
        Ok(write_run_report(dir)?)
    } else {
        Err(ReportError::NotAResultDirectory(dir.to_path_buf()).into())
    }
}

fn require_positive_arg(name: &str, v: f64) -> Result<()> {
    if !v.is_finite() || v <= 0.0 {
        bail!("{name} = {v}: must be a finite number > 0");
    }
    Ok(())
}

fn propagate(args: PropagateArgs) -> Result<()> {
    let mut cfg = args.source.load_unchecked()?;
    if let Some(epoch) = &args.epoch {
        cfg.scenario.epoch_utc = epoch.clone();
    }
    let cfg = cfg.check().context("--epoch")?;
    require_positive_arg("--days", args.days)?;
    require_positive_arg("--out-step", args.out_step)?;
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

impl ProtocolArgs {
    /// The protocol, with the scored span defaulted as the help text says.
    fn protocol(self) -> Result<geokeep_experiments::simulate::Protocol> {
        use geokeep_experiments::simulate::Protocol;
        require_positive_arg("--days", self.days)?;
        let Some(scored_days) = self.scored_days else {
            return Ok(Protocol::scored_by_default(self.days));
        };
        require_positive_arg("--scored-days", scored_days)?;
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

/// Prints a run's warnings on stderr.
fn print_warnings(who: &str, warnings: &[String]) {
    for w in warnings {
        eprintln!("warning: {who}: {w}");
    }
}

fn reproduce(args: ReproduceArgs) -> Result<()> {
    use geokeep_experiments::reproduce::{paper_cases, reproduce, select_cases};
    let base = args.source.load()?.into_inner();
    let protocol = args.protocol.protocol()?;
    let cases = select_cases(paper_cases(&base), &args.cases)?;
    if args.jobs == Some(0) {
        bail!("--jobs = 0: must be at least 1");
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.jobs.unwrap_or(0))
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
    for o in &rep.cases {
        match (&o.summary, &o.error) {
            (Some(s), _) => eprintln!(
                "{:>18}: {:7.2} m/s/yr; outside station {:.3} %, attitude {:.3} %; {:.1} s",
                o.name,
                s.metrics.delta_v_m_s.total_per_year,
                100.0 * s.metrics.station_keeping.time_outside_fraction,
                100.0 * s.metrics.attitude.time_outside_fraction,
                o.wall_time_s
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
    eprintln!("wrote {} ({:.1} s)", rep.report.display(), rep.wall_time_s);
    if rep.cases.iter().any(|o| o.error.is_some()) {
        bail!("some cases failed; see {}", rep.report.display());
    }
    if warned && args.fail_on_warning {
        return Err(Finished(EXIT_WARNINGS).into());
    }
    Ok(())
}

fn grid_run(args: GridRunArgs) -> Result<()> {
    use geokeep_experiments::grid::{run::default_jobs, run_grid, Grid, GridEvent, Shard};
    use std::sync::atomic::{AtomicUsize, Ordering};
    let env = |name: &str| std::env::var(name).ok();
    let shard = match &args.shard {
        Some(s) => Shard::parse(s, env)?,
        None => Shard::All,
    };
    if args.jobs == Some(0) {
        bail!("--jobs = 0: must be at least 1");
    }
    let grid = Grid::load(&args.spec)?;
    let jobs = args.jobs.unwrap_or_else(|| default_jobs(env));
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
                Ok(s) => {
                    let m = &s.metrics;
                    format!(
                        "Δv {:.2} m/s/yr, outside station {:.3} %, attitude {:.3} %; {}",
                        m.delta_v_m_s.total_per_year,
                        100.0 * m.station_keeping.time_outside_fraction,
                        100.0 * m.attitude.time_outside_fraction,
                        if outcome.skipped {
                            "finished earlier".to_string()
                        } else {
                            format!("{:.1} s", outcome.wall_time_s)
                        }
                    )
                }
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
            print_leftovers(&merged.status);
            eprintln!(
                "wrote {} and {}",
                merged.csv.display(),
                merged.report.display()
            );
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
    let status = &merged.status;
    print_leftovers(status);
    eprintln!(
        "wrote {} and {}",
        merged.csv.display(),
        merged.report.display()
    );
    let failed = status.failed();
    if failed > 0 {
        let ids = status.ids(|s| matches!(s, geokeep_experiments::grid::CellState::Failed(_)));
        bail!(
            "{failed} of {} cells failed: {}",
            status.states.len(),
            ids.join(", ")
        );
    }
    Ok(())
}

fn print_leftovers(status: &geokeep_experiments::grid::GridStatus) {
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
    use geokeep_experiments::grid::CellState;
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

fn run_one(args: RunArgs) -> Result<()> {
    let mut cfg = args.source.load_unchecked()?;
    if let Some(c) = &args.controller {
        cfg.controller.kind = geokeep_experiments::config::ControllerKind::parse(c)?;
    }
    if let Some(q) = &args.quantizer {
        cfg.quantizer.kind = geokeep_quantizers::QuantizerKind::parse(q)?;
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
    geokeep_experiments::report::write_run_report(&args.out)?;
    let m = &summary.metrics;
    eprintln!(
        "{} + {}: Δv {:.2} m/s over {} days ({:.2} m/s/yr); outside the station window {:.2} %, \
         attitude window {:.2} %; max wheel speed {:.2} rad/s; {:.1} s",
        summary.controller,
        summary.quantizer,
        m.delta_v_m_s.total,
        // Two decimals: a default short run scores a fraction such as 25.764705… days.
        (summary.days_scored * 100.0).round() / 100.0,
        m.delta_v_m_s.total_per_year,
        100.0 * m.station_keeping.time_outside_fraction,
        100.0 * m.attitude.time_outside_fraction,
        m.wheels.max_abs_speed_rad_s,
        summary.wall_time_s
    );
    print_warnings(
        &format!("{} + {}", summary.controller, summary.quantizer),
        &summary.warnings,
    );
    eprintln!("wrote {}", args.out.display());
    if args.fail_on_warning && !summary.warnings.is_empty() {
        return Err(Finished(EXIT_WARNINGS).into());
    }
    Ok(())
}

fn qp_sample(args: QpSampleArgs) -> Result<()> {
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

fn progress_bar(len: u64, msg: &'static str) -> ProgressBar {
    let pb = ProgressBar::new(len);
    pb.set_style(
        ProgressStyle::with_template("{msg:>10} [{bar:40}] {percent:>3}% eta {eta}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    pb.set_message(msg);
    pb
}
