//! `batch`: weighted least squares (Gauss–Newton) over the arc for the orbit at the
//! solve-for epoch, the SRP scale and each station's range bias.
//!
//! The orbit is integrated backwards from the epoch through the arc with the truth's RK4 at
//! its orbit step (at most `orbit_step`, stopping at every switch time of the executed
//! firings; the thrust is the body-frame force of the firings turned by the nominal
//! attitude), and the measurements are predicted from its cubic Hermite interpolant with the
//! model of [`super::tracking::model_measurement`]. The partials are forward differences of
//! the same propagation at a coarser step ([`Batch::jacobian_step_s`]): the residuals use
//! the accurate one, so the iteration converges to the same solution. The a priori (SRP
//! scale 1 ± [`Batch::srp_sigma`], biases 0 ± `range_bias_sigma_m`) is in the normal
//! equations, whose inverse is the covariance.

use super::registry::RegisteredOd;
use super::tracking::{hermite, model_measurement, wrap_angle, Measurement, Site};
use super::{OdError, OdProblem, OdSolution, OrbitDetermination};
use geokeep_model::forces::PerturbationTimeTerms;
use geokeep_model::truth::{Firing, TruthModel};
use nalgebra::{DMatrix, DVector, Vector3};

/// Weighted least squares over the arc.
#[derive(Debug, Clone, PartialEq)]
pub struct Batch {
    /// Most Gauss–Newton iterations.
    pub max_iterations: usize,
    /// Convergence: the position correction below this (m), and the velocity correction
    /// below `tolerance_m × 10⁻⁴ /s` (or the whole correction below 10⁻⁴ of its σ).
    pub tolerance_m: f64,
    /// Integration step of the propagations the partials are taken from (s).
    pub jacobian_step_s: f64,
    /// A priori 1σ of the SRP scale.
    pub srp_sigma: f64,
}

impl Default for Batch {
    fn default() -> Self {
        Self {
            max_iterations: 10,
            tolerance_m: 1e-4,
            jacobian_step_s: 300.0,
            srp_sigma: 0.1,
        }
    }
}

impl RegisteredOd for Batch {
    const NAME: &'static str = "batch";
    const HELP: &'static str =
        "weighted least squares over the arc: orbit at the epoch, SRP scale, range biases";
    fn create() -> Self {
        Self::default()
    }
}

/// The time-only quantities of an integration grid, from the epoch backwards.
struct Grid {
    /// Node times, decreasing.
    t: Vec<f64>,
    /// Perturbation terms at the nodes.
    node: Vec<PerturbationTimeTerms>,
    /// Perturbation terms at the midpoints of the steps.
    mid: Vec<PerturbationTimeTerms>,
    /// Thrust acceleration (g) at each step's start, midpoint and end.
    thrust: Vec<[Vector3<f64>; 3]>,
}

impl Grid {
    /// The grid over `[t_start, t_epoch]` with steps of at most `max_step`, stopping at the
    /// switch times of `firings`.
    fn new(
        truth: &TruthModel,
        t_start: f64,
        t_epoch: f64,
        max_step: f64,
        firings: &[Firing],
    ) -> Self {
        let mut breaks = vec![t_start, t_epoch];
        for f in firings {
            for tb in [f.t_on, f.t_off] {
                if tb > t_start && tb < t_epoch {
                    breaks.push(tb);
                }
            }
        }
        breaks.sort_by(|a, b| b.total_cmp(a));
        breaks.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        let terms = |t: f64| truth.time_context(t).terms;
        let thrust_g = |force_p: &Vector3<f64>, t: f64| {
            if force_p.iter().all(|&x| x == 0.0) {
                Vector3::zeros()
            } else {
                truth.nominal.c_dg(t).tr_mul(force_p) / truth.mass
            }
        };
        let mut g = Self {
            t: vec![t_epoch],
            node: vec![terms(t_epoch)],
            mid: Vec::new(),
            thrust: Vec::new(),
        };
        for seg in breaks.windows(2) {
            let (b, a) = (seg[0], seg[1]);
            let len = b - a;
            if len <= 0.0 {
                continue;
            }
            let force = truth.thrust_at(firings, 0.5 * (a + b)).force_p;
            let n = (len / max_step - 1e-9).ceil().max(1.0) as usize;
            let h = len / n as f64;
            for k in 0..n {
                let ts = b - k as f64 * h;
                let te = if k + 1 == n {
                    a
                } else {
                    b - (k + 1) as f64 * h
                };
                let tm = 0.5 * (ts + te);
                g.t.push(te);
                g.node.push(terms(te));
                g.mid.push(terms(tm));
                g.thrust.push([
                    thrust_g(&force, ts),
                    thrust_g(&force, tm),
                    thrust_g(&force, te),
                ]);
            }
        }
        g
    }
}

