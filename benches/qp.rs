//! QP back-end benches on a closed-loop MPC sequence: the MPC's default back-end (the active set
//! on the slack-free QP first, `SoftBoundSolver`) warm, cold and with its working set shifted
//! by one period, the active set on the soft QP warm and cold, and the peers Clarabel (interior
//! point) and HiGHS (its QP solver, rebuilt per solve: the `highs` crate's model cannot be
//! re-solved with new row bounds), and the stage-wise interior point (`riccati`); the growth of
//! every back-end's solve time with the horizon N ∈ {5, 15, 30, 60, 120} at the paper's 3600 s
//! period and at 900 s (`qp/growth`), with the fitted exponents printed; and the dense kernels
//! of the Riccati recursion and of the condensing, nalgebra against faer
//! (`qp/riccati_kernels`).
//!
//! By default the sequence is 200 QPs recorded from the paper's MPC (horizon 15: 120 inputs in
//! [0, 0.1] N plus 75 output slacks, 150 soft rows) run in closed loop on the linear model with
//! the forecast forcing (`qp_mpc::testing::record_closed_loop`). `GEOKEEP_QP_SEQUENCE=synthetic`
//! uses the synthetic condensed MPC of `qp::testing::mpc_like_sequence` instead, and any other
//! value names a JSON file holding an array of `QpProblem`s with the same H and A. Solves run in
//! ping-pong order (0, 1, …, N−1, N−2, …, 1, …) so consecutive QPs are always neighbours of the
//! sequence, as in closed loop.
//!
//! Besides criterion's estimates (time per solve), a first pass times every solve of the
//! sequence once and prints the median, p90, p99 and max per back-end. The growth pass writes
//! its medians to `target/criterion/qp-growth.csv`
//! (`period_s,backend,horizon,variables,rows,median_us,p99_us`) and draws
//! `target/criterion/qp-growth.svg` (`docs/perf/qp-growth.svg` is a copy).

mod common;

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use geokeep_controllers::qp_mpc::testing::{
    closed_loop_shift, closed_loop_stage, closed_loop_stage_at, record_closed_loop,
    record_closed_loop_at,
};
use geokeep_controllers::qp_mpc::QpMpcConfig;
use geokeep_model::rng::SplitMix64;
use geokeep_qp::testing::{mpc_like_sequence, MpcLikeConfig, MPC_LIKE_SEED};
use geokeep_qp::{
    ActiveSetSolver, ClarabelSolver, HighsQpSolver, QpProblem, QpSolution, QpSolver, QpStatus,
    SoftBoundSolver, StagewiseSolver,
};

/// Closed-loop periods recorded for the default sequence.
const RECORDED_STEPS: usize = 200;

/// The QPs to benchmark (same H and A throughout).
fn sequence() -> Vec<QpProblem> {
    match std::env::var("GEOKEEP_QP_SEQUENCE") {
        Ok(name) if name == "synthetic" => {
            let mut rng = SplitMix64::new(MPC_LIKE_SEED);
            mpc_like_sequence(&MpcLikeConfig::default(), || rng.normal())
        }
        Ok(path) => {
            let text = std::fs::read_to_string(&path)
                .unwrap_or_else(|e| panic!("GEOKEEP_QP_SEQUENCE={path}: {e}"));
            serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"))
        }
        Err(_) => record_closed_loop(RECORDED_STEPS, &QpMpcConfig::default()),
    }
}

/// 0, 1, …, N−1, N−2, …, 1 (then repeats).
fn ping_pong(n: usize) -> Vec<usize> {
    (0..n).chain((1..n.saturating_sub(1)).rev()).collect()
}

#[derive(Clone, Copy)]
enum Mode {
    Warm,
    Cold,
}

/// Solves the next QP of `order` (cycling); `Cold` forgets the warm start first.
struct Runner<'a, S> {
    solver: S,
    problems: &'a [QpProblem],
    order: Vec<usize>,
    next: usize,
    mode: Mode,
}

impl<'a, S: QpSolver> Runner<'a, S> {
    fn new(solver: S, problems: &'a [QpProblem], mode: Mode) -> Self {
        Runner {
            solver,
            problems,
            order: ping_pong(problems.len()),
            next: 0,
            mode,
        }
    }

    /// Forward order 0, 1, …, N−1 (then repeats), as the receding horizon moves: the order a
    /// solver that shifts its working set by one step needs.
    fn forward(solver: S, problems: &'a [QpProblem]) -> Self {
        Runner {
            order: (0..problems.len()).collect(),
            ..Self::new(solver, problems, Mode::Warm)
        }
    }

