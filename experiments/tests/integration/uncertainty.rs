//! The `[uncertainty]` table on short runs: off it changes nothing, a seed gives one run,
//! thrust errors reach the truth's impulse, measurement noise reaches the commands and never
//! the truth, the SRP error reaches the truth and not the forecast.

use crate::common::config;
use geokeep_experiments::config::Config;
use geokeep_experiments::run::{run, span_s};
use geokeep_experiments::scenario::Scenario;
use geokeep_model::constants::DAY_S;
use geokeep_model::firing::{Firing, FiringSchedule};
use geokeep_model::linear::LinearModel;
use geokeep_model::truth::TruthState;
use geokeep_sim::uncertainty::{RunDraws, Uncertainty, UncertaintyConfig};
use geokeep_sim::{Protocol, RunOutput};

const ONE_DAY: Protocol = Protocol {
    days: 1.0,
    scored_days: 0.75,
};

fn one_day(toml: &str) -> RunOutput {
    run(&config(toml), ONE_DAY, |_| {}).unwrap().1
}

/// Everything a run records about the truth and the commands, for exact comparisons: the
/// position and attitude errors and the command of every period, and the firings.
type Trace = (Vec<[f64; 3]>, Vec<[f64; 3]>, Vec<[f64; 8]>, Vec<Firing>);

fn trace(out: &RunOutput) -> Trace {
    (
        out.periods.iter().map(|p| p.dr_h_m).collect(),
        out.periods.iter().map(|p| p.att_err_deg).collect(),
        out.periods.iter().map(|p| p.u).collect(),
        out.firings.clone(),
    )
}

fn same_state(a: &TruthState, b: &TruthState) -> bool {
    a.0.iter()
        .zip(b.0.iter())
        .all(|(x, y)| x.to_bits() == y.to_bits())
}

const PWM: &str = "[quantizer]\nkind = \"pwm\"\n";

/// Every kind of uncertainty at `realistic`'s values, on the paper scenario.
fn all_on(seed: u64) -> String {
    let u = UncertaintyConfig {
        seed,
        ..UncertaintyConfig::realistic()
    };
    format!(
        "{PWM}[uncertainty]\n{}",
        toml::to_string(&u).expect("serialises")
    )
}

#[test]
fn zero_uncertainty_runs_bit_identically_to_no_table() {
    let plain = one_day(PWM);
    let zero = one_day(&format!("{PWM}[uncertainty]\nseed = 12345\n"));
    assert_eq!(trace(&plain), trace(&zero));
    assert!(same_state(&plain.final_state, &zero.final_state));
    assert_eq!(
        plain.metrics.summary().delta_v_m_s,
        zero.metrics.summary().delta_v_m_s
    );
    // The paper's table is off.
    assert!(!Config::default().uncertainty.is_on());
    assert!(Config::builtin("realistic").unwrap().uncertainty.is_on());
}

#[test]
fn a_seed_gives_one_run_and_another_seed_another() {
    let a = one_day(&all_on(3));
    let b = one_day(&all_on(3));
    assert_eq!(trace(&a), trace(&b));
    assert!(same_state(&a.final_state, &b.final_state));
    let c = one_day(&all_on(4));
    assert_ne!(trace(&a).2, trace(&c).2, "the commands differ");
    assert_ne!(trace(&a).3, trace(&c).3, "the firings differ");
    assert!(!same_state(&a.final_state, &c.final_state));
    // And the uncertain run differs from the exact one.
    let exact = one_day(PWM);
    assert_ne!(trace(&a).3, trace(&exact).3);
}

/// One thruster at its nominal (torque-free) angle for 20 minutes.
fn one_firing(sc: &Scenario, thruster: usize) -> FiringSchedule {
    let g = &sc.truth.geometry;
    FiringSchedule {
        t0: 0.0,
        dt: 3600.0,
        firings: vec![Firing {
            thruster,
            t_on: 600.0,
            t_off: 1800.0,
            gamma: g.gamma_nominal[thruster],
            thrust: g.f_max,
        }],
    }
}

#[test]
fn a_thrust_bias_scales_the_delivered_impulse_by_itself() {
    let cfg = config(
        "[uncertainty]\nseed = 21\nthrust_bias_sigma = 0.05\n\
         [attitude_loop]\nthrust_torque_feedforward = true\n",
    );
    let sc = Scenario::new(&cfg, 2.0 * DAY_S);
    let mut unc = Uncertainty::new(&cfg.uncertainty, &sc.truth.geometry);
    let bias = unc.draws().thrust_bias;
    for (i, b) in bias.iter().enumerate() {
        assert!(b.abs() > 1e-3, "thruster {i}: bias {b} too small to test");
        let schedule = one_firing(&sc, i);
        let delivered = unc.deliver(&schedule).expect("a bias perturbs the firings");
        // The schedule's impulse, component by component: (1 + b) times.
        let (nominal, got) = (schedule.impulse(), delivered.impulse());
        assert!(
            (got - nominal * (1.0 + b)).norm() <= 1e-14 * nominal.norm(),
            "{got} {nominal}"
        );
        // On the truth: the velocity change against the thrusters-off path grows by 1 + b.
        let x0 = sc.initial_state();
        let velocity_after = |firings: &[Firing]| {
            let mut x = x0;
            sc.plant.propagate_with_known(
                &mut x,
                0.0,
                3600.0,
                firings,
                &schedule.firings,
                |_, _| {},
            );
            x.v()
        };
        let off = velocity_after(&[]);
        let dv_nominal = velocity_after(&schedule.firings) - off;
        let dv_biased = velocity_after(&delivered.firings) - off;
        let ratio = dv_biased.norm() / dv_nominal.norm();
        assert!(
            (ratio - (1.0 + b)).abs() < 1e-6,
            "thruster {i}: ratio {ratio}, bias {b}"
        );
        assert!(dv_biased.angle(&dv_nominal) < 1e-6);
    }
}

