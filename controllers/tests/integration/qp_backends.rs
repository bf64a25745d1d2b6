//! QP back-ends: the active-set solver against Clarabel on random strictly convex QPs, KKT
//! conditions, warm versus cold starts, infeasibility, bad input, second-order cones, and the
//! soft-bound QP solved hard first against the soft QP itself.

use geokeep_controllers::qp_mpc::testing::{closed_loop_shift, record_closed_loop};
use geokeep_controllers::qp_mpc::QpMpcConfig;
use geokeep_model::rng::SplitMix64;
use geokeep_qp::testing::{mpc_like_sequence, normal_matrix, MpcLikeConfig, MPC_LIKE_SEED};
use geokeep_qp::{
    ActiveSetSettings, ActiveSetSolver, ClarabelSettings, ClarabelSolver, QpData, QpError,
    QpProblem, QpSolution, QpSolver, QpStatus, SocConstraint, SoftBoundSolver,
};
use nalgebra::{DMatrix, DVector};

const INF: f64 = f64::INFINITY;

/// What a random QP stresses.
#[derive(Debug, Clone, Copy)]
enum Flavour {
    /// Mild linear term: few active constraints.
    Interior,
    /// Large linear term: the unconstrained minimiser is far outside, many constraints active.
    ManyActive,
    /// Duplicated and scaled rows, equality rows (some duplicated), one-sided rows.
    Degenerate,
    /// Tight box and narrow rows, ±1e30 used for "no bound".
    Tight,
}

/// A random strictly convex QP that is feasible by construction (it contains `x_feas`).
fn random_qp(rng: &mut SplitMix64, n: usize, m: usize, flavour: Flavour) -> QpProblem {
    let g = normal_matrix(n, n, &mut || rng.normal());
    let delta = rng.range(0.05, 1.0);
    let h = (g.transpose() * &g) / n as f64 + DMatrix::identity(n, n) * delta;
    let h = (&h + h.transpose()) * 0.5;

    let no_bound = |rng: &mut SplitMix64| if rng.chance(0.5) { INF } else { 1e30 };
    let (p_free, half_width) = match flavour {
        Flavour::Tight => (0.1, 0.3),
        _ => (0.2, 1.5),
    };
    let mut lb = DVector::zeros(n);
    let mut ub = DVector::zeros(n);
    let mut x_feas = DVector::zeros(n);
    for i in 0..n {
        let lo = -rng.range(0.2, half_width);
        let hi = rng.range(0.2, half_width);
        lb[i] = if rng.chance(p_free) {
            -no_bound(rng)
        } else {
            lo
        };
        ub[i] = if rng.chance(p_free) {
            no_bound(rng)
        } else {
            hi
        };
        x_feas[i] = rng.range(lo, hi) * 0.5;
    }

    let mut rows: Vec<(DVector<f64>, f64, f64)> = Vec::with_capacity(m);
    let n_eq_max = n / 3;
    let mut n_eq = 0;
    while rows.len() < m {
        let dup = matches!(flavour, Flavour::Degenerate) && !rows.is_empty() && rng.chance(0.3);
        if dup {
            let k = rng.int(0, rows.len() - 1);
            let (r, l, u) = rows[k].clone();
            if rng.chance(0.5) {
                rows.push((r, l, u));
            } else {
                let s = rng.range(0.5, 3.0);
                let scale = |b: f64| if b.abs() >= 1e30 { b } else { b * s };
                rows.push((r * s, scale(l), scale(u)));
            }
            continue;
        }
        let r = DVector::from_fn(n, |_, _| rng.normal());
        let ax = r.dot(&x_feas);
        let width = match flavour {
            Flavour::Tight => rng.range(0.01, 0.3),
            _ => rng.range(0.1, 2.0),
        };
        let want_eq = matches!(flavour, Flavour::Degenerate) && rng.chance(0.2);
        if want_eq && n_eq < n_eq_max {
            n_eq += 1;
            rows.push((r, ax, ax));
            continue;
        }
        let mut l = ax - width * rng.uniform();
        let mut u = ax + width * rng.uniform();
        if rng.chance(0.15) {
            l = -no_bound(rng);
        } else if rng.chance(0.15) {
            u = no_bound(rng);
        }
        rows.push((r, l, u));
    }
    let a = DMatrix::from_fn(m, n, |i, j| rows[i].0[j]);
    let bl = DVector::from_fn(m, |i, _| rows[i].1);
    let bu = DVector::from_fn(m, |i, _| rows[i].2);

    let f_scale = match flavour {
        Flavour::Interior => 0.3,
        Flavour::ManyActive => rng.range(5.0, 50.0),
        Flavour::Degenerate => rng.range(1.0, 10.0),
        Flavour::Tight => rng.range(1.0, 5.0),
    };
    let f = DVector::from_fn(n, |_, _| f_scale * rng.normal());
    QpProblem {
        h,
        a,
        socs: Vec::new(),
        data: QpData { f, lb, ub, bl, bu },
    }
}

fn inf_norm(v: &DVector<f64>) -> f64 {
    v.amax()
}

/// KKT residuals of a solution with multipliers (y > 0 at an upper side, < 0 at a lower side).
#[derive(Debug, Default, Clone, Copy)]
struct Kkt {
    stationarity: f64,
    primal: f64,
    complementarity: f64,
}

