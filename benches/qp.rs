//! QP back-end benches on a closed-loop MPC sequence: the MPC's default back-end (the active set
//! on the slack-free QP first, `SoftBoundSolver`) warm, cold and with its working set shifted
//! by one period, the active set on the soft QP warm and cold, and the peers Clarabel (interior
//! point) and HiGHS (its QP solver, rebuilt per solve: the `highs` crate's model cannot be
//! re-solved with new row bounds); and the growth of the default back-end's warm solve time with
//! the horizon N ∈ {5, 10, 15, 30, 60} (`qp/growth`), with the fitted exponent printed.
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
//! its medians to `target/criterion/qp-growth.csv` (`horizon,variables,rows,median_us,p99_us`).

mod common;

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use geokeep_controllers::qp_mpc::testing::{closed_loop_shift, record_closed_loop};
use geokeep_controllers::qp_mpc::QpMpcConfig;
use geokeep_qp::testing::{mpc_like_sequence, MpcLikeConfig};
use geokeep_qp::{
    ActiveSetSolver, ClarabelSolver, HighsQpSolver, QpProblem, QpSolution, QpSolver, QpStatus,
    SoftBoundSolver,
};

/// Closed-loop periods recorded for the default sequence.
const RECORDED_STEPS: usize = 200;

/// The QPs to benchmark (same H and A throughout).
fn sequence() -> Vec<QpProblem> {
    match std::env::var("GEOKEEP_QP_SEQUENCE") {
        Ok(name) if name == "synthetic" => mpc_like_sequence(&MpcLikeConfig::default()),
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
    geokeep_experiments::plot::power_law_exponent(points).unwrap_or(f64::NAN)
}

/// Horizons of the growth pass.
const GROWTH_HORIZONS: [usize; 5] = [5, 10, 15, 30, 60];
/// Closed-loop periods recorded per horizon for the growth pass.
const GROWTH_STEPS: usize = 96;

fn qp_growth(c: &mut Criterion) {
    let mut group = c.benchmark_group("qp/growth");
    let mut points = Vec::new();
    let mut csv = String::from("horizon,variables,rows,median_us,p99_us\n");
    println!(
        "Warm hard-first active-set solve time against the horizon ({GROWTH_STEPS} recorded QPs \
         each):"
    );
    for n in GROWTH_HORIZONS {
        let config = QpMpcConfig {
            horizon: n,
            ..QpMpcConfig::default()
        };
        let problems = record_closed_loop(GROWTH_STEPS, &config);
        let first = &problems[0];
        // The MPC's back-end: the soft QP solved hard first.
        let solver = || SoftBoundSolver::new(first, Default::default()).expect("setup");
        let mut runner = Runner::new(solver(), &problems, Mode::Warm);
        let (median, p99) = per_solve_stats(&format!("N = {n:>2}"), &mut runner);
        let (hard, soft) = (runner.solver.hard_accepted(), runner.solver.soft_solves());
        println!(
            "{:<18} the hard QP answered {hard} of {} solves",
            "",
            hard + soft
        );
        let us = |d: Duration| d.as_secs_f64() * 1e6;
        points.push((n as f64, us(median)));
        csv.push_str(&format!(
            "{n},{},{},{:.2},{:.2}\n",
            first.n(),
            first.m(),
            us(median),
            us(p99)
        ));
        let mut warm = Runner::new(solver(), &problems, Mode::Warm);
        group.bench_function(format!("hard_first_warm_n{n}"), |b| {
            b.iter(|| black_box(warm.step()))
        });
    }
    group.finish();
    println!(
        "observed exponent of the median against N: {:.2} (N = 5 … 60), {:.2} (N = 15 … 60)",
        exponent(&points),
        exponent(&points[2..])
    );
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target"));
    let dir = target.join("criterion");
    if std::fs::create_dir_all(&dir).is_ok() {
        let _ = std::fs::write(dir.join("qp-growth.csv"), csv);
        let _ = growth_figure(&dir.join("qp-growth.svg"), &points);
    }
}

/// The growth figure: log₁₀ of the median against log₁₀ N, with the least-squares line.
fn growth_figure(
    path: &std::path::Path,
    points: &[(f64, f64)],
) -> Result<usize, geokeep_experiments::plot::PlotError> {
    use geokeep_experiments::plot::{padded_range, render, Curve, Panel, Style};
    let logs: Vec<(f64, f64)> = points
        .iter()
        .map(|&(x, y)| (x.log10(), y.log10()))
        .collect();
    let p = exponent(points);
    let n = logs.len() as f64;
    let (mx, my) = (
        logs.iter().map(|q| q.0).sum::<f64>() / n,
        logs.iter().map(|q| q.1).sum::<f64>() / n,
    );
    let fit: Vec<(f64, f64)> = logs.iter().map(|&(x, _)| (x, my + p * (x - mx))).collect();
    let mut panel = Panel::new(
        "Warm solve time against the horizon (active set, hard first)",
        "log10 N (horizon, steps)",
        "log10 median solve time (µs)",
        padded_range(logs.iter().map(|q| q.0)),
    );
    panel
        .curves
        .push(Curve::new("measured median", 0, logs).styled(Style::LineAndPoints));
    panel
        .curves
        .push(Curve::new(format!("fit: time ∝ N^{p:.2}"), 1, fit).styled(Style::Line));
    render(path, "QP growth (closed-loop MPC QPs)", &[panel], 1, 420)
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
    group.bench_function("active_set_setup", |b| b.iter(|| black_box(setup_as())));
    group.bench_function("hard_first_setup", |b| b.iter(|| black_box(setup_hf())));
    group.finish();
}

criterion_group! {
    name = benches;
    config = common::criterion();
    targets = qp_backends, qp_growth
}
criterion_main!(benches);
