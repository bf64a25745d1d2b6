//! The filter's consistency over a run: the mean normalised estimation error squared (NEES,
//! Bar-Shalom, Li & Kirubarajan, *Estimation with Applications to Tracking and Navigation*,
//! 2001, §5.4) of the orbit block and its 95 % χ² interval.
//!
//! For `N` samples of a `k`-dimensional error `e` with covariance `P`, a consistent filter's
//! `N · mean(eᵀ P⁻¹ e)` is χ² with `N k` degrees of freedom when the samples are
//! independent. A run's hourly samples are not: the filter's errors are correlated over its
//! memory, so `N` hourly samples hold fewer independent ones. The interval is therefore taken
//! with the effective number `N_eff = N / τ` of the series ([`effective_samples`]), `τ` its
//! integrated autocorrelation time; with independent samples `τ = 1` and it is the usual one.

use geokeep_model::linear::{idx, MatA, StateVector};
use nalgebra::{SMatrix, SVector};

/// Dimension of the error the NEES is taken on: δr_h and δṙ_h.
pub const NEES_DIM: usize = 6;

/// The quantile `p` of the standard normal distribution (Acklam's rational approximation,
/// relative error below 1.2 × 10⁻⁹: written here because a 20-line function needs no
/// statistics crate).
pub fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < 0.02425 {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - 0.02425 {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

/// The quantile `p` of χ² with `k` degrees of freedom (Wilson–Hilferty; within 0.1 % of
/// the exact value for `k ≥ 30`, which a run's `N k` always is).
pub fn chi2_quantile(p: f64, k: f64) -> f64 {
    let z = normal_quantile(p);
    let c = 2.0 / (9.0 * k);
    k * (1.0 - c + z * c.sqrt()).powi(3)
}

/// The 95 % interval of the mean NEES of `n` samples of dimension `dim`.
pub fn interval(n: usize, dim: usize) -> [f64; 2] {
    let k = (n * dim) as f64;
    let n = n as f64;
    [chi2_quantile(0.025, k) / n, chi2_quantile(0.975, k) / n]
}

/// The effective number of independent samples of a correlated series: `N / τ`, with the
/// integrated autocorrelation time `τ = 1 + 2 Σ_k ρ_k` summed over Geyer's initial positive
/// sequence (pairs `ρ_{2m} + ρ_{2m+1}` while positive; Geyer, *Statistical Science* 7, 1992),
/// at least 1 and at most `N`.
pub fn effective_samples(series: &[f64]) -> f64 {
    let n = series.len();
    if n < 4 {
        return n as f64;
    }
    let mean = series.iter().sum::<f64>() / n as f64;
    let c = |lag: usize| {
        series[..n - lag]
            .iter()
            .zip(&series[lag..])
            .map(|(a, b)| (a - mean) * (b - mean))
            .sum::<f64>()
            / n as f64
    };
    let c0 = c(0);
    if c0 <= 0.0 {
        return n as f64;
    }
    let mut tau = 1.0;
    let mut m = 0;
    while 2 * m + 1 < n / 2 {
        let pair = (c(2 * m) + c(2 * m + 1)) / c0;
        if pair <= 0.0 {
            break;
        }
        // The pair sum includes ρ_0 = 1 at m = 0: τ = −1 + 2 Σ_m (ρ_{2m} + ρ_{2m+1}).
        tau += 2.0 * pair - if m == 0 { 2.0 } else { 0.0 };
        m += 1;
    }
    (n as f64 / tau.max(1.0)).clamp(1.0, n as f64)
}

/// The 95 % interval of the mean NEES of a correlated series of `dim`-dimensional samples:
/// [`interval`] with the series' effective number of samples.
pub fn interval_of(series: &[f64], dim: usize) -> [f64; 2] {
    let n_eff = effective_samples(series);
    let k = n_eff * dim as f64;
    [
        chi2_quantile(0.025, k) / n_eff,
        chi2_quantile(0.975, k) / n_eff,
    ]
}

/// The NEES of one sample of the orbit block: `eᵀ P⁻¹ e`, `e = x̂ − x` on δr_h and δṙ_h
/// (`None` when `P` is singular there).
pub fn nees(estimate: &StateVector, truth: &StateVector, p: &MatA) -> Option<f64> {
    let e: SVector<f64, NEES_DIM> = (estimate - truth).fixed_rows::<NEES_DIM>(idx::DR).into();
    let block: SMatrix<f64, NEES_DIM, NEES_DIM> =
        p.fixed_view::<NEES_DIM, NEES_DIM>(idx::DR, idx::DR).into();
    let chol = block.cholesky()?;
    Some(e.dot(&chol.solve(&e)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_match_the_tables() {
        assert!((normal_quantile(0.975) - 1.959_963_985).abs() < 1e-8);
        assert!((normal_quantile(0.001) + 3.090_232_306).abs() < 1e-8);
        // χ²(0.975; 100) = 129.561, χ²(0.025; 100) = 74.222.
        assert!((chi2_quantile(0.975, 100.0) / 129.561 - 1.0).abs() < 1e-3);
        assert!((chi2_quantile(0.025, 100.0) / 74.222 - 1.0).abs() < 1e-3);
        let [lo, hi] = interval(1000, 6);
        assert!(lo < 6.0 && hi > 6.0 && hi - lo < 0.5, "{lo} {hi}");
    }

    #[test]
    fn correlated_samples_count_for_fewer() {
        let mut rng = geokeep_model::rng::SplitMix64::new(3);
        let white: Vec<f64> = (0..4000).map(|_| rng.normal()).collect();
        let n = effective_samples(&white);
        assert!((n / 4000.0 - 1.0).abs() < 0.15, "{n}");
        // AR(1) with φ = 0.9: τ = (1 + φ)/(1 − φ) = 19.
        let mut x = 0.0;
        let ar: Vec<f64> = (0..20_000)
            .map(|_| {
                x = 0.9 * x + rng.normal();
                x
            })
            .collect();
        let tau = 20_000.0 / effective_samples(&ar);
        assert!((tau / 19.0 - 1.0).abs() < 0.25, "{tau}");
    }
}
