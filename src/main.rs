//! `geokeep` — thrust scheduling of GEO satellites with on-off electric thrusters.

use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand};
use geokeep_experiments::config::Config;
use geokeep_experiments::propagate::propagate_csv;
use geokeep_experiments::scenario::Scenario;
use geokeep_model::constants::DAY_S;
use geokeep_model::ephemeris::sun_moon_j2000;
use geokeep_model::time::{format_utc, parse_utc};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::{BufWriter, Write};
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
    /// Controller: qp-mpc or lqr (overrides controller.kind).
    #[arg(long)]
    controller: Option<String>,
    /// Quantizer: continuous, pwm, sigma-delta or milp-exact (overrides quantizer.kind).
    #[arg(long)]
    quantizer: Option<String>,
    /// Simulated days (the paper: 425).
    #[arg(long, default_value_t = 425.0, allow_negative_numbers = true)]
    days: f64,
    /// Days scored at the end of the run (the paper: 365).
    #[arg(long, default_value_t = 365.0, allow_negative_numbers = true)]
    scored_days: f64,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
}

#[derive(Args, Debug)]
struct ReproduceArgs {
    #[command(flatten)]
    source: ConfigSource,
    /// Simulated days (the paper: 425).
    #[arg(long, default_value_t = 425.0, allow_negative_numbers = true)]
    days: f64,
    /// Days scored at the end of the run (the paper: 365).
    #[arg(long, default_value_t = 365.0, allow_negative_numbers = true)]
    scored_days: f64,
    /// Comma-separated subset of the cases (default: all of continuous, continuous-si,
    /// no-torque-penalty, pwm, sk-only, sigma-delta, milp-exact).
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
    /// Output directory (qp_0000.json, qp_0001.json, …).
    #[arg(long)]
    out: PathBuf,
}

#[derive(Args, Debug, Clone)]
struct ConfigSource {
    /// Built-in scenario: paper or realistic.
    #[arg(long, conflicts_with = "config")]
    scenario: Option<String>,
    /// A TOML file on top of the scenario it names (`[scenario] name = ...`, default paper).
    #[arg(long)]
    config: Option<PathBuf>,
}

impl ConfigSource {
    fn load(&self) -> Result<Config> {
        let cfg = match (&self.scenario, &self.config) {
            (_, Some(path)) => Config::from_file(path)?,
            (Some(name), None) => Config::builtin(name)?,
            (None, None) => Config::builtin("paper")?,
        };
        cfg.validate()?;
        Ok(cfg)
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

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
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
            write_atomically(&out, |w| {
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

fn require_positive_arg(name: &str, v: f64) -> Result<()> {
    if !v.is_finite() || v <= 0.0 {
        bail!("{name} = {v}: must be a finite number > 0");
    }
    Ok(())
}

fn propagate(args: PropagateArgs) -> Result<()> {
    let mut cfg = args.source.load()?;
    if let Some(epoch) = &args.epoch {
        cfg.scenario.epoch_utc = epoch.clone();
        cfg.validate().context("--epoch")?;
    }
    require_positive_arg("--days", args.days)?;
    require_positive_arg("--out-step", args.out_step)?;
    let sc = Scenario::new(&cfg, args.days * DAY_S);
    let pb = progress_bar(1000, "propagate");
    write_atomically(&args.out, |w| {
        propagate_csv(&sc, args.days, args.out_step, w, |f| {
            pb.set_position((f * 1000.0) as u64)
        })?;
        Ok(())
    })?;
    pb.finish_and_clear();
    eprintln!("wrote {}", args.out.display());
    Ok(())
}

fn protocol_args(days: f64, scored_days: f64) -> Result<geokeep_experiments::simulate::Protocol> {
    require_positive_arg("--days", days)?;
    require_positive_arg("--scored-days", scored_days)?;
    if scored_days > days {
        bail!("--scored-days = {scored_days}: must not exceed --days = {days}");
    }
    Ok(geokeep_experiments::simulate::Protocol { days, scored_days })
}

fn reproduce(args: ReproduceArgs) -> Result<()> {
    use geokeep_experiments::reproduce::{paper_cases, reproduce, select_cases};
    let base = args.source.load()?;
    let protocol = protocol_args(args.days, args.scored_days)?;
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
    eprintln!("wrote {} ({:.1} s)", rep.report.display(), rep.wall_time_s);
    if rep.cases.iter().any(|o| o.error.is_some()) {
        bail!("some cases failed; see {}", rep.report.display());
    }
    Ok(())
}

fn run_one(args: RunArgs) -> Result<()> {
    let mut cfg = args.source.load()?;
    if let Some(c) = &args.controller {
        cfg.controller.kind = geokeep_experiments::config::ControllerKind::parse(c)?;
    }
    if let Some(q) = &args.quantizer {
        cfg.quantizer.kind = geokeep_quantizers::QuantizerKind::parse(q)?;
    }
    cfg.validate()?;
    let protocol = protocol_args(args.days, args.scored_days)?;
    let pb = progress_bar(1000, "run");
    let (summary, out) =
        geokeep_experiments::run::run(&cfg, protocol, |f| pb.set_position((f * 1000.0) as u64))?;
    pb.finish_and_clear();
    geokeep_experiments::run::write_outputs(&args.out, &cfg, &summary, &out)?;
    let m = &summary.metrics;
    eprintln!(
        "{} + {}: Δv {:.2} m/s over {} days ({:.2} m/s/yr); outside the station window {:.2} %, \
         attitude window {:.2} %; max wheel speed {:.2} rad/s; {:.1} s",
        summary.controller,
        summary.quantizer,
        m.delta_v_m_s.total,
        summary.days_scored,
        m.delta_v_m_s.total_per_year,
        100.0 * m.station_keeping.time_outside_fraction,
        100.0 * m.attitude.time_outside_fraction,
        m.wheels.max_abs_speed_rad_s,
        summary.wall_time_s
    );
    eprintln!("wrote {}", args.out.display());
    Ok(())
}

fn qp_sample(args: QpSampleArgs) -> Result<()> {
    let cfg = args.source.load()?;
    if args.count == 0 {
        bail!("--count = 0: must be at least 1");
    }
    if cfg.controller.qp_mpc.magnitude_cone {
        bail!("controller.qp_mpc.magnitude_cone = true: qp-sample writes QPs without cones");
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let pb = progress_bar(args.count as u64, "qp-sample");
    geokeep_experiments::qp_sample::sample_qps(&cfg, args.count, |k, qp| {
        let path = args.out.join(format!("qp_{k:04}.json"));
        write_atomically(&path, |w| {
            serde_json::to_writer(&mut *w, &qp)?;
            writeln!(w)?;
            Ok(())
        })
        .map_err(std::io::Error::other)?;
        pb.inc(1);
        Ok(())
    })?;
    pb.finish_and_clear();
    eprintln!("wrote {} QPs to {}", args.count, args.out.display());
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

/// Writes `path` atomically (temporary file + rename, [`geokeep_experiments::atomic`]), creating
/// its directory; a failed or interrupted run leaves no partial file.
fn write_atomically(
    path: &Path,
    body: impl FnOnce(&mut BufWriter<std::fs::File>) -> Result<()>,
) -> Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    if path.file_name().is_none() {
        bail!("{}: not a file path", path.display());
    }
    geokeep_experiments::atomic::write_with(path, body)
        .with_context(|| format!("writing {}", path.display()))
}
