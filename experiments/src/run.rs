//! `geokeep run`: one closed-loop run and its outputs (docs/architecture.md §8).
//!
//! A run directory holds `config.toml` (the resolved configuration, its hash in the first line),
//! `timeseries.csv` (one row per control period), `firings.csv` (every on-interval) and
//! `summary.json`. Every file is written to a temporary name and renamed into place, and
//! `summary.json` last: a run is done exactly when its summary exists.

use crate::atomic::write;
use crate::config::{CheckedConfig, Config};
use crate::scenario::Scenario;
use geokeep_controllers::controller::{Controller, ControllerError};
use geokeep_controllers::mpc::StateBounds;
use geokeep_controllers::registry::BuildContext;
use geokeep_model::constants::DAY_S;
use geokeep_model::ephemeris::SunMoonTable;
use geokeep_model::linear::LinearModel;
use geokeep_model::spacecraft::Geometry;
use geokeep_quantizers::{Quantizer, QuantizerError};
use geokeep_sim::navigation::Navigation;
use geokeep_sim::{Clock, ClosedLoop, Protocol, Role, RunOutput, SimulationError};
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
    /// A supplied controller needs a longer forecast than the configured one.
    #[error(
        "the {controller} controller needs a forecast of {needed} steps, the configuration's \
         controller {configured}"
    )]
    Horizon {
        /// The controller's name.
        controller: String,
        /// Steps it needs.
        needed: usize,
        /// Steps of the configured controller.
        configured: usize,
    },
    /// Writing the outputs failed.
    #[error(transparent)]
    Write(#[from] crate::atomic::WriteError),
    /// A combination the run cannot make.
    #[error("{0}")]
    Unsupported(String),
}

pub use crate::summary::Summary;

/// SHA-256 (hex) of a configuration's resolved TOML.
pub fn config_hash(cfg: &Config) -> String {
    let digest = Sha256::digest(cfg.to_toml().as_bytes());
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

/// How the controller and the quantizer of a run are made. `Default` builds both from the
/// configuration (the registries); a caller can supply either, for example a quantizer
/// defined outside geokeep (`examples/custom_quantizer.rs`).
#[derive(Default)]
pub struct Parts<'a> {
    /// Builds the controller on the run's linear model, weights and state bounds.
    pub controller: Option<ControllerFactory<'a>>,
    /// Builds the quantizer for the run's thruster geometry.
    pub quantizer: Option<QuantizerFactory<'a>>,
    /// A Sun/Moon table to share ([`Scenario::ephemeris`] of a configuration with the same
    /// [`Scenario::ephemeris_key`]); one that does not cover the run is replaced by its own.
    pub ephemeris: Option<Arc<SunMoonTable>>,
    /// The satellite's firing slot in its fleet (`fleet.one_at_a_time`; [`crate::fleet`]).
    pub slot: Option<geokeep_sim::fleet::FiringSlot>,
    /// The separation (m) a coordinated fleet keeps: the controller is built with keep-out
    /// rows in units of it ([`geokeep_controllers::keep_out`]; `fleet.strategy =
    /// "coordinated"`).
    pub keep_out_m: Option<f64>,
}