    fn step(&mut self) -> QpSolution {
        let p = &self.problems[self.order[self.next]];
        self.next = (self.next + 1) % self.order.len();
        if let Mode::Cold = self.mode {
            self.solver.reset_warm_start();
        }
        self.solver.solve(&p.data).expect("valid QP")
    }
}

fn percentile(sorted: &[Duration], q: f64) -> Duration {
    let i = ((sorted.len() - 1) as f64 * q).round() as usize;
    sorted[i]
}

/// Times each solve of one pass (after one untimed pass to warm caches and the working set);
/// prints and returns the median and p99.
fn per_solve_stats<S: QpSolver>(label: &str, runner: &mut Runner<'_, S>) -> (Duration, Duration) {
    let passes = runner.order.len();
    for _ in 0..passes {
        runner.step();
    }
    let mut times = Vec::with_capacity(passes);
    let mut iters = 0usize;
    let mut not_optimal = 0usize;
    for _ in 0..passes {
        let s = runner.step();
        times.push(s.solve_time);
        iters += s.iterations;
        if s.status != QpStatus::Optimal {
            not_optimal += 1;
        }
    }
    times.sort();
    let us = |d: Duration| d.as_secs_f64() * 1e6;
    println!(
        "{label:<18} median {:>9.1} µs  p90 {:>9.1} µs  p99 {:>9.1} µs  max {:>9.1} µs  \
         mean iterations {:>6.1}  not optimal {not_optimal}/{passes}",
        us(percentile(&times, 0.5)),
        us(percentile(&times, 0.9)),
        us(percentile(&times, 0.99)),
        us(*times.last().unwrap()),
        iters as f64 / passes as f64,
    );
    (percentile(&times, 0.5), percentile(&times, 0.99))
}

/// The observed exponent of y ∝ x^p (least squares on the logs).
fn exponent(points: &[(f64, f64)]) -> f64 {
    geokeep_report::plot::power_law_exponent(points).unwrap_or(f64::NAN)
}

/// Horizons of the growth pass.
const GROWTH_HORIZONS: [usize; 5] = [5, 15, 30, 60, 120];
/// Control periods of the growth pass: the paper's and the 900 s of the long-horizon studies.
const GROWTH_PERIODS: [f64; 2] = [3600.0, 900.0];
/// Closed-loop periods recorded per horizon for the growth pass.
const GROWTH_STEPS: usize = 48;
/// Of them, how many the slow reference back-ends (Clarabel, HiGHS) solve, and up to which
/// horizon (their dense forms take seconds a solve beyond it).
const GROWTH_STEPS_SLOW: usize = 4;
const SLOW_MAX_HORIZON: usize = 60;

/// One back-end's points of the growth pass: (N, median µs, p99 µs) per horizon.
struct Growth {
    label: &'static str,
    period: f64,
    points: Vec<(f64, f64, f64)>,
}