fn kkt(p: &QpProblem, s: &QpSolution) -> Kkt {
    let x = &s.x;
    let grad = &p.h * x + &p.data.f + &s.y_bounds + p.a.transpose() * &s.y_rows;
    let gscale = 1.0 + inf_norm(&p.data.f) + inf_norm(&(&p.h * x));
    let mut k = Kkt {
        stationarity: inf_norm(&grad) / gscale,
        ..Kkt::default()
    };
    let ax = &p.a * x;
    let mut check = |v: f64, lo: f64, hi: f64, y: f64| {
        let lo_fin = lo > -1e30;
        let hi_fin = hi < 1e30;
        let viol = (if lo_fin { lo - v } else { 0.0 })
            .max(if hi_fin { v - hi } else { 0.0 })
            .max(0.0);
        k.primal = k.primal.max(viol / (1.0 + v.abs()));
        // A multiplier may only be nonzero at a finite bound, with the right sign, and then
        // the constraint must be tight.
        let c = if y > 0.0 {
            if hi_fin {
                y * (hi - v).abs()
            } else {
                y.abs() * 1e6
            }
        } else if y < 0.0 {
            if lo_fin {
                -y * (v - lo).abs()
            } else {
                y.abs() * 1e6
            }
        } else {
            0.0
        };
        k.complementarity = k.complementarity.max(c / gscale);
    };
    for i in 0..p.n() {
        check(x[i], p.data.lb[i], p.data.ub[i], s.y_bounds[i]);
    }
    for j in 0..p.m() {
        check(ax[j], p.data.bl[j], p.data.bu[j], s.y_rows[j]);
    }
    k
}

fn active_set(p: &QpProblem) -> ActiveSetSolver {
    ActiveSetSolver::new(p, ActiveSetSettings::default()).expect("active-set setup")
}

fn clarabel(p: &QpProblem) -> ClarabelSolver {
    ClarabelSolver::new(p, ClarabelSettings::default()).expect("clarabel setup")
}

fn count_active(p: &QpProblem, x: &DVector<f64>) -> usize {
    let tol = 1e-7;
    let ax = &p.a * x;
    let near = |v: f64, b: f64| b.abs() < 1e30 && (v - b).abs() <= tol * (1.0 + b.abs());
    (0..p.n())
        .filter(|&i| near(x[i], p.data.lb[i]) || near(x[i], p.data.ub[i]))
        .count()
        + (0..p.m())
            .filter(|&j| near(ax[j], p.data.bl[j]) || near(ax[j], p.data.bu[j]))
            .count()
}

#[test]
fn backends_agree_on_random_qps() {
    let mut rng = SplitMix64::new(0x5EED_0001);
    let flavours = [
        Flavour::Interior,
        Flavour::ManyActive,
        Flavour::Degenerate,
        Flavour::Tight,
    ];
    let count = 320;
    let mut worst_obj: (f64, usize) = (0.0, 0);
    let mut worst_x: (f64, usize) = (0.0, 0);
    let mut worst_kkt = Kkt::default();
    let mut total_active = 0;
    let mut many_active = 0;
    let mut failures = Vec::new();
    let mut clarabel_inaccurate = 0;
    for t in 0..count {
        let flavour = flavours[t % flavours.len()];
        let n = rng.int(5, 150);
        let m = match rng.int(0, 4) {
            0 => 0,
            1 => rng.int(1, n / 4 + 1),
            _ => rng.int(1, n + n / 2),
        };
        let p = random_qp(&mut rng, n, m, flavour);
        let sa = active_set(&p).solve(&p.data).unwrap();
        let sc = clarabel(&p).solve(&p.data).unwrap();
        let what = format!("QP {t} ({flavour:?}, n={n}, m={m})");
        if sa.status != QpStatus::Optimal {
            failures.push(format!(
                "{what}: active-set {:?} after {} iterations",
                sa.status, sa.iterations
            ));
            continue;
        }
        if !matches!(sc.status, QpStatus::Optimal | QpStatus::Inaccurate) {
            failures.push(format!("{what}: Clarabel {:?}", sc.status));
            continue;
        }
        if sc.status == QpStatus::Inaccurate {
            clarabel_inaccurate += 1;
        }
        let obj_err = (sa.objective - sc.objective).abs() / sa.objective.abs().max(1.0);
        let scale = inf_norm(&sc.x).max(1.0);
        let x_err = inf_norm(&(&sa.x - &sc.x)) / scale;
        let k = kkt(&p, &sa);
        if obj_err > 1e-6 || x_err > 1e-6 {
            failures.push(format!(
                "{what}: objective {} vs {} (rel {obj_err:.1e}), x differs by {x_err:.1e} × scale; \
                 KKT active-set {k:?}, Clarabel ({:?}) {:?}",
                sa.objective, sc.objective, sc.status, kkt(&p, &sc)
            ));
        }
        if !(k.stationarity <= 1e-9 && k.primal <= 1e-8 && k.complementarity <= 1e-8) {
            failures.push(format!("{what}: active-set KKT residuals {k:?}"));
        }
        if obj_err > worst_obj.0 {
            worst_obj = (obj_err, t);
        }
        if x_err > worst_x.0 {
            worst_x = (x_err, t);
        }
        worst_kkt.stationarity = worst_kkt.stationarity.max(k.stationarity);
        worst_kkt.primal = worst_kkt.primal.max(k.primal);
        worst_kkt.complementarity = worst_kkt.complementarity.max(k.complementarity);
        let act = count_active(&p, &sa.x);
        total_active += act;
        if act >= n / 2 {
            many_active += 1;
        }
    }
    println!(
        "{count} random QPs: worst objective rel. diff {:.2e} (QP {}), worst x diff {:.2e} × scale \
         (QP {}), worst active-set KKT {worst_kkt:?}; mean active constraints {:.1}, \
         {many_active} QPs with ≥ n/2 active; Clarabel AlmostSolved on {clarabel_inaccurate}",
        worst_obj.0,
        worst_obj.1,
        worst_x.0,
        worst_x.1,
        total_active as f64 / count as f64
    );
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
    assert!(
        many_active >= count / 5,
        "too few QPs with many active constraints"
    );
}

/// Solves `problems` (same H and A) in order with one solver; returns the solutions.
fn solve_sequence<S: QpSolver>(
    solver: &mut S,
    problems: &[QpProblem],
    cold: bool,
) -> Vec<QpSolution> {
    problems
        .iter()
        .map(|p| {
            if cold {
                solver.reset_warm_start();
            }
            solver.solve(&p.data).unwrap()
        })
        .collect()
}