/// The estimated quantities.
#[derive(Debug, Clone, Copy)]
struct Orbit {
    r: Vector3<f64>,
    v: Vector3<f64>,
    srp_scale: f64,
}

/// A propagated trajectory: nodes in increasing time.
struct Trajectory(Vec<(f64, Vector3<f64>, Vector3<f64>)>);

impl Trajectory {
    fn position(&self, tau: f64) -> Vector3<f64> {
        let n = &self.0;
        let i = n.partition_point(|s| s.0 <= tau).clamp(1, n.len() - 1);
        let (a, b) = (&n[i - 1], &n[i]);
        hermite((a.0, &a.1, &a.2), (b.0, &b.1, &b.2), tau).0
    }
}

/// The orbit's acceleration at `r` with the SRP scaled by `scale` and the thrust `thrust`.
#[inline(always)]
fn accel(
    truth: &TruthModel,
    terms: &PerturbationTimeTerms,
    r: &Vector3<f64>,
    scale: f64,
    thrust: &Vector3<f64>,
) -> Vector3<f64> {
    let (a, srp) = truth.perturbations.gravity_and_srp(terms, r);
    a + srp * ((scale - 1.0) / truth.mass) + thrust
}

/// RK4 through the grid from the epoch backwards.
fn propagate(truth: &TruthModel, grid: &Grid, x: &Orbit) -> Trajectory {
    let mut out = Vec::with_capacity(grid.t.len());
    let (mut r, mut v) = (x.r, x.v);
    out.push((grid.t[0], r, v));
    let s = x.srp_scale;
    for k in 0..grid.mid.len() {
        let h = grid.t[k + 1] - grid.t[k];
        let hh = 0.5 * h;
        let th = &grid.thrust[k];
        let a1 = accel(truth, &grid.node[k], &r, s, &th[0]);
        let (r2, v2) = (r + v * hh, v + a1 * hh);
        let a2 = accel(truth, &grid.mid[k], &r2, s, &th[1]);
        let (r3, v3) = (r + v2 * hh, v + a2 * hh);
        let a3 = accel(truth, &grid.mid[k], &r3, s, &th[1]);
        let (r4, v4) = (r + v3 * h, v + a3 * h);
        let a4 = accel(truth, &grid.node[k + 1], &r4, s, &th[2]);
        let h6 = h / 6.0;
        let rn = r + (v + (v2 + v3) * 2.0 + v4) * h6;
        v += (a1 + (a2 + a3) * 2.0 + a4) * h6;
        r = rn;
        out.push((grid.t[k + 1], r, v));
    }
    out.reverse();
    Trajectory(out)
}

/// The predicted (bias-free) range, azimuth and elevation of every measurement.
fn predict(
    truth: &TruthModel,
    sites: &[Site],
    meas: &[Measurement],
    traj: &Trajectory,
) -> Vec<[f64; 3]> {
    meas.iter()
        .map(|m| {
            let p = model_measurement(truth, &sites[m.station], m.t, |tau| traj.position(tau));
            [p.range_m, p.azimuth_rad, p.elevation_rad]
        })
        .collect()
}

/// The orbit parameters perturbed along `j` (0..7) by `d`.
fn perturbed(x: &Orbit, j: usize, d: f64) -> Orbit {
    let mut y = *x;
    match j {
        0..=2 => y.r[j] += d,
        3..=5 => y.v[j - 3] += d,
        _ => y.srp_scale += d,
    }
    y
}

/// The difference steps of the partials: 10 m, 1 mm/s, 10⁻² of the SRP scale (the
/// measurements are linear in them to 10⁻⁶ m; the rounding of a 40 000 km range is 10⁻⁸ m).
const STEPS: [f64; 7] = [10.0, 10.0, 10.0, 1e-3, 1e-3, 1e-3, 1e-2];

/// Converged, whatever the length of the correction, when it is this small a fraction of the
/// estimate's uncertainty (`Δᵀ N Δ`, squared σ's): the correction of a poorly observed
/// direction stops at the residuals' rounding, far below its σ.
const NEGLIGIBLE_MAHALANOBIS2: f64 = 1e-8;

/// Information of an a priori σ of zero (a parameter held at its a priori value).
const HELD_INFORMATION: f64 = 1e18;

