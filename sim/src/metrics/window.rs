//! What the truth shows at every integration step, judged against the windows: the fixed
//! windows and scored span ([`Scoring`]), the accumulators of the whole run ([`StepStats`]).

use crate::metrics::record::PeriodEnvelope;
use geokeep_model::truth::{NominalOrbit, TruthState};

/// The windows and the scored span: fixed for a run.
#[derive(Debug, Clone)]
pub(crate) struct Scoring {
    pub t_score: f64,
    pub t_end: f64,
    /// Half-widths of the longitude and latitude windows (rad).
    pub lon_w: f64,
    pub lat_w: f64,
    /// Half-widths of the attitude window about p1, p2, p3 (rad).
    pub att_w: [f64; 3],
    pub nominal: NominalOrbit,
}

/// The latitude, station-relative longitude and attitude error of one truth state (rad).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Sample {
    pub lat: f64,
    pub lon: f64,
    pub att: nalgebra::Vector3<f64>,
}

impl Scoring {
    /// The sample of the truth state `x` at `t`. With the Earth of date, position and attitude
    /// relative to E(t): latitude over the true equator of date, longitude in the true-of-date
    /// Earth-fixed frame.
    #[inline]
    pub fn sample(&self, t: f64, x: &TruthState) -> Sample {
        use geokeep_model::rotation::{asin_small, atan2_small, small_angles_321};
        let of_date = self.nominal.of_date_at(t);
        let r = match &of_date {
            None => x.r(),
            Some(e) => e * x.r(),
        };
        let rn = r.norm();
        let lat = asin_small(r.z / rn);
        let (s, c) = self.nominal.angle(t).sin_cos();
        // Longitude relative to the station: the angle of r from the nominal direction.
        let lon = atan2_small(c * r.y - s * r.x, c * r.x + s * r.y);
        // C_dg = C3(θ + π) (E), from the same sine and cosine.
        let c_gd = nalgebra::Matrix3::new(-c, s, 0.0, -s, -c, 0.0, 0.0, 0.0, 1.0);
        let att = match &of_date {
            None => small_angles_321(&(x.c_pg() * c_gd)),
            Some(e) => small_angles_321(&(x.c_pg() * e.tr_mul(&c_gd))),
        };
        Sample { lat, lon, att }
    }
}

/// The accumulators over the scored integration steps, each step weighted by its length.
#[derive(Debug, Clone)]
pub(crate) struct StepStats {
    /// Time of the last step seen (s).
    pub last_t: f64,
    pub scored_time: f64,
    pub max_lat: f64,
    pub max_lon: f64,
    pub sumsq_lat: f64,
    pub sumsq_lon: f64,
    pub outside_sk: f64,
    pub max_att: [f64; 3],
    /// The last two (t, δθ_i) samples per axis, for the peak between steps.
    pub att_hist: [[(f64, f64); 2]; 3],
    pub sumsq_att: [f64; 3],
    pub outside_att: f64,
    pub max_wheel: f64,
    /// Extremes of the current period (all periods, scored or not).
    pub envelope: PeriodEnvelope,
}

impl StepStats {
    pub fn new() -> Self {
        Self {
            last_t: 0.0,
            scored_time: 0.0,
            max_lat: 0.0,
            max_lon: 0.0,
            sumsq_lat: 0.0,
            sumsq_lon: 0.0,
            outside_sk: 0.0,
            max_att: [0.0; 3],
            att_hist: [[(f64::NAN, 0.0); 2]; 3],
            sumsq_att: [0.0; 3],
            outside_att: 0.0,
            max_wheel: 0.0,
            envelope: PeriodEnvelope::at(0.0, 0.0, [0.0; 3]),
        }
    }

