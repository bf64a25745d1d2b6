//! `geokeep reproduce`: the paper's cases run in parallel (rayon), each in `DIR/<case>/`, and
//! `DIR/reproduce.json` (the report, with the figures of the paper's Fig. 2–5 and a
//! paper-vs-geokeep table, is `geokeep_report::reproduction`'s).
//!
//! The cases, all on the same scenario and protocol (425 days, the last 365 scored):
//!
//! | case | what changes from the base configuration |
//! |---|---|
//! | `continuous` | ideal throttle (the paper's §III), `Q_r` per km² |
//! | `continuous-si` | the literal SI reading: every weight per m² (`position_unit = "m"`) |
//! | `no-torque-penalty` | `R_torque = 0` |
//! | `pwm` | sequential PWM, N_p = 5 (§IV) |
//! | `sk-only` | station keeping alone: gimbals fixed at γ̄, no attitude or momentum terms |
//! | `sigma-delta` | impulse-domain error feedback |
//! | `milp-exact` | per-period slot assignment by an exact MILP (branch and bound) |
//! | `milp-mpc` | the MILP MPC (one thruster at a time planned by the controller, `bnb`), sequential PWM |
//!
//! **Why `Q_r` per km for the paper's cases.** The paper does not give the units behind Q. On
//! the linear model, km reproduces the paper's 84.3 m/s/yr (84.2); SI (m) holds the station
//! within 2 % of its window at 4.4× the Δv (4.9× over a year on the truth) and drives the
//! attitude to its bound. km is the default configuration; `continuous-si` reports the
//! literal SI reading beside the paper.
//!
//! **`sk-only`.** The paper quotes ≈ 55 m/s/yr out of plane for station keeping alone. Here
//! that is the MPC with every gimbal fixed at its nominal angle γ̄ (the thrust line through
//! the centre of mass: no thrust torque), the attitude, rate and wheel weights at zero,
//! `R_torque = 0` and no attitude bounds: it spends Δv on the orbit only. Nothing unloads the
//! wheels, which integrate the SRP torque; the figure compared is the out-of-plane Δv
//! (`hill_net[2]`). Left free, the gimbals would be used for torque-blind station keeping
//! and the wheels would run away (≈ 7·10⁴ rad/s in a year).

use crate::atomic::write;
use crate::cases::{PaperFigure, PaperMetric, ReportCase};
use crate::config::Config;
use crate::run::{run, write_outputs, RunError, Summary};
use geokeep_controllers::weights::LengthUnit;
use geokeep_model::error::FileError;
use geokeep_quantizers::QuantizerKind;
use geokeep_sim::Protocol;
use geokeep_sim::RunOutput;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;
use thiserror::Error;