fn compare_warm_cold(problems: &[QpProblem], label: &str) {
    let mut warm_solver = active_set(&problems[0]);
    let mut cold_solver = active_set(&problems[0]);
    let warm = solve_sequence(&mut warm_solver, problems, false);
    let cold = solve_sequence(&mut cold_solver, problems, true);
    let mut worst: f64 = 0.0;
    for (t, (w, c)) in warm.iter().zip(&cold).enumerate() {
        assert_eq!(w.status, QpStatus::Optimal, "{label} step {t}: warm status");
        assert_eq!(c.status, QpStatus::Optimal, "{label} step {t}: cold status");
        let d = inf_norm(&(&w.x - &c.x)) / inf_norm(&c.x).max(1.0);
        worst = worst.max(d);
        assert!(d <= 1e-8, "{label} step {t}: warm and cold differ by {d:e}");
        assert!((w.objective - c.objective).abs() <= 1e-9 * c.objective.abs().max(1.0));
    }
    let mean =
        |s: &[QpSolution]| s.iter().map(|s| s.iterations as f64).sum::<f64>() / s.len() as f64;
    let (mw, mc) = (mean(&warm[1..]), mean(&cold[1..]));
    println!(
        "{label}: mean iterations warm {mw:.2}, cold {mc:.2}; worst warm/cold x diff {worst:.1e}"
    );
    assert!(
        mw < mc,
        "{label}: warm start needs {mw} iterations on average, cold {mc}"
    );
}

#[test]
fn warm_and_cold_agree_on_mpc_sequence() {
    let cfg = MpcLikeConfig {
        steps: 120,
        ..MpcLikeConfig::default()
    };
    let mut rng = SplitMix64::new(MPC_LIKE_SEED);
    let problems = mpc_like_sequence(&cfg, || rng.normal());
    compare_warm_cold(&problems, "MPC-like sequence");

    // Rare changes of the simple bounds: from step 40 the box shrinks, from step 80 two
    // inputs are pinned to zero (lb = ub, equalities), and at step 100 the box is restored.
    let mut changed = problems.clone();
    for (t, p) in changed.iter_mut().enumerate() {
        if (40..100).contains(&t) {
            for i in 0..120 {
                p.data.ub[i] = 0.06;
            }
        }
        if (80..100).contains(&t) {
            for i in [3, 11] {
                p.data.ub[i] = 0.0;
            }
        }
    }
    compare_warm_cold(&changed, "MPC-like sequence with bound changes");

    // Scaling H and f, or a row and its bounds, changes nothing.
    let p = &problems[7];
    let mut q = p.clone();
    q.h *= 1e4;
    q.data.f *= 1e4;
    for j in 0..q.m() {
        let s = 10f64.powi((j % 7) as i32 - 3);
        q.a.row_mut(j).scale_mut(s);
        for b in [&mut q.data.bl[j], &mut q.data.bu[j]] {
            if b.abs() < 1e30 {
                *b *= s;
            }
        }
    }
    let x = active_set(p).solve(&p.data).unwrap();
    let y = active_set(&q).solve(&q.data).unwrap();
    assert_eq!(y.status, QpStatus::Optimal);
    assert!(
        inf_norm(&(&x.x - &y.x)) <= 1e-9,
        "{:e}",
        inf_norm(&(&x.x - &y.x))
    );
    assert!((y.objective - 1e4 * x.objective).abs() <= 1e-9 * y.objective.abs());

    // The reference agrees along the way.
    let mut solver = active_set(&problems[0]);
    let mut reference = clarabel(&problems[0]);
    for (t, p) in problems.iter().enumerate().step_by(10) {
        let sa = solver.solve(&p.data).unwrap();
        let sc = reference.solve(&p.data).unwrap();
        let scale = inf_norm(&sc.x).max(1.0);
        assert!(
            inf_norm(&(&sa.x - &sc.x)) <= 1e-6 * scale,
            "MPC step {t}: back-ends differ by {:e}; KKT {:?} {:?} {:?} obj {} {}",
            inf_norm(&(&sa.x - &sc.x)),
            kkt(p, &sa),
            kkt(p, &sc),
            sc.status,
            sa.objective,
            sc.objective
        );
        assert!((sa.objective - sc.objective).abs() <= 1e-6 * sc.objective.abs().max(1.0));
    }
}

#[test]
fn warm_and_cold_agree_on_drifting_random_qps() {
    let mut rng = SplitMix64::new(77);
    for (n, m, flavour) in [
        (40, 30, Flavour::ManyActive),
        (120, 80, Flavour::Tight),
        (90, 60, Flavour::Degenerate),
    ] {
        let base = random_qp(&mut rng, n, m, flavour);
        let df = DVector::from_fn(n, |_, _| rng.normal());
        let dg = DVector::from_fn(n, |_, _| rng.normal());
        let amp = inf_norm(&base.data.f).max(1.0);
        let problems: Vec<QpProblem> = (0..60)
            .map(|t| {
                let th = t as f64 * 0.05;
                let mut p = base.clone();
                p.data.f = &base.data.f + (&df * th.sin() + &dg * (1.0 - th.cos())) * (0.3 * amp);
                // Slowly moving row bounds as well (equality rows stay consistent).
                let shift = 0.02 * th.sin();
                for j in 0..m {
                    if p.data.bl[j] != p.data.bu[j] {
                        p.data.bl[j] += shift;
                        p.data.bu[j] += shift;
                    }
                }
                p
            })
            .collect();
        compare_warm_cold(&problems, &format!("{flavour:?} n={n} m={m}"));
    }
}