fn qp_growth(c: &mut Criterion) {
    let mut group = c.benchmark_group("qp/growth");
    let mut curves: Vec<Growth> = Vec::new();
    let mut csv = String::from("period_s,backend,horizon,variables,rows,median_us,p99_us\n");
    let us = |d: Duration| d.as_secs_f64() * 1e6;
    for period in GROWTH_PERIODS {
        println!(
            "Solve time against the horizon at a {period} s period ({GROWTH_STEPS} recorded QPs \
             each; Clarabel and HiGHS on {GROWTH_STEPS_SLOW}, up to N = {SLOW_MAX_HORIZON}):"
        );
        let mut here: Vec<Growth> = [
            "hard-first warm",
            "active-set warm",
            "riccati",
            "clarabel",
            "highs",
        ]
        .into_iter()
        .map(|label| Growth {
            label,
            period,
            points: Vec::new(),
        })
        .collect();
        for n in GROWTH_HORIZONS {
            let config = QpMpcConfig {
                horizon: n,
                ..QpMpcConfig::default()
            };
            let problems = record_closed_loop_at(GROWTH_STEPS, &config, period);
            let stage = closed_loop_stage_at(&config, period);
            let first = &problems[0];
            let slow = &problems[..GROWTH_STEPS_SLOW];
            let mut stats = Vec::new();
            let hf = || SoftBoundSolver::new(first, Default::default()).expect("setup");
            let ric = || StagewiseSolver::new(&stage, Default::default()).expect("setup");
            let label = |b: &str| format!("N = {n:>3} {b}");
            stats.push(per_solve_stats(
                &label("hard-first"),
                &mut Runner::new(hf(), &problems, Mode::Warm),
            ));
            stats.push(per_solve_stats(
                &label("active set"),
                &mut Runner::new(
                    ActiveSetSolver::new(first, Default::default()).expect("setup"),
                    &problems,
                    Mode::Warm,
                ),
            ));
            stats.push(per_solve_stats(
                &label("riccati"),
                &mut Runner::new(ric(), &problems, Mode::Warm),
            ));
            if n <= SLOW_MAX_HORIZON {
                stats.push(per_solve_stats(
                    &label("clarabel"),
                    &mut Runner::new(
                        ClarabelSolver::new(first, Default::default()).expect("setup"),
                        slow,
                        Mode::Warm,
                    ),
                ));
                stats.push(per_solve_stats(
                    &label("highs"),
                    &mut Runner::new(HighsQpSolver::new(first).expect("setup"), slow, Mode::Warm),
                ));
            }
            for (g, (median, p99)) in here.iter_mut().zip(stats) {
                g.points.push((n as f64, us(median), us(p99)));
                csv.push_str(&format!(
                    "{period},{},{n},{},{},{:.2},{:.2}\n",
                    g.label,
                    first.n(),
                    first.m(),
                    us(median),
                    us(p99)
                ));
            }
            if period == GROWTH_PERIODS[0] {
                let mut warm = Runner::new(hf(), &problems, Mode::Warm);
                group.bench_function(format!("hard_first_warm_n{n}"), |b| {
                    b.iter(|| black_box(warm.step()))
                });
                let mut r = Runner::new(ric(), &problems, Mode::Warm);
                group.bench_function(format!("riccati_n{n}"), |b| b.iter(|| black_box(r.step())));
            }
        }
        for g in &here {
            let pts: Vec<(f64, f64)> = g.points.iter().map(|p| (p.0, p.1)).collect();
            let from15: Vec<(f64, f64)> = pts.iter().copied().filter(|p| p.0 >= 15.0).collect();
            println!(
                "{:<16} observed exponent of the median against N: {:.2} (N = 5 … 120), {:.2} \
                 (N = 15 … 120)",
                g.label,
                exponent(&pts),
                exponent(&from15)
            );
        }
        curves.extend(here);
    }
    group.finish();
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target"));
    let dir = target.join("criterion");
    if std::fs::create_dir_all(&dir).is_ok() {
        let _ = std::fs::write(dir.join("qp-growth.csv"), csv);
        let _ = growth_figure(&dir.join("qp-growth.svg"), &curves);
    }
}

/// The growth figure: one panel per control period, log₁₀ of each back-end's median against
/// log₁₀ N, each labelled with its exponent from N = 15 to 120.
fn growth_figure(
    path: &std::path::Path,
    curves: &[Growth],
) -> Result<usize, geokeep_report::plot::PlotError> {
    use geokeep_report::plot::{padded_range, render, Curve, Panel, Style};
    let mut panels = Vec::new();
    for period in GROWTH_PERIODS {
        let mut panel = Panel::new(
            &format!("Solve time against the horizon, {period} s period"),
            "log10 N (horizon, steps)",
            "log10 median solve time (µs)",
            padded_range(GROWTH_HORIZONS.iter().map(|&n| (n as f64).log10())),
        );
        for (colour, g) in curves.iter().filter(|g| g.period == period).enumerate() {
            let pts: Vec<(f64, f64)> = g.points.iter().map(|p| (p.0, p.1)).collect();
            let from15: Vec<(f64, f64)> = pts.iter().copied().filter(|p| p.0 >= 15.0).collect();
            let logs = pts.iter().map(|&(x, y)| (x.log10(), y.log10())).collect();
            panel.curves.push(
                Curve::new(
                    format!("{} (N^{:.2} from N = 15)", g.label, exponent(&from15)),
                    colour,
                    logs,
                )
                .styled(Style::LineAndPoints),
            );
        }
        panels.push(panel);
    }
    render(
        path,
        "QP growth (closed-loop MPC QPs, every back-end)",
        &panels,
        2,
        420,
    )
}

