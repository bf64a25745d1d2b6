//! The seams for new roles: a controller that plans its own firings, a controller supplied by
//! the caller, every registered controller and quantizer built from its name, and the summary
//! read back through the type that wrote it.

use geokeep_controllers::controller::{
    Command, Controller, ControllerError, SolveStats, SolveStatus, StepContext,
};
use geokeep_controllers::registry::ControllerKind;
use geokeep_experiments::config::Config;
use geokeep_experiments::run::{run, run_with, write_outputs, Parts};
use geokeep_experiments::summary::Summary;
use geokeep_model::firing::FiringSchedule;
use geokeep_model::linear::InputVector;
use geokeep_model::truth::Firing;
use geokeep_quantizers::QuantizerKind;
use geokeep_sim::Protocol;

const SHORT: Protocol = Protocol {
    days: 0.5,
    scored_days: 0.5,
};

/// Fires thruster 3 for the first `on_s` seconds of every period at its nominal angle, and
/// plans that schedule itself.
struct Planner {
    gamma: f64,
    on_s: f64,
    f_max: f64,
}

impl Controller for Planner {
    fn name(&self) -> &str {
        "planner"
    }
    fn horizon(&self) -> usize {
        0
    }
    fn init(&mut self, _ctx: &StepContext<'_>) -> Result<(), ControllerError> {
        Ok(())
    }
    fn step(&mut self, ctx: &StepContext<'_>) -> Result<Command, ControllerError> {
        let mut u = InputVector::zeros();
        let mean = self.f_max * self.on_s / 3600.0;
        u[4] = mean * self.gamma.sin();
        u[5] = mean * self.gamma.cos();
        let mut cmd = Command::new(u, SolveStatus::Optimal, SolveStats::default());
        cmd.schedule = Some(FiringSchedule {
            t0: ctx.t,
            dt: 3600.0,
            firings: vec![Firing {
                thruster: 2,
                t_on: ctx.t,
                t_off: ctx.t + self.on_s,
                gamma: self.gamma,
                thrust: self.f_max,
            }],
        });
        Ok(cmd)
    }
}

#[test]
fn a_controller_can_plan_its_own_firings() {
    let cfg = Config::builtin("paper").unwrap().check().unwrap();
    let parts = Parts {
        controller: Some(Box::new(|ctx| {
            let g = &ctx.model.geometry;
            Ok(Box::new(Planner {
                gamma: g.gamma_nominal[2],
                on_s: 90.0,
                f_max: g.f_max,
            }))
        })),
        ..Parts::default()
    };
    let (summary, out) = run_with(&cfg, SHORT, parts, |_| {}).unwrap();
    assert_eq!(summary.controller, "planner");
    // The truth received exactly the planned firings, one per period, not the quantizer's.
    assert_eq!(out.firings.len(), 12);
    for (k, f) in out.firings.iter().enumerate() {
        assert_eq!(f.thruster, 2);
        assert_eq!(f.t_on, k as f64 * 3600.0);
        assert_eq!(f.t_off - f.t_on, 90.0);
    }
    let m = &summary.metrics;
    assert_eq!(m.firings.pulses_per_thruster, [0, 0, 12, 0]);
    let dv = 12.0 * 90.0 * 0.1 / 4000.0;
    assert!(
        (m.delta_v_m_s.total - dv).abs() < 1e-12,
        "{}",
        m.delta_v_m_s.total
    );
}

#[test]
fn a_malformed_planned_schedule_is_an_error_naming_the_period() {
    struct Late;
    impl Controller for Late {
        fn name(&self) -> &str {
            "late"
        }
        fn horizon(&self) -> usize {
            0
        }
        fn init(&mut self, _: &StepContext<'_>) -> Result<(), ControllerError> {
            Ok(())
        }
        fn step(&mut self, ctx: &StepContext<'_>) -> Result<Command, ControllerError> {
            let mut cmd = Command::new(
                InputVector::zeros(),
                SolveStatus::Optimal,
                SolveStats::default(),
            );
            let mut s = FiringSchedule::off(ctx.t, 3600.0);
            s.firings.push(Firing {
                thruster: 0,
                t_on: ctx.t + 3000.0,
                t_off: ctx.t + 4000.0,
                gamma: 0.7,
                thrust: 0.1,
            });
            cmd.schedule = Some(s);
            Ok(cmd)
        }
    }
    let cfg = Config::builtin("paper").unwrap().check().unwrap();
    let parts = Parts {
        controller: Some(Box::new(|_| Ok(Box::new(Late)))),
        ..Parts::default()
    };
    let e = run_with(&cfg, SHORT, parts, |_| {})
        .unwrap_err()
        .to_string();
    assert!(e.contains("t = 0 s") && e.contains("invalid firing"), "{e}");
}

#[test]
fn every_registered_controller_and_quantizer_runs_under_its_name() {
    for &kind in ControllerKind::ALL {
        let mut cfg = Config::builtin("paper").unwrap();
        cfg.controller.kind = kind;
        cfg.quantizer.kind = QuantizerKind::Continuous;
        let (s, _) = run(&cfg.check().unwrap(), SHORT, |_| {}).unwrap();
        assert_eq!(s.controller, kind.as_str());
    }
    for kind in QuantizerKind::ALL {
        let mut cfg = Config::builtin("paper").unwrap();
        cfg.quantizer.kind = kind;
        let (s, _) = run(&cfg.check().unwrap(), SHORT, |_| {}).unwrap();
        assert_eq!(s.quantizer, kind.as_str());
    }
}

#[test]
fn the_summary_reads_back_as_written_and_names_a_missing_key() {
    let dir = geokeep_experiments::scratch::tempdir().unwrap();
    let cfg = Config::builtin("paper").unwrap().check().unwrap();
    let (summary, out) = run(&cfg, SHORT, |_| {}).unwrap();
    write_outputs(dir.path(), &cfg, &summary, &out).unwrap();
    let path = dir.path().join("summary.json");
    assert_eq!(Summary::read(&path).unwrap(), summary);
    let text = std::fs::read_to_string(&path).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["wheels"]
        .as_object_mut()
        .unwrap()
        .remove("trend_rad_s_per_day");
    let e = Summary::from_json(&v.to_string(), &path)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("wheels") && e.contains("trend_rad_s_per_day"),
        "{e}"
    );
    v["schema_version"] = serde_json::json!(1);
    let e = Summary::from_json(&v.to_string(), &path)
        .unwrap_err()
        .to_string();
    assert!(e.contains("schema_version = 1"), "{e}");
}