/// Why `reproduce` failed as a whole (a failed case is recorded, not an error).
#[derive(Debug, Error)]
pub enum ReproduceError {
    /// Bad configuration or an unknown case name.
    #[error(transparent)]
    Config(#[from] geokeep_model::error::ConfigError),
    /// Writing an output failed.
    #[error(transparent)]
    Run(#[from] RunError),
    /// `reproduce.json` could not be read.
    #[error(transparent)]
    File(#[from] FileError),
    /// `reproduce.json` is malformed.
    #[error("{}: {message}", .path.display())]
    Manifest {
        /// The file.
        path: PathBuf,
        /// The parser's message.
        message: String,
    },
}

/// One case: a name (its directory), a description and the configuration it runs.
#[derive(Debug, Clone)]
pub struct Case {
    /// Directory name.
    pub name: &'static str,
    /// One line for the report.
    pub description: &'static str,
    /// The resolved configuration.
    pub config: Config,
    /// What the paper reports for it.
    pub paper: Option<PaperFigure>,
}

/// The names of [`paper_cases`], in order.
pub const CASE_NAMES: [&str; 8] = [
    "continuous",
    "continuous-si",
    "no-torque-penalty",
    "pwm",
    "sk-only",
    "sigma-delta",
    "milp-exact",
    "milp-mpc",
];

fn dv(label: &str, value: f64, metric: PaperMetric, band: Option<f64>) -> Option<PaperFigure> {
    Some(PaperFigure {
        label: label.into(),
        metric,
        value_m_s_per_year: value,
        band_fraction: band,
    })
}

/// The paper's cases on top of `base` (see the module docs).
pub fn paper_cases(base: &Config) -> Vec<Case> {
    let paper_unit = |mut c: Config| {
        c.controller.weights.position_unit = LengthUnit::Kilometre;
        c
    };
    let with_quantizer = |mut c: Config, q: QuantizerKind| {
        c.quantizer.kind = q;
        c
    };
    let km = paper_unit(base.clone());
    let total = PaperMetric::TotalDeltaV;
    // The epoch is unknown: the lunar cycle alone moves the north-south cost by ±12 %.
    let band = Some(0.20);
    let mut no_torque = with_quantizer(km.clone(), QuantizerKind::Continuous);
    no_torque.controller.weights.torque_penalty = false;
    let mut pwm = with_quantizer(km.clone(), QuantizerKind::Pwm);
    pwm.quantizer.pwm.pulses_per_period = 5;
    let mut sk = with_quantizer(km.clone(), QuantizerKind::Continuous);
    {
        let w = &mut sk.controller.weights;
        w.q_theta = [0.0; 3];
        w.q_omega = [0.0; 3];
        w.q_wheel = [0.0; 3];
        w.torque_penalty = false;
        sk.controller.attitude_bounds = false;
        // Every thruster at its nominal gimbal angle: the thrust line passes through the
        // centre of mass, so station keeping puts no torque on the spacecraft. (One range
        // serves all four thrusters; their γ̄ are equal in the symmetric layout.)
        let g = geokeep_model::spacecraft::Geometry::new(&sk.spacecraft).gamma_nominal[0];
        sk.controller.qp_mpc.gimbal_limits_deg = Some([g.to_degrees(); 2]);
    }
    let mut milp = with_quantizer(km.clone(), QuantizerKind::Pwm);
    milp.quantizer.pwm.pulses_per_period = 5;
    milp.controller.kind = geokeep_controllers::registry::ControllerKind::MilpMpc;
    milp.controller.milp_mpc.backend = geokeep_controllers::milp_mpc::MilpBackend::Bnb;
    let mut si = with_quantizer(base.clone(), QuantizerKind::Continuous);
    si.controller.weights.position_unit = LengthUnit::Metre;
    vec![
        Case {
            name: "continuous",
            description: "QP MPC, ideal throttle (paper §III), Q_r per km²",
            config: with_quantizer(km.clone(), QuantizerKind::Continuous),
            paper: dv("annual Δv", 84.3, total, band),
        },
        Case {
            name: "continuous-si",
            description: "the literal SI reading: QP MPC, ideal throttle, every weight per m² \
                          (position_unit = \"m\")",
            config: si,
            paper: dv("annual Δv", 84.3, total, band),
        },
        Case {
            name: "no-torque-penalty",
            description: "QP MPC, ideal throttle, R_torque = 0",
            config: no_torque,
            paper: dv("annual Δv", 87.35, total, band),
        },
        Case {
            name: "pwm",
            description: "QP MPC, sequential PWM with N_p = 5 (paper §IV)",
            config: pwm,
            paper: dv("annual Δv", 79.82, total, band),
        },
        Case {
            name: "sk-only",
            description: "station keeping alone: gimbals fixed at γ̄, no attitude or momentum terms",
            config: sk,
            paper: dv("out-of-plane Δv", 55.0, PaperMetric::OutOfPlaneDeltaV, band),
        },
        Case {
            name: "sigma-delta",
            description: "QP MPC, sigma-delta (impulse error feedback, one thruster at a time)",
            config: with_quantizer(km.clone(), QuantizerKind::SigmaDelta),
            paper: None,
        },
        Case {
            name: "milp-exact",
            description: "QP MPC, MILP slot assignment per period (exact branch and bound)",
            config: with_quantizer(km, QuantizerKind::MilpExact),
            paper: None,
        },
        Case {
            name: "milp-mpc",
            description: "MILP MPC (one thruster at a time in the plan, branch and bound), \
                          sequential PWM with N_p = 5",
            config: milp,
            paper: None,
        },
    ]
}

/// Selects cases by name, in the canonical order; an unknown name is a configuration error.
pub fn select_cases(all: Vec<Case>, names: &[String]) -> Result<Vec<Case>, ReproduceError> {
    if names.is_empty() {
        return Ok(all);
    }
    for n in names {
        if !all.iter().any(|c| c.name == n.as_str()) {
            return Err(geokeep_model::error::ConfigError::invalid(
                "--cases",
                n,
                format!("is not a case; the cases are {}", CASE_NAMES.join(", ")),
            )
            .into());
        }
    }
    Ok(all
        .into_iter()
        .filter(|c| names.iter().any(|n| n == c.name))
        .collect())
}

/// What became of one case.
#[derive(Debug, Clone, Serialize)]
pub struct CaseOutcome {
    /// Case name.
    pub name: String,
    /// The summary, when the run finished.
    #[serde(skip)]
    pub summary: Option<Summary>,
    /// Why it failed, when it did.
    pub error: Option<String>,
    /// Wall time of the case (s).
    pub wall_time_s: f64,
}

/// A finished case's summary and output, in memory.
pub type CaseOutput = (Summary, RunOutput);

/// Everything `reproduce` did.
#[derive(Debug, Clone)]
pub struct Reproduction {
    /// One outcome per case, in the order given.
    pub cases: Vec<CaseOutcome>,
    /// Wall time of the whole reproduction (s).
    pub wall_time_s: f64,
    /// What `DIR/reproduce.json` holds.
    pub manifest: Manifest,
    /// Each case's summary and output in memory (`None` for a failed case), for the report.
    pub outputs: Vec<Option<CaseOutput>>,
    /// Each case's configuration, in the same order.
    pub configs: Vec<Config>,
}

/// `DIR/reproduce.json`: what a reproduction ran, so that its report can be written again
/// from the directory alone (`geokeep report DIR`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// [`crate::summary::SCHEMA_VERSION`] of the writer.
    pub schema_version: u32,
    /// Simulated days of every case.
    pub days: f64,
    /// Scored days of every case.
    pub scored_days: f64,
    /// Wall time of the whole reproduction (s).
    pub wall_time_s: f64,
    /// The cases, in order, with their paper figures and failures.
    pub cases: Vec<ReportCase>,
}

/// A case's expected cost relative to the others (all run the same protocol), for the order
/// in which they start: 3 for the MILP MPC (a branch and bound per period), 1 for the rest.
fn relative_cost(config: &Config) -> u32 {
    match config.controller.kind {
        geokeep_controllers::registry::ControllerKind::MilpMpc => 3,
        _ => 1,
    }
}

/// Runs `cases` in parallel on the current rayon pool, writes each into `dir/<case>/`, then
/// `dir/reproduce.json`, and returns the outputs for the report (`geokeep_report::reproduction`). `progress(case index, fraction)` is called from the
/// worker threads.
pub fn reproduce(
    dir: &Path,
    cases: &[Case],
    protocol: Protocol,
    progress: &(dyn Fn(usize, f64) + Sync),
) -> Result<Reproduction, ReproduceError> {
    let configs: Vec<crate::config::CheckedConfig> = cases
        .iter()
        .map(|c| c.config.clone().check())
        .collect::<Result<_, _>>()?;
    std::fs::create_dir_all(dir).map_err(|source| {
        RunError::from(crate::atomic::WriteError {
            path: dir.to_path_buf(),
            source,
        })
    })?;
    let start = Instant::now();
    // Longest first, each case to the next free worker (a greedy schedule): the MILP MPC's year
    // costs about three times another case's, and started last it would be the whole tail.
    let mut order: Vec<usize> = (0..cases.len()).collect();
    order.sort_by_key(|&i| std::cmp::Reverse(relative_cost(&cases[i].config)));
    let mut outcomes: Vec<(usize, CaseOutcome, Option<CaseOutput>)> = order
        .into_iter()
        .par_bridge()
        .map(|i| {
            let c = &cases[i];
            let t0 = Instant::now();
            let result = run(&configs[i], protocol, |f| progress(i, f)).and_then(|(s, out)| {
                write_outputs(&dir.join(c.name), &c.config, &s, &out)?;
                Ok((s, out))
            });
            let (output, error) = match result {
                Ok(o) => (Some(o), None),
                Err(e) => (None, Some(e.to_string())),
            };
            let outcome = CaseOutcome {
                name: c.name.into(),
                summary: output.as_ref().map(|o| o.0.clone()),
                error,
                wall_time_s: t0.elapsed().as_secs_f64(),
            };
            (i, outcome, output)
        })
        .collect();
    outcomes.sort_by_key(|(i, _, _)| *i);
    let (outcomes, outputs): (Vec<CaseOutcome>, Vec<_>) =
        outcomes.into_iter().map(|(_, o, out)| (o, out)).unzip();
    let manifest = Manifest {
        schema_version: crate::summary::SCHEMA_VERSION,
        days: protocol.days,
        scored_days: protocol.scored_days,
        wall_time_s: start.elapsed().as_secs_f64(),
        cases: cases
            .iter()
            .zip(&outcomes)
            .map(|(c, o)| ReportCase {
                name: c.name.into(),
                description: c.description.into(),
                paper: c.paper.clone(),
                failed: o.error.clone(),
                path: None,
            })
            .collect(),
    };
    write(&dir.join("reproduce.json"), |w| {
        serde_json::to_writer_pretty(&mut *w, &manifest)?;
        writeln!(w)
    })
    .map_err(RunError::from)?;
    Ok(Reproduction {
        cases: outcomes,
        wall_time_s: manifest.wall_time_s,
        manifest,
        outputs,
        configs: cases.iter().map(|c| c.config.clone()).collect(),
    })
}

impl Manifest {
    /// Reads `dir/reproduce.json`.
    pub fn read(dir: &Path) -> Result<Self, ReproduceError> {
        let path = dir.join("reproduce.json");
        let text = std::fs::read_to_string(&path).map_err(|source| FileError {
            path: path.clone(),
            source,
        })?;
        serde_json::from_str(&text).map_err(|e| ReproduceError::Manifest {
            path,
            message: e.to_string(),
        })
    }
}