/// The dense kernels of the Riccati recursion at the paper's sizes (n_x = 21, n_u = 8) and of
/// the condensing (Γᵀ Q̄ Γ at N = 15 and 60), nalgebra against faer.
fn riccati_kernels(c: &mut Criterion) {
    use faer::linalg::matmul::matmul;
    use faer::{Accum, Mat, Par};
    use nalgebra::{DMatrix, SMatrix};
    let stage = closed_loop_stage_at(&QpMpcConfig::default(), 3600.0);
    let (nx, nu) = (stage.nx(), stage.nu());
    let a = stage.a.clone();
    let b = stage.b.clone();
    let p = &stage.q[stage.horizon() - 1];
    let mut group = c.benchmark_group("qp/riccati_kernels");
    // P A and Aᵀ (P A).
    group.bench_function("at_p_a_nalgebra_dynamic", |bch| {
        bch.iter(|| black_box(a.transpose() * (black_box(p) * &a)))
    });
    let (as_, ps) = (
        SMatrix::<f64, 21, 21>::from_column_slice(a.as_slice()),
        SMatrix::<f64, 21, 21>::from_column_slice(p.as_slice()),
    );
    group.bench_function("at_p_a_nalgebra_static", |bch| {
        bch.iter(|| black_box(as_.tr_mul(&(black_box(ps) * as_))))
    });
    let af = Mat::<f64>::from_fn(nx, nx, |i, j| a[(i, j)]);
    let pf = Mat::<f64>::from_fn(nx, nx, |i, j| p[(i, j)]);
    let bf = Mat::<f64>::from_fn(nx, nu, |i, j| b[(i, j)]);
    let (mut pa, mut out) = (Mat::<f64>::zeros(nx, nx), Mat::<f64>::zeros(nx, nx));
    group.bench_function("at_p_a_faer", |bch| {
        bch.iter(|| {
            matmul(&mut pa, Accum::Replace, black_box(&pf), &af, 1.0, Par::Seq);
            matmul(&mut out, Accum::Replace, af.transpose(), &pa, 1.0, Par::Seq);
            black_box(&out);
        })
    });
    // P B and Bᵀ (P B).
    group.bench_function("bt_p_b_nalgebra_dynamic", |bch| {
        bch.iter(|| black_box(b.transpose() * (black_box(p) * &b)))
    });
    let (mut pb, mut ruu) = (Mat::<f64>::zeros(nx, nu), Mat::<f64>::zeros(nu, nu));
    group.bench_function("bt_p_b_faer", |bch| {
        bch.iter(|| {
            matmul(&mut pb, Accum::Replace, black_box(&pf), &bf, 1.0, Par::Seq);
            matmul(&mut ruu, Accum::Replace, bf.transpose(), &pb, 1.0, Par::Seq);
            black_box(&ruu);
        })
    });
    // The condensed Hessian's product Γᵀ (Q̄ Γ).
    for n in [15, 60] {
        let config = QpMpcConfig {
            horizon: n,
            ..QpMpcConfig::default()
        };
        let st = closed_loop_stage_at(&config, 3600.0);
        let gamma = st.prediction_matrix();
        let qg = {
            let mut m = DMatrix::<f64>::zeros(nx * n, nu * n);
            for k in 0..n {
                m.rows_mut(nx * k, nx)
                    .copy_from(&(&st.q[k] * gamma.rows(nx * k, nx)));
            }
            m
        };
        group.bench_function(format!("condensing_n{n}_nalgebra"), |bch| {
            bch.iter(|| black_box(gamma.transpose() * black_box(&qg)))
        });
        let gf = Mat::<f64>::from_fn(gamma.nrows(), gamma.ncols(), |i, j| gamma[(i, j)]);
        let qgf = Mat::<f64>::from_fn(qg.nrows(), qg.ncols(), |i, j| qg[(i, j)]);
        let mut h = Mat::<f64>::zeros(nu * n, nu * n);
        group.bench_function(format!("condensing_n{n}_faer"), |bch| {
            bch.iter(|| {
                matmul(
                    &mut h,
                    Accum::Replace,
                    gf.transpose(),
                    black_box(&qgf),
                    1.0,
                    Par::Seq,
                );
                black_box(&h);
            })
        });
    }
    // The DARE of the terminal weight, once per run (nalgebra).
    let q = &stage.q[0];
    group.bench_function("dare_nalgebra", |bch| {
        bch.iter(|| {
            black_box(
                geokeep_controllers::riccati::dare_with(
                    &a,
                    &b,
                    black_box(q),
                    &stage.r,
                    &Default::default(),
                )
                .ok(),
            )
        })
    });
    group.finish();
}

