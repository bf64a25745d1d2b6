//! The MIQPs that `qp-sample --controller milp-mpc` exports carry what it takes to check the
//! search's claim from the file alone: the full cost's constant offset, the bound, the gap and
//! the relative gap the search was run to.

use geokeep_controllers::milp_mpc::{MilpBackend, MilpStatus};
use geokeep_experiments::config::Config;
use geokeep_experiments::qp_sample::sample_miqps;
use geokeep_qp::{ActiveSetSettings, ActiveSetSolver, QpSolver};

/// The best objective over every assignment of the binary steps (off, or one thruster only),
/// each a QP solved by the active set.
fn enumerated_optimum(m: &geokeep_experiments::qp_sample::SampledMiqp) -> f64 {
    let mut solver = ActiveSetSolver::new(
        &m.problem,
        ActiveSetSettings {
            warm_start: false,
            ..ActiveSetSettings::default()
        },
    )
    .unwrap();
    let sets = &m.sos1_groups;
    let choices = 1 + sets[0].len();
    let mut best = f64::INFINITY;
    for code in 0..choices.pow(sets.len() as u32) {
        let mut data = m.problem.data.clone();
        for (s, groups) in sets.iter().enumerate() {
            // 0: all off; t + 1: group t only.
            let choice = (code / choices.pow(s as u32)) % choices;
            for (t, cols) in groups.iter().enumerate() {
                if t + 1 != choice {
                    for &j in cols {
                        data.lb[j] = 0.0;
                        data.ub[j] = 0.0;
                    }
                }
            }
        }
        let sol = solver.solve(&data).unwrap();
        assert!(sol.status.is_solved(), "{:?}", sol.status);
        best = best.min(sol.objective);
    }
    best
}

#[test]
fn an_exported_miqp_lets_anyone_check_its_gap_on_the_full_cost() {
    let mut cfg = Config::builtin("paper").unwrap();
    cfg.controller.milp_mpc.binary_horizon = 2;
    cfg.controller.milp_mpc.backend = MilpBackend::Bnb;
    let rel_gap = cfg.controller.milp_mpc.mip_rel_gap;
    assert!(rel_gap > 0.0, "the default searches to a gap");
    let cfg = cfg.check().unwrap();
    let mut sampled = Vec::new();
    sample_miqps(&cfg, 6, |_, m| {
        sampled.push(m);
        Ok(())
    })
    .unwrap();
    assert_eq!(sampled.len(), 6);
    for (k, m) in sampled.iter().enumerate() {
        let json = serde_json::to_value(m).unwrap();
        for key in ["objective_offset", "bound", "gap", "mip_rel_gap", "status"] {
            assert!(json.get(key).is_some(), "miqp {k}: no {key}");
        }
        assert_eq!(json["mip_rel_gap"], rel_gap);
        let objective = m.objective.expect("a plan");
        let bound = m.bound.expect("bnb reports its bound");
        let gap = m.gap.expect("bnb reports its gap");
        let full = objective + m.objective_offset;
        assert!(
            m.objective_offset >= 0.0 && full > 0.0,
            "miqp {k}: full cost {full}"
        );
        // The gap is the one the file's numbers give.
        assert!(
            (gap - (objective - bound) / full).abs() <= 1e-12 * gap.abs().max(1.0),
            "miqp {k}: gap {gap} against ({objective} − {bound}) / {full}"
        );
        // The true optimum lies between the bound and the incumbent, and an optimal status
        // means the incumbent is within mip_rel_gap of it on the full cost.
        let best = enumerated_optimum(m);
        let tol = 1e-9 * full;
        assert!(
            bound <= best + tol && best <= objective + tol,
            "miqp {k}: bound {bound}, optimum {best}, objective {objective}"
        );
        if m.status == MilpStatus::Optimal {
            assert!(gap <= rel_gap, "miqp {k}: gap {gap}");
            assert!(
                objective - best <= rel_gap * (best + m.objective_offset) + tol,
                "miqp {k}: {objective} against the optimum {best}"
            );
        }
    }
}
