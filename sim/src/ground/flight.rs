//! A satellite flown from the ground ([`GroundedLoop`]): the on-board loop executes the last
//! uploaded table open loop while the stations range it; at each contact the ground determines
//! the orbit over the arc, plans over `plan_days` on its prediction and uploads the table
//! (docs/ground.md).

use super::config::GroundConfig;
use super::planner::{plan, Prediction, RoleFactory};
use super::table::{TableExecutor, UploadTable};
use crate::closed_loop::{ClosedLoop, PeriodReport, Role};
use crate::error::SimulationError;
use crate::observer::Observer;
use crate::output::RunOutput;
use crate::setup::LoopSetup;
use crate::uncertainty::tracking_seed;
use geokeep_estimators::nees::interval_of;
use geokeep_estimators::od::{
    self, orbit_nees, position_error_rtn, position_sigma_rtn, OdProblem, OrbitDetermination,
    Tracker,
};
use geokeep_model::constants::DAY_S;
use geokeep_model::truth::{idx, Firing, TruthState};
use serde::{Deserialize, Serialize};
use std::sync::{Arc, Mutex};

/// The stations' view of the truth: every integration step goes to the tracker.
struct Ranging(Arc<Mutex<Tracker>>);

impl Observer for Ranging {
    fn step(&mut self, t: f64, state: &TruthState) {
        self.0
            .lock()
            .expect("the tracker is not poisoned")
            .sample(t, &state.r(), &state.v());
    }
}

/// One contact (a row of `contacts.csv`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContactRecord {
    /// 0-based index of the contact.
    pub contact: usize,
    /// Its time (s after the epoch).
    pub t_s: f64,
    /// Its time (days after the epoch).
    pub day: f64,
    /// Whether the table was uploaded (0: a missed contact).
    pub uploaded: u8,
    /// Whether the orbit was determined from tracking (0: no arc yet, the hand-over orbit).
    pub od: u8,
    /// Measurements in the arc.
    pub measurements: usize,
    /// Determined minus true position at the contact, radial (m).
    pub error_radial_m: f64,
    /// Along-track (m).
    pub error_along_m: f64,
    /// Cross-track (m).
    pub error_cross_m: f64,
    /// The determination's 1σ, radial (m).
    pub sigma_radial_m: f64,
    /// Along-track (m).
    pub sigma_along_m: f64,
    /// Cross-track (m).
    pub sigma_cross_m: f64,
    /// NEES of the determined position and velocity (6 degrees of freedom).
    pub nees: f64,
    /// The determined factor on the SRP force.
    pub srp_scale: f64,
    /// The uploaded table's impulse (N s).
    pub plan_impulse_n_s: f64,
    /// End of the uploaded table (s after the epoch).
    pub plan_end_s: f64,
}

/// The figures of ground planning (`summary.json`'s `ground`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GroundSummary {
    /// The orbit determination (`ground.od`).
    pub od: String,
    /// Contacts in the run.
    pub contacts: usize,
    /// Tables uploaded.
    pub uploads: usize,
    /// Contacts that failed.
    pub missed_uploads: usize,
    /// Longest span without an upload: between two uploads, or from the last one to the end
    /// of the run (h).
    pub longest_open_loop_h: f64,
    /// Contacts whose orbit was determined from tracking.
    pub od_solutions: usize,
    /// RMS of the determined position's error at the contacts, radial, along-track and
    /// cross-track (m).
    pub od_position_error_rms_m: [f64; 3],
    /// Largest |error| per axis (m).
    pub od_position_error_max_m: [f64; 3],
    /// RMS of the determination's own 1σ per axis (m).
    pub od_position_sigma_rms_m: [f64; 3],
    /// Mean NEES of the determined position and velocity (6 degrees of freedom) over the
    /// contacts; `null` without a determination.
    pub od_nees_mean: Option<f64>,
    /// Its 95 % χ² interval for a consistent determination, with the effective number of
    /// independent contacts (arcs that overlap are correlated).
    pub od_nees_interval: Option<[f64; 2]>,
    /// Impulse the thrusters delivered over the impulse of the table periods they executed.
    pub delivered_over_planned_impulse: f64,
    /// Control periods flown past the end of the last table received, thrusters off.
    pub periods_past_plan_end: usize,
    /// Day the satellite first left the station-keeping window on the truth (`null`: never).
    pub first_day_outside_window: Option<f64>,
}