/// Makes a run's controller ([`Parts::controller`]).
pub type ControllerFactory<'a> =
    Box<dyn FnOnce(&BuildContext<'_>) -> Result<Box<dyn Controller + Send>, ControllerError> + 'a>;

/// Makes a run's quantizer ([`Parts::quantizer`]).
pub type QuantizerFactory<'a> =
    Box<dyn FnOnce(&Geometry) -> Result<Box<dyn Quantizer>, QuantizerError> + 'a>;

/// The span a run of `cfg` for `protocol` covers (s): the simulated days and the forecast of
/// the last period's horizon (the configured controller's).
pub fn span_s(cfg: &Config, protocol: Protocol) -> f64 {
    let horizon = cfg.controller.horizon() as f64;
    // A plan uploaded near the end is flown beyond it on the ground's prediction.
    let plan = cfg.ground_planning().map_or(0.0, |g| g.plan_days * DAY_S);
    protocol.days * DAY_S + plan + (horizon + 2.0) * cfg.controller.dt_s
}

/// Runs `cfg` for `protocol` and returns the summary and the raw output.
pub fn run(
    cfg: &CheckedConfig,
    protocol: Protocol,
    progress: impl FnMut(f64),
) -> Result<(Summary, RunOutput), RunError> {
    run_with(cfg, protocol, Parts::default(), progress)
}

/// [`run`] with the controller or the quantizer supplied by the caller, or on a shared
/// Sun/Moon table ([`Parts`]).
pub fn run_with(
    cfg: &CheckedConfig,
    protocol: Protocol,
    parts: Parts<'_>,
    progress: impl FnMut(f64),
) -> Result<(Summary, RunOutput), RunError> {
    let start = Instant::now();
    if cfg.fleet.is_some() {
        return Err(RunError::Unsupported(
            "a [fleet] configuration runs as a fleet (geokeep_experiments::fleet::run_fleet, as              geokeep run does)"
                .into(),
        ));
    }
    if cfg.ground_planning().is_some() {
        let (grounded, scenario, names) = build_grounded(cfg, protocol, parts)?;
        let out = grounded.run(progress)?;
        let summary = summarize(cfg, protocol, &scenario, names, &out, start.elapsed());
        return Ok((summary, out));
    }
    let built = build_loop(cfg, protocol, parts)?;
    let names = built.names();
    let out = built.closed_loop.run(progress)?;
    let summary = summarize(cfg, protocol, &built.scenario, names, &out, start.elapsed());
    Ok((summary, out))
}

/// The scenario of `cfg` for `protocol`, on the shared Sun/Moon table when it fits.
fn scenario_of(
    cfg: &CheckedConfig,
    protocol: Protocol,
    ephemeris: Option<Arc<SunMoonTable>>,
) -> Scenario {
    let span = span_s(cfg, protocol);
    let fits = |t: &SunMoonTable| {
        t.covers(span + DAY_S)
            && t.node_step_s() == cfg.integrator.ephemeris_node_s
            && cfg.epoch() == t.epoch()
    };
    match ephemeris {
        Some(table) if fits(&table) => Scenario::with_ephemeris(cfg, table),
        _ => Scenario::new(cfg, span),
    }
}

/// Builds the loop of `cfg` flown from the ground (`[ground] planning = "ground"`): the
/// on-board loop executing the uploaded tables, and the ground planner making each plan with
/// a fresh controller and quantizer from the registries. Returns the loop, its scenario and
/// the planner's controller and quantizer names. A supplied controller or quantizer
/// ([`Parts`]) cannot plan on the ground (each plan needs a fresh one).
pub fn build_grounded(
    cfg: &CheckedConfig,
    protocol: Protocol,
    parts: Parts<'_>,
) -> Result<
    (
        geokeep_sim::ground::GroundedLoop<'static>,
        Scenario,
        (String, String),
    ),
    RunError,
> {
    if parts.controller.is_some() || parts.quantizer.is_some() {
        return Err(RunError::Unsupported(
            "ground.planning = \"ground\" builds each plan's controller and quantizer from the \
             configuration; a supplied one cannot be used"
                .into(),
        ));
    }
    let ground = cfg.ground_planning().expect("ground planning").clone();
    let sc = scenario_of(cfg, protocol, parts.ephemeris);
    let linear = Arc::new(sc.linear_model()?);
    let setup = sc.loop_setup(&linear, protocol);
    let bounds = sc.state_bounds(&linear, span_s(cfg, protocol));
    // Built once here, so that a bad controller or quantizer fails before the run starts.
    let controller = geokeep_controllers::registry::build(cfg.controller(), &linear, bounds)?;
    let quantizer = geokeep_quantizers::build(cfg.quantizer(), &sc.truth.geometry)?;
    let names = (controller.name().to_string(), quantizer.name().to_string());
    let (own, geometry) = (cfg.clone(), sc.truth.geometry.clone());
    let roles: geokeep_sim::ground::RoleFactory<'static> = Box::new(move || {
        let c = geokeep_controllers::registry::build(own.controller(), &linear, bounds)?;
        let q = geokeep_quantizers::build(own.quantizer(), &geometry)?;
        Ok((Role::Owned(c), Role::Owned(q)))
    });
    let grounded = geokeep_sim::ground::GroundedLoop::new(setup, ground, roles)?;
    Ok((grounded, sc, names))
}