#[test]
fn infeasible_qps_are_reported_by_both() {
    let mut rng = SplitMix64::new(99);
    for t in 0..20 {
        let n = rng.int(5, 60);
        let m = rng.int(1, n);
        let mut p = random_qp(&mut rng, n, m, Flavour::Interior);
        // Finite box, then one row asking for more than the box can give.
        for i in 0..n {
            p.data.lb[i] = -1.0;
            p.data.ub[i] = 1.0;
        }
        let j = rng.int(0, m - 1);
        let reach: f64 = p.a.row(j).iter().map(|v| v.abs()).sum();
        p.data.bl[j] = reach + 0.5;
        p.data.bu[j] = if t % 2 == 0 { reach + 1.0 } else { INF };
        let sa = active_set(&p).solve(&p.data).unwrap();
        let sc = clarabel(&p).solve(&p.data).unwrap();
        assert_eq!(sa.status, QpStatus::Infeasible, "QP {t}: active-set");
        assert_eq!(sc.status, QpStatus::Infeasible, "QP {t}: Clarabel");
    }

    // Two contradicting equality rows (the same row asking for two values).
    let mut p = random_qp(&mut rng, 20, 5, Flavour::Interior);
    let row = p.a.row(0).clone_owned();
    p.a = DMatrix::from_fn(6, 20, |i, j| if i < 5 { p.a[(i, j)] } else { row[j] });
    p.data.bl = DVector::from_fn(6, |i, _| if i < 5 { p.data.bl[i] } else { 0.0 });
    p.data.bu = DVector::from_fn(6, |i, _| if i < 5 { p.data.bu[i] } else { 0.0 });
    p.data.bl[0] = 1.0;
    p.data.bu[0] = 1.0;
    let mut solver = active_set(&p);
    assert_eq!(solver.solve(&p.data).unwrap().status, QpStatus::Infeasible);
    assert_eq!(
        clarabel(&p).solve(&p.data).unwrap().status,
        QpStatus::Infeasible
    );
    // The same solver recovers when the data become feasible again.
    p.data.bl[5] = 1.0;
    p.data.bu[5] = 1.0;
    let s = solver.solve(&p.data).unwrap();
    assert_eq!(s.status, QpStatus::Optimal);
    let sc = clarabel(&p).solve(&p.data).unwrap();
    assert!(inf_norm(&(&s.x - &sc.x)) <= 1e-6 * inf_norm(&sc.x).max(1.0));
}

fn small_problem() -> QpProblem {
    let h = DMatrix::from_row_slice(3, 3, &[4.0, 1.0, 0.0, 1.0, 3.0, 0.5, 0.0, 0.5, 2.0]);
    let mut p = QpProblem::unconstrained(h, DVector::from_vec(vec![1.0, -2.0, 0.5]));
    p.data.lb = DVector::from_element(3, -1.0);
    p.data.ub = DVector::from_element(3, 1.0);
    p.a = DMatrix::from_row_slice(1, 3, &[1.0, 1.0, 1.0]);
    p.data.bl = DVector::from_vec(vec![-0.5]);
    p.data.bu = DVector::from_vec(vec![0.5]);
    p
}

#[test]
fn bad_input_is_a_named_error() {
    let good = small_problem();
    for setup in [
        |p: &QpProblem| ActiveSetSolver::new(p, Default::default()).map(|_| ()),
        |p: &QpProblem| ClarabelSolver::new(p, Default::default()).map(|_| ()),
    ] {
        setup(&good).unwrap();

        let mut p = good.clone();
        p.h[(2, 2)] = -1.0;
        let e = setup(&p).unwrap_err();
        assert!(
            matches!(e, QpError::NotPositiveDefinite { pivot: 2, .. }),
            "{e}"
        );
        assert!(e.to_string().contains("H is not positive definite"), "{e}");

        let mut p = good.clone();
        p.h[(0, 1)] = 5.0;
        let e = setup(&p).unwrap_err();
        assert!(matches!(e, QpError::NotSymmetric { .. }), "{e}");

        let mut p = good.clone();
        p.data.f = DVector::zeros(4);
        let e = setup(&p).unwrap_err();
        assert_eq!(
            e,
            QpError::DimensionMismatch {
                field: "H",
                what: "rows",
                expected: 4,
                found: 3
            }
        );

        let mut p = good.clone();
        p.data.bu = DVector::zeros(2);
        let e = setup(&p).unwrap_err();
        assert!(
            e.to_string().contains("bu has 2 entries, expected 1"),
            "{e}"
        );

        let mut p = good.clone();
        p.data.lb[1] = 2.0;
        let e = setup(&p).unwrap_err();
        assert!(
            matches!(
                e,
                QpError::InconsistentBounds {
                    lower: "lb",
                    index: 1,
                    ..
                }
            ),
            "{e}"
        );
        assert_eq!(e.to_string(), "lb[1] = 2 exceeds ub[1] = 1");

        let mut p = good.clone();
        p.data.f[2] = f64::NAN;
        let e = setup(&p).unwrap_err();
        assert!(e.to_string().starts_with("f[2] = NaN"), "{e}");

        let mut p = good.clone();
        p.a[(0, 1)] = f64::NAN;
        let e = setup(&p).unwrap_err();
        assert!(e.to_string().starts_with("A[0, 1] = NaN"), "{e}");

        let mut p = good.clone();
        p.data.bl[0] = f64::NAN;
        let e = setup(&p).unwrap_err();
        assert!(e.to_string().starts_with("bl[0] = NaN"), "{e}");
    }

    // The same checks guard every solve.
    let mut s = active_set(&good);
    let mut lb = good.data.lb.clone();
    lb[0] = 3.0;
    let e = s
        .solve(&QpData {
            lb,
            ..good.data.clone()
        })
        .unwrap_err();
    assert!(matches!(
        e,
        QpError::InconsistentBounds {
            lower: "lb",
            index: 0,
            ..
        }
    ));
    let e = s
        .solve(&QpData {
            f: DVector::zeros(2),
            ..good.data.clone()
        })
        .unwrap_err();
    assert!(matches!(e, QpError::DimensionMismatch { field: "f", .. }));

    // Cones are for Clarabel only.
    let mut p = good.clone();
    p.socs.push(SocConstraint {
        g: DMatrix::identity(3, 3),
        h: DVector::zeros(3),
    });
    let e = ActiveSetSolver::new(&p, Default::default()).unwrap_err();
    assert!(
        matches!(e, QpError::ConesNotSupported { count: 1, .. }),
        "{e}"
    );
    ClarabelSolver::new(&p, Default::default()).unwrap();
}

