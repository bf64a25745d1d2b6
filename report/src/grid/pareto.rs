//! The statistics of a grid's report: the Pareto front of the cells (all objectives
//! minimised) and the order statistics of a figure over the seeds.

use geokeep_experiments::grid::merge::Row;

/// The three objectives of a finished row: Δv per year, time outside the station window,
/// time outside the attitude window (fractions).
pub(super) fn objectives(r: &Row) -> Option<[f64; 3]> {
    Some([
        r.get("dv_total_m_s_per_yr")?,
        r.get("station_outside_time_fraction")?,
        r.get("attitude_outside_time_fraction")?,
    ])
}

/// Whether `a` dominates `b` (no worse in every objective, better in one), all minimised.
fn dominates(a: &[f64], b: &[f64]) -> bool {
    a.iter().zip(b).all(|(x, y)| x <= y) && a.iter().zip(b).any(|(x, y)| x < y)
}

/// For each point, whether no other point dominates it (non-finite points are never on it).
pub fn pareto_front(points: &[Vec<f64>]) -> Vec<bool> {
    points
        .iter()
        .map(|p| {
            p.iter().all(|v| v.is_finite())
                && !points
                    .iter()
                    .any(|q| q.iter().all(|v| v.is_finite()) && dominates(q, p))
        })
        .collect()
}

/// The indices of the non-dominated points of a plane, left to right (then top to bottom):
/// the order in which the front line joins them.
pub(super) fn front_2d(points: &[(f64, f64)]) -> Vec<usize> {
    let front = pareto_front(&points.iter().map(|p| vec![p.0, p.1]).collect::<Vec<_>>());
    let mut on: Vec<usize> = (0..points.len()).filter(|&i| front[i]).collect();
    on.sort_by(|&a, &b| {
        points[a]
            .0
            .total_cmp(&points[b].0)
            .then(points[b].1.total_cmp(&points[a].1))
    });
    on
}

/// Order statistics of a sample: what the distribution section reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Distribution {
    /// Sample size (finite values).
    pub n: usize,
    /// Median.
    pub median: f64,
    /// 5 % quantile.
    pub p5: f64,
    /// 95 % quantile.
    pub p95: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value (the worst, for quantities that are minimised).
    pub max: f64,
}

/// The quantile `p` ∈ [0, 1] of the sorted sample `xs`, linear between order statistics
/// (Hyndman & Fan's type 7, the default of NumPy and pandas, so that `grid.csv` read there
/// gives the same figures).
pub fn quantile(xs: &[f64], p: f64) -> f64 {
    let h = p * (xs.len() - 1) as f64;
    let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
    xs[lo] + (h - lo as f64) * (xs[hi] - xs[lo])
}

impl Distribution {
    /// The distribution of the finite values of `values` (none: `None`).
    pub fn of(values: &[f64]) -> Option<Self> {
        let mut xs: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
        if xs.is_empty() {
            return None;
        }
        xs.sort_by(f64::total_cmp);
        Some(Self {
            n: xs.len(),
            median: quantile(&xs, 0.5),
            p5: quantile(&xs, 0.05),
            p95: quantile(&xs, 0.95),
            min: xs[0],
            max: xs[xs.len() - 1],
        })
    }
}

/// A quantity whose distribution over the seeds the report gives: its column of `grid.csv`,
/// its name, its unit, and the scale to display it.
pub(super) type Distributed = (&'static str, &'static str, &'static str, f64);

/// The quantities of the distribution section, in the order of its tables.
pub(super) const DISTRIBUTED: [Distributed; 5] = [
    ("dv_total_m_s_per_yr", "Δv", "m/s per year", 1.0),
    (
        "out_of_plane_efficiency_ratio",
        "out-of-plane Δv / ideal",
        "",
        1.0,
    ),
    (
        "station_outside_time_fraction",
        "time outside the station window (truth)",
        "%",
        100.0,
    ),
    (
        "attitude_outside_time_fraction",
        "time outside the attitude window (truth)",
        "%",
        100.0,
    ),
    ("max_abs_att_err_deg", "largest attitude error", "deg", 1.0),
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_front_keeps_the_non_dominated_points() {
        let p = |a: f64, b: f64| vec![a, b];
        let pts = vec![
            p(1.0, 5.0),
            p(2.0, 2.0),
            p(3.0, 2.0), // dominated by (2, 2)
            p(5.0, 1.0),
            p(2.0, 2.0), // equal to a front point: both stay
            p(f64::NAN, 0.0),
            p(6.0, 6.0),
        ];
        assert_eq!(
            pareto_front(&pts),
            [true, true, false, true, true, false, false]
        );
        let plane: Vec<(f64, f64)> = pts.iter().map(|q| (q[0], q[1])).collect();
        assert_eq!(front_2d(&plane), [0, 1, 4, 3]);
    }

    #[test]
    fn quantiles_are_linear_between_order_statistics() {
        // 1, 2, …, 21 shuffled, one NaN: the NaN is ignored; positions 0.05·20 = 1 and
        // 0.95·20 = 19.
        let mut xs: Vec<f64> = (1..=21).map(f64::from).rev().collect();
        xs.swap(3, 17);
        xs.push(f64::NAN);
        let d = Distribution::of(&xs).unwrap();
        assert_eq!(
            (d.n, d.median, d.p5, d.p95, d.min, d.max),
            (21, 11.0, 2.0, 20.0, 1.0, 21.0)
        );
        // Between order statistics: [0, 10] at 0.25 is 2.5, as numpy.quantile gives.
        assert_eq!(quantile(&[0.0, 10.0], 0.25), 2.5);
        assert_eq!(Distribution::of(&[f64::NAN]), None);
    }
}