/// A configuration's closed loop, ready to step, and the scenario it was built on.
pub struct BuiltLoop<'a> {
    /// The loop.
    pub closed_loop: ClosedLoop<'a>,
    /// The scenario of the configuration.
    pub scenario: Scenario,
}

impl BuiltLoop<'_> {
    /// The names of the loop's controller and quantizer, for [`summarize`].
    pub fn names(&self) -> (String, String) {
        let l = &self.closed_loop;
        (l.controller().name().into(), l.quantizer().name().into())
    }
}

/// Builds the closed loop of `cfg` for `protocol`: the scenario, the linear model, the
/// navigation, the state bounds (tightened by the estimator's σ), the controller (behind the
/// faults of `[faults]`) and the quantizer, each from the registries unless `parts` supplies
/// it. [`run_with`] steps it to the end; a caller can step several side by side.
pub fn build_loop<'a>(
    cfg: &CheckedConfig,
    protocol: Protocol,
    parts: Parts<'a>,
) -> Result<BuiltLoop<'a>, RunError> {
    // The forecast, and with it the ephemeris span, covers the configured controller's
    // horizon; a supplied controller must not ask for more.
    let horizon = cfg.controller.horizon();
    let span = span_s(cfg, protocol);
    let sc = scenario_of(cfg, protocol, parts.ephemeris);
    let linear = Arc::new(sc.linear_model()?);
    let mut setup = sc.loop_setup(&linear, protocol);
    setup.slot = parts.slot;
    let navigation = Navigation::new(&setup).map_err(SimulationError::from)?;
    let bounds = tightened_bounds(cfg, &sc, &linear, span, navigation.as_ref());
    let controller = match parts.controller {
        Some(make) => {
            let ctx = BuildContext {
                model: &linear,
                weights: cfg.controller().map(|c| &c.weights),
                bounds,
                keep_out_m: parts.keep_out_m,
            };
            make(&ctx)?
        }
        None => geokeep_controllers::registry::build_keeping_out(
            cfg.controller(),
            &linear,
            bounds,
            parts.keep_out_m,
        )?,
    };
    if controller.horizon() > horizon.max(1) {
        return Err(RunError::Horizon {
            controller: controller.name().to_string(),
            needed: controller.horizon(),
            configured: horizon,
        });
    }
    let controller = geokeep_sim::faults::wrap(controller, &cfg.faults);
    let quantizer = match parts.quantizer {
        Some(make) => make(&sc.truth.geometry)?,
        None => geokeep_quantizers::build(cfg.quantizer(), &sc.truth.geometry)?,
    };
    let closed_loop = ClosedLoop::with_navigation(
        setup,
        Role::Owned(controller),
        Role::Owned(quantizer),
        navigation,
    );
    Ok(BuiltLoop {
        closed_loop,
        scenario: sc,
    })
}

/// The MPC's state bounds for a run of `span` seconds, the station bounds less k σ of the
/// estimator's steady-state position uncertainty (`navigation.bound_margin_sigma`).
fn tightened_bounds(
    cfg: &CheckedConfig,
    sc: &Scenario,
    linear: &LinearModel,
    span: f64,
    navigation: Option<&Navigation>,
) -> StateBounds {
    let mut bounds = sc.state_bounds(linear, span);
    let k = cfg.navigation.bound_margin_sigma;
    if let Some(sigma) = navigation
        .and_then(|n| n.steady_position_sigma())
        .filter(|_| k > 0.0)
    {
        bounds.along_track_m =
            (bounds.along_track_m - k * sigma[1]).max(0.1 * bounds.along_track_m);
        bounds.cross_track_m =
            (bounds.cross_track_m - k * sigma[2]).max(0.1 * bounds.cross_track_m);
    }
    bounds
}