#[test]
fn gimbal_errors_shift_the_delivered_angle_and_misalignment_turns_the_force() {
    let cfg = config(
        "[uncertainty]\nseed = 5\ngimbal_bias_sigma_deg = 0.05\nmisalignment_sigma_deg = 0.3\n",
    );
    let sc = Scenario::new(&cfg, 2.0 * DAY_S);
    let mut unc = Uncertainty::new(&cfg.uncertainty, &sc.truth.geometry);
    let draws: RunDraws = unc.draws().clone();
    for i in 0..4 {
        let schedule = one_firing(&sc, i);
        let delivered = unc.deliver(&schedule).unwrap();
        let (f0, f1) = (schedule.firings[0], delivered.firings[0]);
        assert_eq!(f1.thrust, f0.thrust);
        assert_eq!(f1.gamma, f0.gamma + draws.gimbal_bias[i]);
        // The plant turns the force by the misalignment angle, keeps its magnitude, and a
        // torque-free firing now has a torque; the controller's model does not.
        let t = 1000.0;
        let (model, plant) = (
            sc.truth.thrust_at(&schedule.firings, t),
            sc.plant.thrust_at(&schedule.firings, t),
        );
        assert!((plant.force_p.norm() - model.force_p.norm()).abs() < 1e-15);
        let angle = plant.force_p.angle(&model.force_p);
        assert!(
            (angle - draws.misalignment[i].norm()).abs() < 1e-9,
            "{angle} {}",
            draws.misalignment[i].norm()
        );
        assert!(model.torque_p.norm() < 1e-15);
        assert!(plant.torque_p.norm() > 1e-6 * model.force_p.norm());
    }
}

#[test]
fn the_srp_error_reaches_the_truth_and_not_the_forecast() {
    let with = config("[uncertainty]\nseed = 8\nsrp_coefficient_sigma = 0.1\n");
    let without = config("");
    let (a, b) = (
        Scenario::new(&with, 2.0 * DAY_S),
        Scenario::new(&without, 2.0 * DAY_S),
    );
    let eps = RunDraws::new(&with.uncertainty, &a.truth.geometry).srp_error;
    assert!(eps.abs() > 1e-3);
    let f = |sc: &Scenario| sc.plant.perturbations.srp.force_at_1au;
    assert!((f(&a) / f(&b) - (1.0 + eps)).abs() < 1e-15);
    assert_eq!(
        a.truth.perturbations.srp.force_at_1au,
        b.truth.perturbations.srp.force_at_1au
    );
    let (la, lb) = (
        LinearModel::new(&a.truth, 3600.0).unwrap(),
        LinearModel::new(&b.truth, 3600.0).unwrap(),
    );
    assert_eq!(la.forcing(&a.truth, 7200.0), lb.forcing(&b.truth, 7200.0));
    // The SRP torque of the truth scales with its force.
    let x = a.initial_state();
    let (ta, tb) = (
        a.plant.srp_torque(21_600.0, &x),
        b.plant.srp_torque(21_600.0, &x),
    );
    assert!((ta - tb * (1.0 + eps)).norm() < 1e-12 * tb.norm());
}

#[test]
fn measurement_noise_changes_the_commands_and_never_the_truth() {
    let toml = format!(
        "{PWM}[uncertainty]\nseed = 9\n[navigation]\nestimator = \"raw\"\n\
         position_sigma_m = [10.0, 30.0, 10.0]\n"
    );
    let cfg = config(&toml);
    let noisy = run(&cfg, ONE_DAY, |_| {}).unwrap().1;
    let exact = one_day(PWM);
    // The first period starts from the same truth and already commands something else.
    assert_eq!(noisy.periods[0].dr_h_m, exact.periods[0].dr_h_m);
    assert_ne!(noisy.periods[0].u, exact.periods[0].u);
    // The truth integrated nothing but the logged firings: replaying them from the initial
    // state gives the run's final state bit for bit and its recorded states on the way.
    let sc = Scenario::new(&cfg, span_s(&cfg, ONE_DAY));
    let linear = sc.linear_model().unwrap();
    let mut x = sc.initial_state();
    let dt = cfg.controller.dt_s;
    for (k, rec) in noisy.periods.iter().enumerate() {
        let t = k as f64 * dt;
        let xl = linear.linear_state(&sc.truth, t, &x);
        assert_eq!(rec.dr_h_m, [xl[0], xl[1], xl[2]], "period {k}");
        sc.truth
            .propagate(&mut x, t, t + dt, &noisy.firings, |_, _| {});
    }
    assert!(same_state(&x, &noisy.final_state));
}

#[test]
fn realistic_runs_a_day_with_every_uncertainty() {
    let out = one_day("[scenario]\nname = \"realistic\"\n[quantizer]\nkind = \"pwm\"\n");
    let s = out.metrics.summary();
    assert!(s.delta_v_m_s.total > 0.0 && s.delta_v_m_s.total.is_finite());
    // The delivered thrust differs from f_max on every firing.
    let f_max = Config::default().spacecraft.f_max_n;
    assert!(out.firings.iter().all(|f| f.thrust != f_max));
}