#[test]
fn second_order_cone_on_clarabel() {
    // min ½‖x − (3, 4)‖² s.t. ‖x‖₂ ≤ 1  →  x = (0.6, 0.8).
    let mut p =
        QpProblem::unconstrained(DMatrix::identity(2, 2), DVector::from_vec(vec![-3.0, -4.0]));
    p.socs.push(SocConstraint {
        g: DMatrix::from_row_slice(3, 2, &[0.0, 0.0, 1.0, 0.0, 0.0, 1.0]),
        h: DVector::from_vec(vec![1.0, 0.0, 0.0]),
    });
    let mut s = clarabel(&p);
    let sol = s.solve(&p.data).unwrap();
    assert_eq!(sol.status, QpStatus::Optimal);
    assert!(
        (sol.x[0] - 0.6).abs() < 1e-7 && (sol.x[1] - 0.8).abs() < 1e-7,
        "{}",
        sol.x
    );
    assert!((sol.objective + 4.5).abs() < 1e-7, "{}", sol.objective);

    // With an added bound x₀ ≤ 0.3: x = (0.3, √0.91).
    p.data.ub[0] = 0.3;
    let sol = s.solve(&p.data).unwrap();
    assert_eq!(sol.status, QpStatus::Optimal);
    assert!((sol.x[0] - 0.3).abs() < 1e-7, "{}", sol.x);
    assert!((sol.x[1] - 0.91f64.sqrt()).abs() < 1e-7, "{}", sol.x);
    let expected = 0.5 * ((0.3f64 - 3.0).powi(2) + (0.91f64.sqrt() - 4.0).powi(2)) - 12.5;
    assert!(
        (sol.objective - expected).abs() < 1e-7,
        "{} vs {expected}",
        sol.objective
    );

    // The MPC use: ‖u_i‖₂ ≤ f_max on two 2-vectors of a 4-variable problem.
    let f_max = 0.1;
    let mut p = QpProblem::unconstrained(
        DMatrix::identity(4, 4),
        DVector::from_vec(vec![-1.0, 0.0, 0.0, -0.05]),
    );
    for i in 0..2 {
        let mut g = DMatrix::zeros(3, 4);
        g[(1, 2 * i)] = 1.0;
        g[(2, 2 * i + 1)] = 1.0;
        p.socs.push(SocConstraint {
            g,
            h: DVector::from_vec(vec![f_max, 0.0, 0.0]),
        });
    }
    let sol = clarabel(&p).solve(&p.data).unwrap();
    assert_eq!(sol.status, QpStatus::Optimal);
    let expect = [0.1, 0.0, 0.0, 0.05];
    for (xi, ei) in sol.x.iter().zip(expect) {
        assert!((xi - ei).abs() < 1e-7, "{}", sol.x);
    }
}

#[test]
fn problem_json_round_trips() {
    let mut p = small_problem();
    p.data.ub[2] = 1e30;
    p.data.lb[0] = -1e30;
    let json = serde_json::to_string(&p).unwrap();
    assert!(
        json.starts_with("{\"H\":[[4.0,1.0,0.0],[1.0,3.0,0.5]"),
        "{json}"
    );
    assert!(
        json.contains("\"A\":[[1.0,1.0,1.0]]") && !json.contains("socs"),
        "{json}"
    );
    let back: QpProblem = serde_json::from_str(&json).unwrap();
    assert_eq!(back, p);

    // ±∞ is written as ±1e30 (JSON has no infinity) and means the same.
    let mut q = p.clone();
    q.data.ub[2] = INF;
    let back: QpProblem = serde_json::from_str(&serde_json::to_string(&q).unwrap()).unwrap();
    assert_eq!(back.data.ub[2], 1e30);

    // No general rows; ragged rows are a named error.
    let mut r =
        QpProblem::unconstrained(DMatrix::identity(2, 2), DVector::from_vec(vec![1.0, 2.0]));
    r.socs.push(SocConstraint {
        g: DMatrix::identity(2, 2),
        h: DVector::from_vec(vec![1.0, 0.0]),
    });
    let back: QpProblem = serde_json::from_str(&serde_json::to_string(&r).unwrap()).unwrap();
    assert_eq!(back.a.shape(), (0, 2));
    assert_eq!(back.socs, r.socs);
    let bad = r#"{"H":[[1,0],[0]],"f":[1,2],"lb":[0,0],"ub":[1,1],"A":[],"bl":[],"bu":[]}"#;
    let e = serde_json::from_str::<QpProblem>(bad).unwrap_err();
    assert!(
        e.to_string().contains("H row 1 has 1 entries, expected 2"),
        "{e}"
    );
}

#[test]
fn backends_are_interchangeable_trait_objects() {
    let p = small_problem();
    let mut solvers: Vec<Box<dyn QpSolver>> =
        vec![Box::new(active_set(&p)), Box::new(clarabel(&p))];
    let sols: Vec<QpSolution> = solvers
        .iter_mut()
        .map(|s| s.solve(&p.data).unwrap())
        .collect();
    assert_eq!(solvers[0].name(), "active-set");
    assert_eq!(solvers[1].name(), "clarabel");
    assert!(inf_norm(&(&sols[0].x - &sols[1].x)) < 1e-7);
    for s in &sols {
        let k = kkt(&p, s);
        assert!(
            k.stationarity < 1e-7 && k.primal < 1e-8 && k.complementarity < 1e-7,
            "{k:?}"
        );
    }
}