/// What ground planning leaves beside the run's output.
#[derive(Debug, Clone)]
pub struct GroundOutput {
    /// The summary.
    pub summary: GroundSummary,
    /// One record per contact.
    pub contacts: Vec<ContactRecord>,
    /// Every uploaded table.
    pub uploads: Vec<Arc<UploadTable>>,
    /// Warnings (a plan ran out, contacts missed).
    pub warnings: Vec<String>,
}

/// The ground segment of a [`GroundedLoop`].
struct Ground<'a> {
    config: GroundConfig,
    setup: LoopSetup,
    roles: RoleFactory<'a>,
    tracker: Arc<Mutex<Tracker>>,
    od: Box<dyn OrbitDetermination>,
    /// The executed firings as telemetry reports them: on-times as delivered, thrust and
    /// gimbal angle as commanded.
    telemetry: Vec<Firing>,
    contacts: Vec<ContactRecord>,
    uploads: Vec<Arc<UploadTable>>,
    current: Option<Arc<UploadTable>>,
    /// Time of the last upload (s; `None` before the first).
    last_upload: Option<f64>,
    longest_open_loop_s: f64,
    planned_impulse: f64,
    delivered_impulse: f64,
    periods_past_end: usize,
    /// The contact whose table's end was last warned of.
    warned_end: Option<usize>,
    first_outside: Option<f64>,
    warnings: Vec<String>,
}

/// One satellite flown from the ground: its on-board [`ClosedLoop`] executing the uploaded
/// tables, the tracking stations and the ground planner.
pub struct GroundedLoop<'a> {
    onboard: ClosedLoop<'a>,
    ground: Ground<'a>,
}

impl<'a> GroundedLoop<'a> {
    /// The loop of `setup` flown from the ground as `config` says; `roles` makes the ground
    /// planner's controller and quantizer for each plan. The on-board loop's controller is
    /// the table's sequencer ([`TableExecutor`]); navigation on board is not used.
    pub fn new(
        setup: LoopSetup,
        config: GroundConfig,
        roles: RoleFactory<'a>,
    ) -> Result<Self, SimulationError> {
        let dt = setup.linear.dt;
        let tracker = Arc::new(Mutex::new(Tracker::new(
            &config.tracking,
            Arc::clone(&setup.truth),
            tracking_seed(setup.uncertainty.seed),
        )));
        let executor = TableExecutor::new(None, dt);
        // The loop's quantizer is never asked: the sequencer hands it each period's firings.
        let quantizer = geokeep_quantizers::build(
            geokeep_model::error::Checked::new(
                geokeep_quantizers::QuantizerConfig::default(),
                "quantizer",
            )
            .expect("the default quantizer is valid")
            .as_ref(),
            &setup.truth.geometry,
        )?;
        let mut onboard = ClosedLoop::with_navigation(
            setup.clone(),
            Role::Owned(Box::new(executor)),
            Role::Owned(quantizer),
            None,
        );
        onboard.observe(Ranging(Arc::clone(&tracker)));
        let od = od::build(config.od);
        Ok(Self {
            onboard,
            ground: Ground {
                config,
                setup,
                roles,
                tracker,
                od,
                telemetry: Vec::new(),
                contacts: Vec::new(),
                uploads: Vec::new(),
                current: None,
                last_upload: None,
                longest_open_loop_s: 0.0,
                planned_impulse: 0.0,
                delivered_impulse: 0.0,
                periods_past_end: 0,
                warned_end: None,
                first_outside: None,
                warnings: Vec::new(),
            },
        })
    }