    /// One integration step ending at `t` with the truth state `x`.
    #[inline]
    pub fn observe(&mut self, w: &Scoring, t: f64, x: &TruthState) {
        let h = t - self.last_t;
        self.last_t = t;
        if h <= 0.0 {
            return;
        }
        let Sample { lat, lon, att } = w.sample(t, x);
        let deg = 1.0_f64.to_degrees();
        self.envelope.include(
            lat * deg,
            lon * deg,
            [att[0] * deg, att[1] * deg, att[2] * deg],
        );
        if t <= w.t_score {
            return;
        }
        self.scored_time += h;
        self.max_lat = self.max_lat.max(lat.abs());
        self.max_lon = self.max_lon.max(lon.abs());
        self.sumsq_lat += h * lat * lat;
        self.sumsq_lon += h * lon * lon;
        if lat.abs() > w.lat_w || lon.abs() > w.lon_w {
            self.outside_sk += h;
        }
        let mut out = false;
        for i in 0..3 {
            let a = att[i].abs();
            let [p0, p1] = self.att_hist[i];
            if let Some(peak) = vertex_peak(p0, p1, (t, att[i])) {
                self.max_att[i] = self.max_att[i].max(peak);
            }
            self.att_hist[i] = [p1, (t, att[i])];
            self.max_att[i] = self.max_att[i].max(a);
            self.sumsq_att[i] += h * att[i] * att[i];
            out |= a > w.att_w[i];
        }
        if out {
            self.outside_att += h;
        }
        self.max_wheel = self.max_wheel.max(x.wheels().amax());
    }
}

/// The peak of |v| between samples, when the middle of three consecutive samples `(t, v)` of
/// one sign is a local maximum of |v|: the vertex of the parabola through them, if it lies
/// within their span. A pulse transient of the attitude (PWM) peaks between the integration
/// steps; the vertex recovers that peak to O(h³) where the samples alone are O(h²) low.
fn vertex_peak(p0: (f64, f64), p1: (f64, f64), p2: (f64, f64)) -> Option<f64> {
    let ((t0, v0), (t1, v1), (t2, v2)) = (p0, p1, p2);
    if !(t0 < t1 && t1 < t2) || v0 * v1 <= 0.0 || v1 * v2 <= 0.0 {
        return None;
    }
    if v1.abs() < v0.abs() || v1.abs() < v2.abs() {
        return None;
    }
    let f01 = (v1 - v0) / (t1 - t0);
    let f12 = (v2 - v1) / (t2 - t1);
    let a = (f12 - f01) / (t2 - t0);
    if a == 0.0 {
        return None;
    }
    // p(t) = v0 + f01 (t − t0) + a (t − t0)(t − t1); p'(t*) = 0.
    let ts = 0.5 * (t0 + t1) - 0.5 * f01 / a;
    if !(t0..=t2).contains(&ts) {
        return None;
    }
    Some((v0 + f01 * (ts - t0) + a * (ts - t0) * (ts - t1)).abs())
}

#[cfg(test)]
mod tests {
    use super::vertex_peak;

    #[test]
    fn vertex_peak_recovers_a_peak_between_samples() {
        // cos(t − 0.3) sampled at −1, 0, 1: the parabola's vertex is near 0.3, value ≈ 1.
        let f = |t: f64| 2.0 * (0.4 * (t - 0.3)).cos();
        let p = vertex_peak((-1.0, f(-1.0)), (0.0, f(0.0)), (1.0, f(1.0))).unwrap();
        assert!((p - 2.0).abs() < 2e-3, "{p}");
        assert!(p > f(0.0));
        // Negative lobes too, non-uniform steps.
        let g = |t: f64| -f(t);
        let p = vertex_peak((-0.5, g(-0.5)), (0.1, g(0.1)), (1.2, g(1.2))).unwrap();
        assert!((p - 2.0).abs() < 2e-3, "{p}");
        // Not a local maximum, a sign change, or too few samples: nothing.
        assert!(vertex_peak((0.0, 1.0), (1.0, 2.0), (2.0, 3.0)).is_none());
        assert!(vertex_peak((0.0, -1.0), (1.0, 2.0), (2.0, 1.0)).is_none());
        assert!(vertex_peak((f64::NAN, 0.0), (1.0, 2.0), (2.0, 1.0)).is_none());
    }
}