#[test]
fn clarabel_follows_changes_in_which_bounds_exist() {
    let mut rng = SplitMix64::new(5);
    let p = random_qp(&mut rng, 30, 20, Flavour::Tight);
    let mut sa = active_set(&p);
    let mut sc = clarabel(&p);
    let mut q = p.clone();
    let mut last = DVector::zeros(30);
    for step in 0..6 {
        // Each change keeps the previous solution feasible.
        match step {
            1 => q.data.ub[3] = INF,
            2 => q.data.bl[4] = -1e30,
            3 => {
                let v = (&q.a * &last)[5];
                q.data.bl[5] = v;
                q.data.bu[5] = v;
            }
            4 => {
                q.data.lb[7] = last[7];
                q.data.ub[7] = last[7];
            }
            5 => q = p.clone(),
            _ => {}
        }
        let a = sa.solve(&q.data).unwrap();
        let c = sc.solve(&q.data).unwrap();
        assert_eq!(a.status, QpStatus::Optimal, "step {step}");
        assert_eq!(c.status, QpStatus::Optimal, "step {step}");
        assert!(
            inf_norm(&(&a.x - &c.x)) <= 1e-6 * inf_norm(&c.x).max(1.0),
            "step {step}: {:e}",
            inf_norm(&(&a.x - &c.x))
        );
        last = a.x;
    }
}