    /// The on-board loop.
    pub fn onboard(&self) -> &ClosedLoop<'a> {
        &self.onboard
    }

    /// Whether every period has run.
    pub fn is_done(&self) -> bool {
        self.onboard.is_done()
    }

    /// The uploaded tables so far.
    pub fn uploads(&self) -> &[Arc<UploadTable>] {
        &self.ground.uploads
    }

    /// The contacts so far.
    pub fn contacts(&self) -> &[ContactRecord] {
        &self.ground.contacts
    }

    /// The executed firings as telemetry reported them so far.
    pub fn telemetry(&self) -> &[Firing] {
        &self.ground.telemetry
    }

    /// Advances one control period: a contact first when one is due, then the on-board loop.
    pub fn step_period(&mut self) -> Result<PeriodReport, SimulationError> {
        let clock = *self.onboard.clock();
        let (k, t) = (clock.k, clock.t());
        let cfg = &self.ground.config;
        let first = cfg.first_period(clock.dt);
        let every = cfg.upload_periods(clock.dt);
        if k >= first && (k - first) % every == 0 {
            self.contact((k - first) / every, k, t)?;
        }
        let table = self.ground.current.clone();
        let planned = table.as_ref().and_then(|tb| tb.period_at(t));
        if let (None, Some(tb)) = (planned, &table) {
            self.ground.periods_past_end += 1;
            // Once per table that runs out.
            if self.ground.warned_end != Some(tb.contact) {
                self.ground.warned_end = Some(tb.contact);
                self.ground.warnings.push(format!(
                    "ground: the plan of contact {} ended at day {:.2}; the thrusters stay off \
                     from then on until an upload succeeds",
                    tb.contact,
                    tb.t_end() / DAY_S
                ));
            }
        }
        let planned_firings: Vec<Firing> = planned.map(|p| p.firings.clone()).unwrap_or_default();
        let report = self.onboard.step_period()?;
        let impulse = |fs: &[Firing]| {
            fs.iter()
                .map(|f| f.thrust * (f.t_off - f.t_on))
                .sum::<f64>()
        };
        self.ground.planned_impulse += impulse(&planned_firings);
        self.ground.delivered_impulse += impulse(&report.delivered.firings);
        self.ground
            .telemetry
            .extend(telemetered(&report.delivered.firings, &planned_firings));
        if self.ground.first_outside.is_none() {
            let w = &self.ground.setup.windows;
            let e = &report.record.envelope;
            let beyond = |[lo, hi]: [f64; 2], limit: f64| lo < -limit || hi > limit;
            if beyond(e.lon_deg, w.longitude_deg) || beyond(e.lat_deg, w.latitude_deg) {
                self.ground.first_outside = Some(t / DAY_S);
            }
        }
        Ok(report)
    }

    /// Contact `index` at period `k` (time `t`): the orbit determination over the arc, the plan
    /// and the upload, or nothing when the contact fails.
    fn contact(&mut self, index: usize, k: usize, t: f64) -> Result<(), SimulationError> {
        let g = &mut self.ground;
        if g.config.is_missed(index) {
            g.warnings.push(format!(
                "ground: contact {index} at day {:.2} failed; the satellite flies on with the \
                 plan of {}",
                t / DAY_S,
                g.current
                    .as_ref()
                    .map_or("no contact (thrusters off)".to_string(), |tb| format!(
                        "contact {}",
                        tb.contact
                    ))
            ));
            g.contacts.push(ContactRecord {
                contact: index,
                t_s: t,
                day: t / DAY_S,
                uploaded: 0,
                od: 0,
                measurements: 0,
                error_radial_m: f64::NAN,
                error_along_m: f64::NAN,
                error_cross_m: f64::NAN,
                sigma_radial_m: f64::NAN,
                sigma_along_m: f64::NAN,
                sigma_cross_m: f64::NAN,
                nees: f64::NAN,
                srp_scale: f64::NAN,
                plan_impulse_n_s: 0.0,
                plan_end_s: g.current.as_ref().map_or(t, |tb| tb.t_end()),
            });
            return Ok(());
        }
        let truth = *self.onboard.truth();
        let (r_true, v_true) = (truth.r(), truth.v());
        let arc_start = t - g.config.tracking.arc_days * DAY_S;
        let arc = g
            .tracker
            .lock()
            .expect("the tracker is not poisoned")
            .arc(arc_start, t)
            .to_vec();
        let mut record = ContactRecord {
            contact: index,
            t_s: t,
            day: t / DAY_S,
            uploaded: 1,
            od: 0,
            measurements: arc.len(),
            error_radial_m: 0.0,
            error_along_m: 0.0,
            error_cross_m: 0.0,
            sigma_radial_m: 0.0,
            sigma_along_m: 0.0,
            sigma_cross_m: 0.0,
            nees: f64::NAN,
            srp_scale: 1.0,
            plan_impulse_n_s: 0.0,
            plan_end_s: 0.0,
        };
        // Before any tracking the ground knows the orbit the launch provider handed over (the
        // scenario's initial state).
        let mut prediction = Prediction {
            state: truth,
            srp_scale: 1.0,
        };
        if !arc.is_empty() {
            let (guess_r, guess_v) = g.setup.truth.nominal.position_velocity(t);
            let firings: Vec<Firing> = g
                .telemetry
                .iter()
                .filter(|f| f.t_off > arc_start)
                .cloned()
                .collect();
            let problem = OdProblem {
                truth: &g.setup.truth,
                t_epoch: t,
                guess_r,
                guess_v,
                measurements: &arc,
                firings: &firings,
                tracking: &g.config.tracking,
            };
            let sol = g.od.determine(&problem)?;
            let e = position_error_rtn(&sol, &r_true, &v_true);
            let s = position_sigma_rtn(&sol, &r_true, &v_true);
            record.od = 1;
            [
                record.error_radial_m,
                record.error_along_m,
                record.error_cross_m,
            ] = e;
            [
                record.sigma_radial_m,
                record.sigma_along_m,
                record.sigma_cross_m,
            ] = s;
            record.nees = orbit_nees(&sol, &r_true, &v_true);
            record.srp_scale = sol.srp_scale;
            let mut x = truth;
            x.0.fixed_rows_mut::<3>(idx::R).copy_from(&sol.r);
            x.0.fixed_rows_mut::<3>(idx::V).copy_from(&sol.v);
            prediction = Prediction {
                state: x,
                srp_scale: sol.srp_scale,
            };
        }
        let dt = self.onboard.clock().dt;
        let periods = g.config.plan_periods(dt);
        let table = Arc::new(plan(
            &g.setup,
            &mut g.roles,
            &prediction,
            index,
            k,
            periods,
        )?);
        record.plan_impulse_n_s = table.impulse();
        record.plan_end_s = table.t_end();
        g.contacts.push(record);
        if let Some(last) = g.last_upload {
            g.longest_open_loop_s = g.longest_open_loop_s.max(t - last);
        } else {
            g.longest_open_loop_s = g.longest_open_loop_s.max(t);
        }
        g.last_upload = Some(t);
        g.uploads.push(Arc::clone(&table));
        g.current = Some(Arc::clone(&table));
        self.onboard
            .set_controller(Role::Owned(Box::new(TableExecutor::new(Some(table), dt))))
    }

    /// Runs every period left (`progress(fraction)` after each) and closes the loop.
    pub fn run(mut self, mut progress: impl FnMut(f64)) -> Result<RunOutput, SimulationError> {
        while !self.is_done() {
            crate::interrupt::check(self.onboard.clock().t())?;
            self.step_period()?;
            let c = self.onboard.clock();
            progress(c.k as f64 / c.periods as f64);
        }
        Ok(self.finish())
    }

    /// Closes the run: the on-board loop's output with the ground's in it.
    pub fn finish(self) -> RunOutput {
        let t_end = self.onboard.clock().t_end;
        let mut out = self.onboard.finish();
        let g = self.ground;
        let longest = match g.last_upload {
            Some(last) => g.longest_open_loop_s.max(t_end - last),
            None => t_end,
        };
        let solved: Vec<&ContactRecord> = g.contacts.iter().filter(|c| c.od == 1).collect();
        let n = solved.len();
        let per_axis = |f: &dyn Fn(&ContactRecord) -> [f64; 3], rms: bool| -> [f64; 3] {
            std::array::from_fn(|i| {
                if n == 0 {
                    return 0.0;
                }
                if rms {
                    (solved.iter().map(|c| f(c)[i].powi(2)).sum::<f64>() / n as f64).sqrt()
                } else {
                    solved.iter().map(|c| f(c)[i].abs()).fold(0.0, f64::max)
                }
            })
        };
        let err = |c: &ContactRecord| [c.error_radial_m, c.error_along_m, c.error_cross_m];
        let sig = |c: &ContactRecord| [c.sigma_radial_m, c.sigma_along_m, c.sigma_cross_m];
        let nees: Vec<f64> = solved.iter().map(|c| c.nees).collect();
        let summary = GroundSummary {
            od: g.od.name().to_string(),
            contacts: g.contacts.len(),
            uploads: g.uploads.len(),
            missed_uploads: g.contacts.iter().filter(|c| c.uploaded == 0).count(),
            longest_open_loop_h: longest / 3600.0,
            od_solutions: n,
            od_position_error_rms_m: per_axis(&err, true),
            od_position_error_max_m: per_axis(&err, false),
            od_position_sigma_rms_m: per_axis(&sig, true),
            od_nees_mean: (n > 0).then(|| nees.iter().sum::<f64>() / n as f64),
            od_nees_interval: (n > 0).then(|| interval_of(&nees, 6)),
            delivered_over_planned_impulse: if g.planned_impulse > 0.0 {
                g.delivered_impulse / g.planned_impulse
            } else {
                1.0
            },
            periods_past_plan_end: g.periods_past_end,
            first_day_outside_window: g.first_outside,
        };
        out.ground = Some(GroundOutput {
            summary,
            contacts: g.contacts,
            uploads: g.uploads,
            warnings: g.warnings,
        });
        out
    }
}

/// Writes `contacts.csv`: one row per contact ([`ContactRecord`]).
pub fn write_contacts(w: impl std::io::Write, contacts: &[ContactRecord]) -> std::io::Result<()> {
    let mut out = csv::Writer::from_writer(w);
    for c in contacts {
        out.serialize(c).map_err(std::io::Error::other)?;
    }
    out.flush()
}

/// Reads `contacts.csv`.
pub fn read_contacts(r: impl std::io::Read) -> Result<Vec<ContactRecord>, csv::Error> {
    csv::Reader::from_reader(r).deserialize().collect()
}

/// The executed firings as telemetry reports them: each delivered on-interval with the thrust
/// and gimbal angle of the table's firing it belongs to (the thrusters' magnitude and angle
/// errors are not telemetered).
fn telemetered(delivered: &[Firing], planned: &[Firing]) -> Vec<Firing> {
    delivered
        .iter()
        .map(|d| {
            let source = planned
                .iter()
                .find(|p| p.thruster == d.thruster && p.t_on <= d.t_off && d.t_on <= p.t_off);
            match source {
                Some(p) => Firing {
                    thrust: p.thrust,
                    gamma: p.gamma,
                    ..*d
                },
                None => *d,
            }
        })
        .collect()
}