fn qp_backends(c: &mut Criterion) {
    let problems = sequence();
    let first = &problems[0];
    let (n, m) = (first.n(), first.m());
    let setup_as = || ActiveSetSolver::new(first, Default::default()).expect("active-set setup");
    let setup_hf = || SoftBoundSolver::new(first, Default::default()).expect("hard-first setup");
    let setup_cl = || ClarabelSolver::new(first, Default::default()).expect("clarabel setup");
    let setup_hi = || HighsQpSolver::new(first).expect("highs setup");

    println!(
        "QP sequence: {} problems, n = {n}, m = {m} (solve_time per solve, one pass)",
        problems.len()
    );
    // The shift of the recorded MPC's constraints by one period (the default sequence only).
    let shift = std::env::var_os("GEOKEEP_QP_SEQUENCE")
        .is_none()
        .then(|| closed_loop_shift(&QpMpcConfig::default()));
    let setup_shifted = || {
        let mut s = setup_hf();
        s.set_shift(shift.as_deref())
            .expect("shift of the recorded MPC");
        s
    };
    let mut hard_first = Runner::new(setup_hf(), &problems, Mode::Warm);
    per_solve_stats("hard-first warm", &mut hard_first);
    println!(
        "{:<18} the hard QP answered {} of {} solves",
        "",
        hard_first.solver.hard_accepted(),
        hard_first.solver.hard_accepted() + hard_first.solver.soft_solves()
    );
    if shift.is_some() {
        per_solve_stats(
            "hard-first shifted",
            &mut Runner::forward(setup_shifted(), &problems),
        );
        per_solve_stats(
            "hard-first forward",
            &mut Runner::forward(setup_hf(), &problems),
        );
    }
    per_solve_stats(
        "hard-first cold",
        &mut Runner::new(setup_hf(), &problems, Mode::Cold),
    );
    per_solve_stats(
        "active-set warm",
        &mut Runner::new(setup_as(), &problems, Mode::Warm),
    );
    per_solve_stats(
        "active-set cold",
        &mut Runner::new(setup_as(), &problems, Mode::Cold),
    );
    per_solve_stats(
        "clarabel",
        &mut Runner::new(setup_cl(), &problems, Mode::Warm),
    );
    per_solve_stats("highs", &mut Runner::new(setup_hi(), &problems, Mode::Warm));
    // The stage-wise back-end needs the MPC's stage-wise form (the default sequence only).
    let stage = shift
        .is_some()
        .then(|| closed_loop_stage(&QpMpcConfig::default()));
    let setup_ric = || {
        stage
            .as_ref()
            .map(|s| StagewiseSolver::new(s, Default::default()).expect("riccati setup"))
    };
    if let Some(r) = setup_ric() {
        per_solve_stats("riccati", &mut Runner::new(r, &problems, Mode::Warm));
    }

    let mut group = c.benchmark_group(format!("qp/mpc_n{n}_m{m}"));
    let mut hf = Runner::new(setup_hf(), &problems, Mode::Warm);
    group.bench_function("hard_first_warm", |b| b.iter(|| black_box(hf.step())));
    if shift.is_some() {
        let mut hfs = Runner::forward(setup_shifted(), &problems);
        group.bench_function("hard_first_shifted", |b| b.iter(|| black_box(hfs.step())));
    }
    let mut hfc = Runner::new(setup_hf(), &problems, Mode::Cold);
    group.bench_function("hard_first_cold", |b| b.iter(|| black_box(hfc.step())));
    let mut warm = Runner::new(setup_as(), &problems, Mode::Warm);
    group.bench_function("active_set_warm", |b| b.iter(|| black_box(warm.step())));
    let mut cold = Runner::new(setup_as(), &problems, Mode::Cold);
    group.bench_function("active_set_cold", |b| b.iter(|| black_box(cold.step())));
    let mut cl = Runner::new(setup_cl(), &problems, Mode::Warm);
    group.bench_function("clarabel", |b| b.iter(|| black_box(cl.step())));
    let mut hi = Runner::new(setup_hi(), &problems, Mode::Warm);
    group.bench_function("highs", |b| b.iter(|| black_box(hi.step())));
    if let Some(r) = setup_ric() {
        let mut ric = Runner::new(r, &problems, Mode::Warm);
        group.bench_function("riccati", |b| b.iter(|| black_box(ric.step())));
        group.bench_function("riccati_setup", |b| b.iter(|| black_box(setup_ric())));
    }
    group.bench_function("active_set_setup", |b| b.iter(|| black_box(setup_as())));
    group.bench_function("hard_first_setup", |b| b.iter(|| black_box(setup_hf())));
    group.finish();
}

criterion_group! {
    name = benches;
    config = common::criterion();
    targets = qp_backends, qp_growth, riccati_kernels
}
criterion_main!(benches);
