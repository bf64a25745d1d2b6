//! `geokeep run`: one closed-loop run and its outputs (DESIGN §8).
//!
//! A run directory holds `config.toml` (the resolved configuration, its hash in the first line),
//! `timeseries.csv` (one row per control period), `firings.csv` (every on-interval) and
//! `summary.json`. Every file is written to a temporary name and renamed into place, and
//! `summary.json` last: a run is done exactly when its summary exists.

use crate::config::{Config, ControllerKind};
use crate::scenario::Scenario;
use crate::simulate::{simulate, Protocol, RunOutput, SimulationError};
use geokeep_controllers::controller::{Controller, ControllerError};
use geokeep_controllers::lqr::LqrController;
use geokeep_controllers::qp_mpc::QpMpc;
use geokeep_model::constants::DAY_S;
use geokeep_model::ephemeris::SunMoonTable;
use geokeep_model::linear::LinearModel;
use sha2::{Digest, Sha256};
use std::io::Write;
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;
use thiserror::Error;

/// Why a run failed.
#[derive(Debug, Error)]
pub enum RunError {
    /// Bad configuration.
    #[error(transparent)]
    Config(#[from] geokeep_model::error::ConfigError),
    /// The controller could not be built.
    #[error(transparent)]
    Controller(#[from] ControllerError),
    /// The quantizer could not be built.
    #[error(transparent)]
    Quantizer(#[from] geokeep_quantizers::QuantizerError),
    /// The simulation stopped.
    #[error(transparent)]
    Simulation(#[from] SimulationError),
    /// Writing the outputs failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
}

pub use crate::summary::Summary;

/// SHA-256 (hex) of a configuration's resolved TOML.
pub fn config_hash(cfg: &Config) -> String {
    let digest = Sha256::digest(cfg.to_toml().as_bytes());
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

/// Builds the configured controller of `sc` on `linear` for a run of `span_s` seconds (the
/// span sets the perturbation peak behind the inter-sample bounds).
pub fn build_controller(
    sc: &Scenario,
    linear: &Arc<LinearModel>,
    span_s: f64,
) -> Result<Box<dyn Controller + Send>, RunError> {
    let c = &sc.config.controller;
    Ok(match c.kind {
        ControllerKind::QpMpc => Box::new(QpMpc::new(
            linear.clone(),
            &c.weights,
            sc.state_bounds(linear, span_s),
            &c.qp_mpc,
        )?),
        ControllerKind::Lqr => Box::new(LqrController::new(linear.clone(), &c.weights)?),
    })
}

/// The span a run of `cfg` for `protocol` covers (s): the simulated days and the forecast of
/// the last period's horizon.
pub fn span_s(cfg: &Config, protocol: Protocol) -> f64 {
    let horizon = cfg.controller.qp_mpc.horizon as f64;
    protocol.days * DAY_S + (horizon + 2.0) * cfg.controller.dt_s
}

/// Runs `cfg` for `protocol` and returns the summary and the raw output.
pub fn run(
    cfg: &Config,
    protocol: Protocol,
    progress: impl FnMut(f64),
) -> Result<(Summary, RunOutput), RunError> {
    run_with(cfg, protocol, None, progress)
}

/// [`run`] on a shared Sun/Moon table ([`Scenario::ephemeris`] of a configuration with the
/// same [`Scenario::ephemeris_key`]); a table that is absent or does not cover the run is
/// replaced by one of its own.
pub fn run_with(
    cfg: &Config,
    protocol: Protocol,
    ephemeris: Option<Arc<SunMoonTable>>,
    progress: impl FnMut(f64),
) -> Result<(Summary, RunOutput), RunError> {
    cfg.validate()?;
    let start = Instant::now();
    let span = span_s(cfg, protocol);
    let fits = |t: &SunMoonTable| {
        t.covers(span + DAY_S)
            && t.node_step_s() == cfg.integrator.ephemeris_node_s
            && geokeep_model::time::parse_utc(&cfg.scenario.epoch_utc).is_ok_and(|e| e == t.epoch())
    };
    let sc = match ephemeris {
        Some(table) if fits(&table) => Scenario::with_ephemeris(cfg, table),
        _ => Scenario::new(cfg, span),
    };
    let linear = Arc::new(LinearModel::new(&sc.truth, cfg.controller.dt_s)?);
    let controller = build_controller(&sc, &linear, span)?;
    let mut controller = crate::faults::wrap(controller, &cfg.faults);
    let mut quantizer = geokeep_quantizers::build(&cfg.quantizer, &sc.truth.geometry)?;
    let out = simulate(
        &sc,
        &linear,
        controller.as_mut(),
        quantizer.as_mut(),
        protocol,
        progress,
    )?;
    let metrics = out.metrics.summary();
    let warnings = crate::summary::warnings(
        &metrics,
        cfg.spacecraft.wheel_max_speed_rad_s,
        crate::summary::WarningThresholds::default(),
    );
    let summary = Summary {
        schema_version: crate::summary::SCHEMA_VERSION,
        controller: cfg.controller.kind.as_str().into(),
        quantizer: cfg.quantizer.kind.as_str().into(),
        scenario: cfg.scenario.name.clone(),
        epoch_utc: cfg.scenario.epoch_utc.clone(),
        config_hash: config_hash(cfg),
        days_simulated: protocol.days,
        days_scored: protocol.scored_days.min(protocol.days),
        metrics,
        warnings,
        wall_time_s: start.elapsed().as_secs_f64(),
    };
    Ok((summary, out))
}

/// Writes `body` to `path` atomically ([`crate::atomic::write_with`]).
pub fn write_atomic(
    path: &Path,
    body: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> std::io::Result<()>,
) -> Result<(), RunError> {
    crate::atomic::write_with(path, body).map_err(|source| RunError::Io {
        path: path.display().to_string(),
        source,
    })
}

/// Writes a run's outputs into `dir` (created if needed); `summary.json` last.
pub fn write_outputs(
    dir: &Path,
    cfg: &Config,
    summary: &Summary,
    out: &RunOutput,
) -> Result<(), RunError> {
    std::fs::create_dir_all(dir).map_err(|source| RunError::Io {
        path: dir.display().to_string(),
        source,
    })?;
    write_atomic(&dir.join("config.toml"), |w| {
        writeln!(w, "# config_hash = \"{}\"", summary.config_hash)?;
        w.write_all(cfg.to_toml().as_bytes())
    })?;
    write_atomic(&dir.join("timeseries.csv"), |w| {
        crate::timeseries::write(w, &out.periods)
    })?;
    write_atomic(&dir.join("firings.csv"), |w| {
        writeln!(w, "thruster,t_on_s,t_off_s,gamma_deg,thrust_N")?;
        for f in &out.firings {
            writeln!(
                w,
                "{},{},{},{:.9e},{}",
                f.thruster + 1,
                f.t_on,
                f.t_off,
                f.gamma.to_degrees(),
                f.thrust
            )?;
        }
        Ok(())
    })?;
    write_atomic(&dir.join("summary.json"), |w| {
        serde_json::to_writer_pretty(&mut *w, summary)?;
        writeln!(w)
    })
}
