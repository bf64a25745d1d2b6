//! An uploaded plan: the firing table the ground sends at a contact ([`UploadTable`]) and the
//! on-board sequencer that executes it as uploaded ([`TableExecutor`]).

use geokeep_controllers::controller::{
    Command, Controller, ControllerError, SolveStats, SolveStatus, StepContext,
};
use geokeep_model::firing::{Firing, FiringSchedule};
use geokeep_model::linear::InputVector;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::sync::Arc;

/// One control period of a plan: the ground's command and the firings it predicted would be
/// delivered.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedPeriod {
    /// The ground controller's command (N), recorded as the period's input on board.
    pub u: InputVector,
    /// The firings of the period (absolute times).
    pub firings: Vec<Firing>,
}

/// A firing table: the periods from `t0` on, each `dt` long, as the ground planned them.
#[derive(Debug, Clone, PartialEq)]
pub struct UploadTable {
    /// The contact's index (0-based, missed ones counted).
    pub contact: usize,
    /// Start of the first period (s).
    pub t0: f64,
    /// The control period (s).
    pub dt: f64,
    /// The periods.
    pub periods: Vec<PlannedPeriod>,
}

/// One row of `uploads/upload-K.csv`: a firing of the table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TableRow {
    /// Thruster (1-based, as in `firings.csv`).
    pub thruster: usize,
    /// Ignition time (s after the epoch).
    pub start_s: f64,
    /// On-time (s).
    pub duration_s: f64,
    /// Thrust (N).
    pub thrust_n: f64,
    /// The assembly's gimbal angle during the firing (deg).
    pub gimbal_deg: f64,
}

impl UploadTable {
    /// End of the last period (s).
    pub fn t_end(&self) -> f64 {
        self.t0 + self.periods.len() as f64 * self.dt
    }

    /// The period starting at `t`, if the table covers it.
    pub fn period_at(&self, t: f64) -> Option<&PlannedPeriod> {
        let k = ((t - self.t0) / self.dt).round();
        if k < 0.0 || (t - self.t0 - k * self.dt).abs() > 1e-6 * self.dt {
            return None;
        }
        self.periods.get(k as usize)
    }

    /// Every firing of the table.
    pub fn firings(&self) -> impl Iterator<Item = &Firing> {
        self.periods.iter().flat_map(|p| p.firings.iter())
    }

    /// The table's impulse (N s).
    pub fn impulse(&self) -> f64 {
        self.firings().map(|f| f.thrust * (f.t_off - f.t_on)).sum()
    }

    /// The impulse of the periods before `t` (N s).
    pub fn impulse_before(&self, t: f64) -> f64 {
        self.firings()
            .filter(|f| f.t_on < t)
            .map(|f| f.thrust * (f.t_off.min(t) - f.t_on))
            .sum()
    }

    /// The table as CSV rows.
    pub fn rows(&self) -> Vec<TableRow> {
        self.firings()
            .map(|f| TableRow {
                thruster: f.thruster + 1,
                start_s: f.t_on,
                duration_s: f.t_off - f.t_on,
                thrust_n: f.thrust,
                gimbal_deg: f.gamma.to_degrees(),
            })
            .collect()
    }

    /// Writes the table as CSV (`thruster,start_s,duration_s,thrust_n,gimbal_deg`).
    pub fn write(&self, w: impl Write) -> std::io::Result<()> {
        let mut out = csv::Writer::from_writer(w);
        for row in self.rows() {
            out.serialize(row).map_err(std::io::Error::other)?;
        }
        if self.periods.iter().all(|p| p.firings.is_empty()) {
            out.write_record([
                "thruster",
                "start_s",
                "duration_s",
                "thrust_n",
                "gimbal_deg",
            ])
            .map_err(std::io::Error::other)?;
        }
        out.flush()
    }
}

/// The on-board sequencer of ground planning: it plays the last uploaded table period by
/// period, each period's firings as uploaded (thruster, ignition, on-time, gimbal angle), and
/// past the table's end commands nothing. There is no on-board orbit correction and no rule
/// that moves the gimbals: the attitude loop and the wheels stay closed as always, and the
/// table keeps the wheels within their limits because the ground flew it through its own
/// prediction of the torques.
#[derive(Debug, Clone)]
pub struct TableExecutor {
    table: Option<Arc<UploadTable>>,
    dt: f64,
    /// Periods stepped past the table's end (thrusters off).
    pub periods_past_end: usize,
}

impl TableExecutor {
    /// A sequencer with control period `dt` playing `table` (`None`: nothing uploaded yet,
    /// thrusters off).
    pub fn new(table: Option<Arc<UploadTable>>, dt: f64) -> Self {
        Self {
            table,
            dt,
            periods_past_end: 0,
        }
    }
}

/// The sequencer's name (the loop's controller on board under ground planning).
pub const EXECUTOR_NAME: &str = "uploaded-table";

impl Controller for TableExecutor {
    fn name(&self) -> &str {
        EXECUTOR_NAME
    }

    fn horizon(&self) -> usize {
        1
    }

    fn step(&mut self, ctx: &StepContext<'_>) -> Result<Command, ControllerError> {
        let dt = self.dt;
        let period = self.table.as_ref().and_then(|t| t.period_at(ctx.t));
        let (u, firings) = match period {
            Some(p) => (p.u, p.firings.clone()),
            None => {
                self.periods_past_end += 1;
                (InputVector::zeros(), Vec::new())
            }
        };
        let mut cmd = Command::new(u, SolveStatus::Optimal, SolveStats::default());
        cmd.schedule = Some(FiringSchedule {
            t0: ctx.t,
            dt,
            firings,
        });
        Ok(cmd)
    }
}