#[test]
fn iteration_and_time_caps_and_bad_settings() {
    let mut rng = SplitMix64::new(11);
    let p = random_qp(&mut rng, 60, 40, Flavour::ManyActive);
    let capped = ActiveSetSettings {
        max_iter: 3,
        ..ActiveSetSettings::default()
    };
    let s = ActiveSetSolver::new(&p, capped)
        .unwrap()
        .solve(&p.data)
        .unwrap();
    assert_eq!(s.status, QpStatus::MaxIterations);
    assert_eq!(s.iterations, 3);
    let capped = ClarabelSettings {
        max_iter: 2,
        ..ClarabelSettings::default()
    };
    let s = ClarabelSolver::new(&p, capped)
        .unwrap()
        .solve(&p.data)
        .unwrap();
    assert_eq!(s.status, QpStatus::MaxIterations);

    // Time limits are their own outcome on both back-ends.
    let s = ActiveSetSolver::new(
        &p,
        ActiveSetSettings {
            time_limit: Some(std::time::Duration::from_nanos(1)),
            ..ActiveSetSettings::default()
        },
    )
    .unwrap()
    .solve(&p.data)
    .unwrap();
    assert_eq!(s.status, QpStatus::MaxTime);
    let s = ClarabelSolver::new(
        &p,
        ClarabelSettings {
            time_limit: Some(std::time::Duration::from_nanos(1)),
            ..ClarabelSettings::default()
        },
    )
    .unwrap()
    .solve(&p.data)
    .unwrap();
    assert_eq!(s.status, QpStatus::MaxTime);

    let bad = ActiveSetSettings {
        primal_tol: -1.0,
        ..ActiveSetSettings::default()
    };
    let e = ActiveSetSolver::new(&p, bad).unwrap_err();
    assert_eq!(
        e.to_string(),
        "setting primal_tol = -1 is invalid: must be finite and positive"
    );
    let bad = ClarabelSettings {
        tol: f64::NAN,
        ..ClarabelSettings::default()
    };
    let e = ClarabelSolver::new(&p, bad).unwrap_err();
    assert!(
        matches!(e, QpError::InvalidSetting { field: "tol", .. }),
        "{e}"
    );

    // Settings read from configuration files reject unknown fields.
    let s: ActiveSetSettings = serde_json::from_str(r#"{"primal_tol": 1e-8}"#).unwrap();
    assert_eq!(s.primal_tol, 1e-8);
    assert_eq!(s.max_iter, ActiveSetSettings::default().max_iter);
    assert!(serde_json::from_str::<ActiveSetSettings>(r#"{"primal_tl": 1e-8}"#).is_err());
}

/// An MPC-like QP built to be badly conditioned: input Hessian eigenvalues log-spaced over
/// eight decades (a stiff terminal weight), inputs in [0, 0.1], a few slack variables with a
/// large exact-penalty linear term ρ, and soft rows `a·u ∓ s ≤/≥ ±1` with large entries.
fn ill_conditioned_mpc_like(rng: &mut SplitMix64, rho: f64) -> QpProblem {
    let (nu, ns) = (48, 12);
    let n = nu + ns;
    let q = normal_matrix(nu, nu, &mut || rng.normal()).qr().q();
    let eig = DVector::from_fn(nu, |i, _| 1e1 * 1e8f64.powf(i as f64 / (nu - 1) as f64));
    let huu = &q * DMatrix::from_diagonal(&eig) * q.transpose();
    let huu = (&huu + huu.transpose()) * 0.5;
    let mut h = DMatrix::zeros(n, n);
    h.view_mut((0, 0), (nu, nu)).copy_from(&huu);
    for i in nu..n {
        h[(i, i)] = 2e3;
    }
    // The unconstrained minimiser of the inputs lies well outside the box.
    let z = DVector::from_fn(nu, |_, _| 0.15 * rng.normal());
    let mut f = DVector::from_element(n, rho);
    f.rows_mut(0, nu).copy_from(&(-(&huu * z)));
    let mut a = DMatrix::zeros(2 * ns, n);
    let (mut bl, mut bu) = (
        DVector::from_element(2 * ns, -INF),
        DVector::from_element(2 * ns, INF),
    );
    for j in 0..ns {
        let row = DVector::from_fn(nu, |_, _| 30.0 * rng.normal());
        for (r, side) in [(2 * j, -1.0), (2 * j + 1, 1.0)] {
            a.view_mut((r, 0), (1, nu)).copy_from(&row.transpose());
            a[(r, nu + j)] = side;
        }
        // Windows of half-width 1 around an offset that puts some rows near their bounds.
        let y = rng.range(-1.5, 1.5);
        bu[2 * j] = 1.0 - y;
        bl[2 * j + 1] = -1.0 - y;
    }
    let mut ub = DVector::from_element(n, INF);
    ub.rows_mut(0, nu).fill(0.1);
    QpProblem {
        h,
        a,
        socs: Vec::new(),
        data: QpData {
            f,
            lb: DVector::zeros(n),
            ub,
            bl,
            bu,
        },
    }
}

#[test]
fn backends_agree_on_ill_conditioned_mpc_like_qps() {
    let mut rng = SplitMix64::new(0x5EED_00C0);
    let u_max = 0.1;
    let (mut worst_du, mut worst_obj) = (0.0f64, 0.0f64);
    let (mut worst_kkt_as, mut worst_kkt_cl) = (Kkt::default(), Kkt::default());
    let (mut active_rows, mut not_optimal) = (0, 0);
    for case in 0..24 {
        let rho = if case % 2 == 0 { 1e6 } else { 1e8 };
        let p = ill_conditioned_mpc_like(&mut rng, rho);
        let fast = active_set(&p).solve(&p.data).unwrap();
        let slow = clarabel(&p).solve(&p.data).unwrap();
        for (name, s) in [("active set", &fast), ("Clarabel", &slow)] {
            if s.status != QpStatus::Optimal {
                eprintln!("case {case}: {name} {:?}", s.status);
                not_optimal += 1;
            }
        }
        let du = (fast.x.rows(0, 48) - slow.x.rows(0, 48)).amax();
        let obj = (fast.objective - slow.objective).abs() / slow.objective.abs().max(1.0);
        let (ka, kc) = (kkt(&p, &fast), kkt(&p, &slow));
        eprintln!(
            "case {case}: ρ {rho:.0e} active rows {} du {:.2e} u_max, objective gap {obj:.2e}, \
             KKT active set {ka:?}, Clarabel {kc:?}",
            fast.y_rows.iter().filter(|y| **y != 0.0).count(),
            du / u_max
        );
        active_rows += fast.y_rows.iter().filter(|y| **y != 0.0).count();
        worst_du = worst_du.max(du);
        worst_obj = worst_obj.max(obj);
        for (w, k) in [(&mut worst_kkt_as, ka), (&mut worst_kkt_cl, kc)] {
            w.stationarity = w.stationarity.max(k.stationarity);
            w.primal = w.primal.max(k.primal);
            w.complementarity = w.complementarity.max(k.complementarity);
        }
    }
    eprintln!(
        "worst input gap {:.2e} u_max, objective gap {worst_obj:.2e}; KKT active set \
         {worst_kkt_as:?}, Clarabel {worst_kkt_cl:?}",
        worst_du / u_max
    );
    assert!(active_rows >= 24, "{active_rows}");
    assert_eq!(not_optimal, 0);
    assert!(worst_du <= 1e-6 * u_max, "{worst_du}");
    assert!(worst_obj <= 1e-9, "{worst_obj}");
    for k in [worst_kkt_as, worst_kkt_cl] {
        assert!(k.stationarity <= 1e-9, "{k:?}");
        assert!(k.primal <= 1e-9, "{k:?}");
        assert!(k.complementarity <= 1e-9, "{k:?}");
    }
}

#[test]
fn highs_qp_agrees_with_the_active_set_and_reports_infeasibility() {
    use geokeep_qp::HighsQpSolver;
    let mut rng = SplitMix64::new(MPC_LIKE_SEED);
    let cfg = MpcLikeConfig {
        steps: 40,
        ..MpcLikeConfig::default()
    };
    let problems = mpc_like_sequence(&cfg, || rng.normal());
    let mut reference = active_set(&problems[0]);
    let mut highs = HighsQpSolver::new(&problems[0]).unwrap();
    for (t, p) in problems.iter().enumerate().step_by(5) {
        let sa = reference.solve(&p.data).unwrap();
        let sh = highs.solve(&p.data).unwrap();
        assert_eq!(sh.status, QpStatus::Optimal, "MPC step {t}");
        let k = kkt(p, &sh);
        assert!(
            k.stationarity <= 1e-6 && k.primal <= 1e-7,
            "MPC step {t}: HiGHS KKT {k:?}"
        );
        assert!(
            (sa.objective - sh.objective).abs() <= 1e-7 * sa.objective.abs().max(1.0),
            "MPC step {t}: objectives {} (active set) and {} (HiGHS)",
            sa.objective,
            sh.objective
        );
    }
    // A row asking for more than the box can give.
    let mut rng = SplitMix64::new(5);
    let mut p = random_qp(&mut rng, 20, 6, Flavour::Interior);
    for i in 0..20 {
        p.data.lb[i] = -1.0;
        p.data.ub[i] = 1.0;
    }
    let reach: f64 = p.a.row(2).iter().map(|v| v.abs()).sum();
    p.data.bl[2] = reach + 0.5;
    p.data.bu[2] = INF;
    let s = HighsQpSolver::new(&p).unwrap().solve(&p.data).unwrap();
    assert_eq!(s.status, QpStatus::Infeasible);
    // Cones are refused by name.
    let mut c = small_problem();
    c.socs.push(SocConstraint {
        g: DMatrix::zeros(3, c.n()),
        h: DVector::from_vec(vec![1.0, 0.0, 0.0]),
    });
    let e = HighsQpSolver::new(&c).unwrap_err().to_string();
    assert!(e.contains("highs") && e.contains("cone"), "{e}");
}

/// Solves `p` with the hard-first wrapper and with the plain active set on the soft QP, checks
/// they agree, and returns the hard-first solution.
fn check_hard_first(
    hard: &mut SoftBoundSolver,
    plain: &mut ActiveSetSolver,
    p: &QpProblem,
) -> QpSolution {
    let a = hard.solve(&p.data).unwrap();
    let b = plain.solve(&p.data).unwrap();
    assert_eq!(a.status, QpStatus::Optimal);
    assert_eq!(b.status, QpStatus::Optimal);
    let scale = inf_norm(&b.x).max(1.0);
    let dx = inf_norm(&(&a.x - &b.x)) / scale;
    assert!(dx <= 1e-8, "hard first and soft differ by {dx:e}");
    let dobj = (a.objective - b.objective).abs() / b.objective.abs().max(1.0);
    assert!(dobj <= 1e-9, "objectives differ by {dobj:e}");
    let k = kkt(p, &a);
    assert!(
        k.stationarity <= 1e-9 && k.primal <= 1e-8 && k.complementarity <= 1e-8,
        "{k:?}"
    );
    a
}

#[test]
fn hard_first_is_the_soft_optimum_on_the_closed_loop_mpc_qps() {
    let problems = record_closed_loop(60, &QpMpcConfig::default());
    let first = &problems[0];
    let mut hard = SoftBoundSolver::new(first, ActiveSetSettings::default()).unwrap();
    // The paper's MPC: 5 bounded outputs over 15 steps.
    assert_eq!(hard.pairs().len(), 75);
    let mut plain = active_set(first);
    let mut reference = clarabel(first);
    let mut worst_ipm: f64 = 0.0;
    for p in &problems {
        let a = check_hard_first(&mut hard, &mut plain, p);
        let c = reference.solve(&p.data).unwrap();
        worst_ipm = worst_ipm.max((a.objective - c.objective).abs() / c.objective.abs().max(1.0));
    }
    eprintln!(
        "hard accepted {}, soft solves {}, worst objective gap to Clarabel {worst_ipm:.1e}",
        hard.hard_accepted(),
        hard.soft_solves()
    );
    assert!(hard.hard_accepted() > 0);
    assert!(worst_ipm <= 1e-9, "{worst_ipm:e}");

    // Shifting the working set by one period (the MPC's default) changes the start, not the
    // answer; a malformed shift is a named error.
    let shift = closed_loop_shift(&QpMpcConfig::default());
    let mut shifted = SoftBoundSolver::new(first, ActiveSetSettings::default()).unwrap();
    shifted.set_shift(Some(&shift)).unwrap();
    let mut plain2 = active_set(first);
    let (mut it_shifted, mut it_same) = (0, 0);
    for p in &problems {
        let before = shifted.hard_accepted();
        check_hard_first(&mut shifted, &mut plain2, p);
        assert_eq!(shifted.hard_accepted(), before + 1);
    }
    let mut same = SoftBoundSolver::new(first, ActiveSetSettings::default()).unwrap();
    shifted.reset_warm_start();
    for p in &problems {
        it_shifted += shifted.solve(&p.data).unwrap().iterations;
        it_same += same.solve(&p.data).unwrap().iterations;
    }
    eprintln!("iterations over the sequence: shifted {it_shifted}, same set {it_same}");
    let e = shifted
        .set_shift(Some(&shift[1..]))
        .unwrap_err()
        .to_string();
    assert!(e.contains("shift"), "{e}");
    let mut twice = shift.clone();
    twice[0] = twice[8];
    let e = shifted.set_shift(Some(&twice)).unwrap_err().to_string();
    assert!(e.contains("two constraints"), "{e}");

    // Windows that cannot be kept: the along-track sides of step 1 crossed (the hard QP is
    // infeasible on its face), and the same window moved far outside what one period of
    // thrust reaches (the hard QP's infeasibility is found by the solver).
    let pair = hard.pairs()[0];
    let mut q = problems[30].clone();
    q.data.bu[pair.upper_row] = -1e3;
    let before = hard.soft_solves();
    check_hard_first(&mut hard, &mut plain, &q);
    assert_eq!(hard.soft_solves(), before + 1);
    let mut q = problems[30].clone();
    q.data.bu[pair.upper_row] = -1e3;
    q.data.bl[pair.lower_row] = -1e3 - 0.01;
    let before = hard.soft_solves();
    check_hard_first(&mut hard, &mut plain, &q);
    assert_eq!(hard.soft_solves(), before + 1);
    let s = hard.solve(&q.data).unwrap();
    assert!(s.x.iter().skip(120).any(|v| *v > 1.0), "a slack is used");

    // A penalty below the bounds' multipliers: the hard QP is optimal but not the soft optimum.
    let mut r = problems[30].clone();
    for pr in hard.pairs().to_vec() {
        r.data.f[pr.slack] = 1e-9;
    }
    let before = hard.soft_solves();
    check_hard_first(&mut hard, &mut plain, &r);
    assert_eq!(hard.soft_solves(), before + 1);

    // Two rejections in a row: the next two solves go to the soft QP directly (the same
    // answer), and then the hard QP answers again.
    let (accepted, soft) = (hard.hard_accepted(), hard.soft_solves());
    for p in &problems[31..34] {
        check_hard_first(&mut hard, &mut plain, p);
    }
    assert_eq!(hard.soft_solves(), soft + 2);
    assert_eq!(hard.hard_accepted(), accepted + 1);
}

#[test]
fn hard_first_agrees_on_the_ill_conditioned_regression_set() {
    let mut rng = SplitMix64::new(0x5EED_00C0);
    let mut accepted = 0;
    for case in 0..24 {
        let rho = if case % 2 == 0 { 1e6 } else { 1e8 };
        let p = ill_conditioned_mpc_like(&mut rng, rho);
        let mut hard = SoftBoundSolver::new(&p, ActiveSetSettings::default()).unwrap();
        assert_eq!(hard.pairs().len(), 12, "case {case}");
        let a = hard.solve(&p.data).unwrap();
        let c = clarabel(&p).solve(&p.data).unwrap();
        assert_eq!(a.status, QpStatus::Optimal, "case {case}");
        let obj = (a.objective - c.objective).abs() / c.objective.abs().max(1.0);
        assert!(obj <= 1e-9, "case {case}: {obj:e}");
        let k = kkt(&p, &a);
        assert!(
            k.stationarity <= 1e-9 && k.primal <= 1e-9,
            "case {case}: {k:?}"
        );
        accepted += hard.hard_accepted();
    }
    eprintln!("hard QP accepted in {accepted} of 24");
}

#[test]
fn hard_first_without_soft_bounds_is_the_plain_solver() {
    let p = small_problem();
    let mut hard = SoftBoundSolver::new(&p, ActiveSetSettings::default()).unwrap();
    assert!(hard.pairs().is_empty());
    let a = hard.solve(&p.data).unwrap();
    let b = active_set(&p).solve(&p.data).unwrap();
    assert_eq!(a.status, b.status);
    assert!(inf_norm(&(&a.x - &b.x)) <= 1e-12);
    assert_eq!(hard.soft_solves(), 1);
}