/// The summary of a finished run of `cfg` (`summary.json`): the metrics, the Δv split against
/// the free inclination drift of the scored span, the operations and navigation figures and the
/// health warnings. `names` are the controller's and the quantizer's.
pub fn summarize(
    cfg: &CheckedConfig,
    protocol: Protocol,
    sc: &Scenario,
    names: (String, String),
    out: &RunOutput,
    wall_time: std::time::Duration,
) -> Summary {
    let metrics = out.metrics.summary();
    let mut warnings = crate::summary::warnings(
        &metrics,
        &out.operations,
        &out.navigation,
        cfg.spacecraft.wheel_max_speed_rad_s,
        crate::summary::WarningThresholds::default(),
    );
    if let Some(g) = &out.ground {
        warnings.extend(g.warnings.iter().cloned());
    }
    let days_scored = protocol.scored_days.min(protocol.days);
    let g = &sc.truth.geometry;
    // The four factors are equal for the symmetric geometry; their mean otherwise.
    let nssk_factor = (0..g.gamma_nominal.len())
        .map(|i| g.nssk_factor(i))
        .sum::<f64>()
        / g.gamma_nominal.len() as f64;
    // The scored span as the loop's clock sets it: whole periods, the last `scored_days`.
    let clock = Clock::new(cfg.controller.dt_s, protocol);
    let drift = crate::ideal::free_drift(sc, clock.t_score, clock.t_end);
    let delta_v_split = crate::summary::DeltaVSplit::new(
        metrics.delta_v_m_s.total_per_year,
        crate::summary::per_year(metrics.delta_v_m_s.hill_net[2], days_scored),
        nssk_factor,
        drift,
    );
    Summary {
        schema_version: crate::summary::SCHEMA_VERSION,
        controller: names.0,
        quantizer: names.1,
        scenario: cfg.scenario.name.clone(),
        epoch_utc: cfg.scenario.epoch_utc.clone(),
        config_hash: config_hash(cfg),
        days_simulated: protocol.days,
        days_scored,
        metrics,
        delta_v_split,
        operations: out.operations.clone(),
        navigation: out.navigation.clone(),
        ground: out.ground.as_ref().map(|g| g.summary.clone()),
        fleet: None,
        warnings,
        wall_time_s: wall_time.as_secs_f64(),
    }
}

/// Writes a run's outputs into `dir` (created if needed); `summary.json` last.
pub fn write_outputs(
    dir: &Path,
    cfg: &Config,
    summary: &Summary,
    out: &RunOutput,
) -> Result<(), RunError> {
    write(&dir.join("config.toml"), |w| {
        writeln!(w, "# config_hash = \"{}\"", summary.config_hash)?;
        w.write_all(cfg.to_toml().as_bytes())
    })?;
    write(&dir.join("timeseries.csv"), |w| {
        geokeep_sim::timeseries::write(w, &out.periods)
    })?;
    write(&dir.join("firings.csv"), |w| {
        geokeep_sim::firings::write(w, &out.firings)
    })?;
    if let Some(ground) = &out.ground {
        write(&dir.join("contacts.csv"), |w| {
            geokeep_sim::ground::flight::write_contacts(w, &ground.contacts)
        })?;
        let uploads = dir.join("uploads");
        std::fs::create_dir_all(&uploads)
            .map_err(|e| crate::atomic::WriteError::new(&uploads, e))?;
        for table in &ground.uploads {
            write(
                &uploads.join(format!("upload-{}.csv", table.contact)),
                |w| table.write(w),
            )?;
        }
    }
    write(&dir.join("summary.json"), |w| {
        serde_json::to_writer_pretty(&mut *w, summary)?;
        writeln!(w)
    })?;
    Ok(())
}