impl OrbitDetermination for Batch {
    fn name(&self) -> &'static str {
        <Self as RegisteredOd>::NAME
    }

    fn determine(&mut self, p: &OdProblem<'_>) -> Result<OdSolution, OdError> {
        let truth = p.truth;
        let n_st = p.tracking.stations.len();
        let np = 7 + n_st;
        let meas = p.measurements;
        let nobs = 3 * meas.len();
        if nobs < np {
            return Err(OdError::TooFewMeasurements {
                measurements: nobs,
                unknowns: np,
            });
        }
        let sites: Vec<Site> = p.tracking.stations.iter().map(Site::new).collect();
        // The arc's start, a whole number of the partials' steps before the epoch, so that
        // without firings both grids step evenly from the epoch.
        let coarse_step = self.jacobian_step_s.max(truth.orbit_step);
        let first = meas.iter().map(|m| m.t).fold(p.t_epoch, f64::min) - 1.0;
        let t_start = p.t_epoch - ((p.t_epoch - first) / coarse_step).ceil() * coarse_step;
        let firings: Vec<Firing> = p
            .firings
            .iter()
            .filter(|f| f.t_off > t_start && f.t_on < p.t_epoch)
            .copied()
            .collect();
        let fine = Grid::new(truth, t_start, p.t_epoch, truth.orbit_step, &firings);
        let coarse = Grid::new(truth, t_start, p.t_epoch, coarse_step, &firings);
        let w = [
            1.0 / p.tracking.range_sigma_m,
            1.0 / p.tracking.angle_sigma_rad(),
            1.0 / p.tracking.angle_sigma_rad(),
        ];
        let info = |s: f64| {
            if s > 0.0 {
                1.0 / (s * s)
            } else {
                HELD_INFORMATION
            }
        };
        let srp_info = info(self.srp_sigma);
        let bias_info = info(p.tracking.range_bias_sigma_m);

        let mut x = Orbit {
            r: p.guess_r,
            v: p.guess_v,
            srp_scale: 1.0,
        };
        let mut bias = vec![0.0; n_st];
        let mut last = f64::INFINITY;
        for iteration in 1..=self.max_iterations {
            let pred = predict(truth, &sites, meas, &propagate(truth, &fine, &x));
            // Weighted residuals.
            let mut y = DVector::zeros(nobs);
            for (i, (m, q)) in meas.iter().zip(&pred).enumerate() {
                y[3 * i] = (m.range_m - q[0] - bias[m.station]) * w[0];
                y[3 * i + 1] = wrap_angle(m.azimuth_rad - q[1]) * w[1];
                y[3 * i + 2] = (m.elevation_rad - q[2]) * w[2];
            }
            // Weighted partials.
            let mut h = DMatrix::zeros(nobs, np);
            let base = predict(truth, &sites, meas, &propagate(truth, &coarse, &x));
            for (j, &d) in STEPS.iter().enumerate() {
                let pj = predict(
                    truth,
                    &sites,
                    meas,
                    &propagate(truth, &coarse, &perturbed(&x, j, d)),
                );
                for (i, (a, b)) in pj.iter().zip(&base).enumerate() {
                    h[(3 * i, j)] = (a[0] - b[0]) / d * w[0];
                    h[(3 * i + 1, j)] = wrap_angle(a[1] - b[1]) / d * w[1];
                    h[(3 * i + 2, j)] = (a[2] - b[2]) / d * w[2];
                }
            }
            for (i, m) in meas.iter().enumerate() {
                h[(3 * i, 7 + m.station)] = w[0];
            }
            let mut n = h.tr_mul(&h);
            let mut b = h.tr_mul(&y);
            n[(6, 6)] += srp_info;
            b[6] += srp_info * (1.0 - x.srp_scale);
            for (k, bk) in bias.iter().enumerate() {
                n[(7 + k, 7 + k)] += bias_info;
                b[7 + k] -= bias_info * bk;
            }
            let ch = n.clone().cholesky().ok_or(OdError::Singular)?;
            let dx = ch.solve(&b);
            let dr = Vector3::new(dx[0], dx[1], dx[2]);
            let dv = Vector3::new(dx[3], dx[4], dx[5]);
            if !dx.iter().all(|v| v.is_finite()) || dr.norm() > 1e8 {
                return Err(OdError::Diverged {
                    iterations: iteration,
                    correction_m: dr.norm(),
                });
            }
            x.r += dr;
            x.v += dv;
            x.srp_scale += dx[6];
            for (k, bk) in bias.iter_mut().enumerate() {
                *bk += dx[7 + k];
            }
            last = dr.norm();
            let negligible = dx.dot(&(&n * &dx)) < NEGLIGIBLE_MAHALANOBIS2;
            if negligible || (last < self.tolerance_m && dv.norm() < self.tolerance_m * 1e-4) {
                return Ok(OdSolution {
                    t: p.t_epoch,
                    r: x.r,
                    v: x.v,
                    srp_scale: x.srp_scale,
                    range_bias_m: bias,
                    covariance: ch.inverse(),
                    iterations: iteration,
                    residual_rms: (y.norm_squared() / nobs as f64).sqrt(),
                    measurements: meas.len(),
                });
            }
        }
        Err(OdError::Diverged {
            iterations: self.max_iterations,
            correction_m: last,
        })
    }
}
