//! Analytic low-precision geocentric Sun and Moon, and an interpolating table for integrators.
//!
//! Both bodies are computed in the mean ecliptic and equinox of date and rotated rigorously to
//! the mean equator and equinox of J2000 with the IAU-1976 obliquity and precession
//! ([`crate::precession::ecliptic_of_date_to_j2000`]); J2000 and ICRF agree to ≈ 0.02″.
//! The argument is T, Julian centuries of TDB since J2000.0 (TT is as good: they differ by
//! 1.7 ms). Output in metres.
//!
//! **Sun** — Meeus, *Astronomical Algorithms* (2nd ed.), ch. 25 "low accuracy" solution
//! (geometric longitude from the mean longitude L₀, the mean anomaly M and the equation of the
//! centre C to sin 3M; radius from the Keplerian ellipse with the secular e(T)), plus the
//! displacement of the geocentre from the Earth–Moon barycentre, `(μ_M/(μ_E+μ_M)) r_Moon`,
//! which the Keplerian solution leaves out (≈ 6″). Montenbruck & Gill, *Satellite Orbits*
//! (2000) §3.3.2, eq. 3.43–3.44, hold the perihelion (Ω + ω = 282.94°) fixed, which against
//! DE421 leaves errors growing to 0.1° by 2030; Meeus's version is used for that reason.
//! Against DE421 over 2016–2029 (`tests/integration/ephemeris.rs`): direction ≤ 30″ (0.008°), distance
//! ≤ 0.005 %.
//!
//! **Moon** — Montenbruck & Gill §3.3.2, eq. 3.47–3.49 (after Brown's theory as truncated by
//! van Flandern & Pulkkinen): 14 terms in longitude, 8 in latitude, 9 in distance, in the mean
//! arguments L₀, l, l′, F, D. M&G subtract 1.3972° T from L₀ to refer the longitude to the
//! J2000 equinox and then use the J2000 obliquity; here L₀ stays of date and the rigorous
//! ecliptic-of-date → J2000 rotation is used instead (the two agree to a few arcseconds).
//! Against DE421 over 2016–2029: direction ≤ 0.09° (≈ 5′), distance ≤ 0.13 % (≈ 500 km).
//!
//! **[`SunMoonTable`]** evaluates the series once per node and interpolates by cubic Hermite
//! polynomials (node velocities by a centred difference of the series, ±60 s), so an integrator
//! pays an O(1) index and a few multiply-adds per call. The Hermite error bound is
//! h⁴ |r⁗| / 384 ≈ h⁴ ω⁴ r / 384, with ω the body's apparent angular rate: ≈ 1 cm for the Moon
//! at the default 3600 s node step (measured: 1.5 cm over a year; 0.2 m at 7200 s, 17 m at
//! 21 600 s). For the Sun the bound is negligible and what remains, ≈ 5–8 cm (5e-13 relative),
//! is the rounding of the series' large angular arguments.

use hifitime::Epoch;
use nalgebra::{Matrix3, Vector3};

use crate::constants::{ARCSEC, AU, DAYS_PER_CENTURY, DAY_S, MU_EARTH, MU_MOON};
use crate::precession::ecliptic_of_date_to_j2000;
use crate::time::tdb_centuries_j2000;

const DEG: f64 = std::f64::consts::PI / 180.0;

/// Seconds per Julian century.
const CENTURY_S: f64 = DAYS_PER_CENTURY * DAY_S;

/// The Sun as a Keplerian ellipse about the Earth–Moon barycentre (Meeus ch. 25), mean ecliptic
/// and equinox of date, metres.
fn sun_about_emb_ecliptic_of_date(t: f64) -> Vector3<f64> {
    let l0 = 280.466_46 + (36_000.769_83 + 0.000_303_2 * t) * t;
    let m = (357.529_11 + (35_999.050_29 - 0.000_153_7 * t) * t) * DEG;
    let e = 0.016_708_634 - (0.000_042_037 + 0.000_000_126_7 * t) * t;
    let c = (1.914_602 - (0.004_817 + 0.000_014 * t) * t) * m.sin()
        + (0.019_993 - 0.000_101 * t) * (2.0 * m).sin()
        + 0.000_289 * (3.0 * m).sin();
    let lon = (l0 + c) * DEG;
    let nu = m + c * DEG;
    let r = 1.000_001_018 * (1.0 - e * e) / (1.0 + e * nu.cos()) * AU;
    let (s, co) = lon.sin_cos();
    Vector3::new(r * co, r * s, 0.0)
}

/// The geocentric Moon (Montenbruck & Gill eq. 3.47–3.49), mean ecliptic and equinox of date,
/// metres.
fn moon_ecliptic_of_date(t: f64) -> Vector3<f64> {
    let l0 = (218.316_17 + 481_267.880_88 * t) * DEG; // mean longitude (of date)
    let l = (134.962_92 + 477_198.867_53 * t) * DEG; // Moon's mean anomaly
    let lp = (357.525_43 + 35_999.049_44 * t) * DEG; // Sun's mean anomaly
    let f = (93.272_83 + 483_202.018_73 * t) * DEG; // mean argument of latitude
    let d = (297.850_27 + 445_267.111_35 * t) * DEG; // mean elongation from the Sun
    let sin = f64::sin;
    let cos = f64::cos;
    let lon = l0
        + ARCSEC
            * (22_640.0 * sin(l) + 769.0 * sin(2.0 * l) - 4_586.0 * sin(l - 2.0 * d)
                + 2_370.0 * sin(2.0 * d)
                - 668.0 * sin(lp)
                - 412.0 * sin(2.0 * f)
                - 212.0 * sin(2.0 * l - 2.0 * d)
                - 206.0 * sin(l + lp - 2.0 * d)
                + 192.0 * sin(l + 2.0 * d)
                - 165.0 * sin(lp - 2.0 * d)
                + 148.0 * sin(l - lp)
                - 125.0 * sin(d)
                - 110.0 * sin(l + lp)
                - 55.0 * sin(2.0 * f - 2.0 * d));
    let lat = ARCSEC
        * (18_520.0 * sin(f + lon - l0 + ARCSEC * (412.0 * sin(2.0 * f) + 541.0 * sin(lp)))
            - 526.0 * sin(f - 2.0 * d)
            + 44.0 * sin(l + f - 2.0 * d)
            - 31.0 * sin(-l + f - 2.0 * d)
            - 25.0 * sin(-2.0 * l + f)
            - 23.0 * sin(lp + f - 2.0 * d)
            + 21.0 * sin(-l + f)
            + 11.0 * sin(-lp + f - 2.0 * d));
    let r_km = 385_000.0
        - 20_905.0 * cos(l)
        - 3_699.0 * cos(2.0 * d - l)
        - 2_956.0 * cos(2.0 * d)
        - 570.0 * cos(2.0 * l)
        + 246.0 * cos(2.0 * l - 2.0 * d)
        - 205.0 * cos(lp - 2.0 * d)
        - 171.0 * cos(l + 2.0 * d)
        - 152.0 * cos(l + lp - 2.0 * d);
    let r = r_km * 1e3;
    let (sl, cl) = lon.sin_cos();
    let (sb, cb) = lat.sin_cos();
    Vector3::new(r * cl * cb, r * sl * cb, r * sb)
}

/// Geocentric Sun and Moon (m), mean equator and equinox of J2000, at T Julian centuries of TDB
/// since J2000.0. Cheaper than calling [`sun_position_j2000`] and [`moon_position_j2000`]
/// separately (the Sun needs the Moon for the barycentre correction).
pub fn sun_moon_position_j2000(t_tdb_centuries: f64) -> (Vector3<f64>, Vector3<f64>) {
    let t = t_tdb_centuries;
    let moon = moon_ecliptic_of_date(t);
    let k = MU_MOON / (MU_EARTH + MU_MOON);
    let sun = sun_about_emb_ecliptic_of_date(t) + k * moon;
    let m = ecliptic_of_date_to_j2000(t);
    (m * sun, m * moon)
}

/// Geocentric Sun (m), mean equator and equinox of J2000, at T Julian centuries of TDB since
/// J2000.0 (Meeus ch. 25 + barycentre correction; ≤ 30″ and 0.005 % vs DE421, 2016–2029).
pub fn sun_position_j2000(t_tdb_centuries: f64) -> Vector3<f64> {
    sun_moon_position_j2000(t_tdb_centuries).0
}

/// Geocentric Moon (m), mean equator and equinox of J2000, at T Julian centuries of TDB since
/// J2000.0 (Montenbruck & Gill eq. 3.47–3.49; ≤ 0.09° and 0.13 % vs DE421, 2016–2029).
pub fn moon_position_j2000(t_tdb_centuries: f64) -> Vector3<f64> {
    let t = t_tdb_centuries;
    ecliptic_of_date_to_j2000(t) * moon_ecliptic_of_date(t)
}

/// Geocentric Sun and Moon (m), mean equator and equinox of J2000, at `epoch`.
pub fn sun_moon_j2000(epoch: &Epoch) -> (Vector3<f64>, Vector3<f64>) {
    sun_moon_position_j2000(tdb_centuries_j2000(epoch))
}

/// Default spacing of [`SunMoonTable`] nodes (s).
pub const DEFAULT_NODE_STEP_S: f64 = 3600.0;

/// Extra nodes built past the requested span, so that an integrator's last step may overrun.
const MARGIN_NODES: usize = 2;

/// Half-width of the centred difference that gives the node velocities (s).
const DIFF_HALF_STEP_S: f64 = 60.0;

/// Positions and velocity × node step at one node (frame of the table).
#[derive(Debug, Clone, Copy)]
struct Node {
    sun: Vector3<f64>,
    sun_dh: Vector3<f64>,
    moon: Vector3<f64>,
    moon_dh: Vector3<f64>,
}

/// Geocentric Sun and Moon positions tabulated at equally spaced nodes after an epoch and
/// interpolated by cubic Hermite polynomials, so that an integrator never evaluates the series.
///
/// Time `t_s` is in SI seconds (TT) since the table's epoch. The table covers
/// `[0, end_s()]`, which is the requested span plus two node steps. Outside that range `t_s` is
/// a caller error: debug builds panic with a message; release builds clamp `t_s` to the range
/// (the position is held at the end node, not extrapolated). Use [`SunMoonTable::covers`] when
/// in doubt.
///
/// Positions are rotated by the fixed `frame` DCM given at construction (J2000 → the
/// scenario's inertial frame; typically [`crate::precession::j2000_to_mean_of_epoch`]).
#[derive(Debug, Clone)]
pub struct SunMoonTable {
    epoch: Epoch,
    step_s: f64,
    inv_step: f64,
    end_s: f64,
    frame: Matrix3<f64>,
    nodes: Vec<Node>,
}

impl SunMoonTable {
    /// Tabulate from `epoch` over at least `span_s` seconds (plus a margin of two nodes) with
    /// nodes every `node_step_s` seconds ([`DEFAULT_NODE_STEP_S`] keeps the interpolation error
    /// at a few centimetres), positions rotated by `frame` (J2000 → the table's frame).
    ///
    /// # Panics
    /// If `span_s` is negative or not finite, or `node_step_s` is not positive and finite.
    pub fn new(epoch: Epoch, span_s: f64, node_step_s: f64, frame: Matrix3<f64>) -> Self {
        assert!(
            span_s.is_finite() && span_s >= 0.0,
            "SunMoonTable: span must be finite and ≥ 0 s, got {span_s}"
        );
        assert!(
            node_step_s.is_finite() && node_step_s > 0.0,
            "SunMoonTable: node step must be finite and > 0 s, got {node_step_s}"
        );
        let segments = (span_s / node_step_s).ceil() as usize + MARGIN_NODES;
        let t0 = tdb_centuries_j2000(&epoch);
        let dt = DIFF_HALF_STEP_S.min(0.25 * node_step_s);
        let scale = node_step_s / (2.0 * dt);
        let at = |t_s: f64| {
            let (s, m) = sun_moon_position_j2000(t0 + t_s / CENTURY_S);
            (frame * s, frame * m)
        };
        let nodes = (0..=segments)
            .map(|k| {
                let t = k as f64 * node_step_s;
                let (sun, moon) = at(t);
                let (sun_p, moon_p) = at(t + dt);
                let (sun_m, moon_m) = at(t - dt);
                Node {
                    sun,
                    sun_dh: (sun_p - sun_m) * scale,
                    moon,
                    moon_dh: (moon_p - moon_m) * scale,
                }
            })
            .collect();
        Self {
            epoch,
            step_s: node_step_s,
            inv_step: 1.0 / node_step_s,
            end_s: segments as f64 * node_step_s,
            frame,
            nodes,
        }
    }

    /// The epoch of `t_s = 0`.
    pub fn epoch(&self) -> Epoch {
        self.epoch
    }

    /// The J2000 → table-frame DCM.
    pub fn frame(&self) -> &Matrix3<f64> {
        &self.frame
    }

    /// Spacing of the nodes (s).
    pub fn node_step_s(&self) -> f64 {
        self.step_s
    }

    /// The last tabulated time (s after the epoch); the table covers `[0, end_s()]`.
    pub fn end_s(&self) -> f64 {
        self.end_s
    }

    /// Whether `t_s` lies within the tabulated range.
    pub fn covers(&self, t_s: f64) -> bool {
        (0.0..=self.end_s).contains(&t_s)
    }

    /// Segment index and normalised time s ∈ [0, 1] in it.
    #[inline]
    fn locate(&self, t_s: f64) -> (usize, f64) {
        debug_assert!(
            t_s >= -1e-6 && t_s <= self.end_s + 1e-6,
            "SunMoonTable: t = {t_s} s is outside the tabulated range [0, {}] s after {}; \
             build the table with a longer span",
            self.end_s,
            self.epoch
        );
        let last = self.nodes.len() - 2;
        let x = (t_s * self.inv_step).clamp(0.0, (last + 1) as f64);
        let i = (x as usize).min(last);
        (i, x - i as f64)
    }

    /// Cubic Hermite basis (h00, h10, h01, h11) at s ∈ [0, 1].
    #[inline]
    fn basis(s: f64) -> [f64; 4] {
        let s2 = s * s;
        let s3 = s2 * s;
        [
            2.0 * s3 - 3.0 * s2 + 1.0,
            s3 - 2.0 * s2 + s,
            -2.0 * s3 + 3.0 * s2,
            s3 - s2,
        ]
    }

    /// Geocentric Sun (m, table frame) at `t_s` seconds after the epoch.
    #[inline]
    pub fn sun(&self, t_s: f64) -> Vector3<f64> {
        let (i, s) = self.locate(t_s);
        let [a, b, c, d] = Self::basis(s);
        let (n0, n1) = (&self.nodes[i], &self.nodes[i + 1]);
        n0.sun * a + n0.sun_dh * b + n1.sun * c + n1.sun_dh * d
    }

    /// Geocentric Moon (m, table frame) at `t_s` seconds after the epoch.
    #[inline]
    pub fn moon(&self, t_s: f64) -> Vector3<f64> {
        let (i, s) = self.locate(t_s);
        let [a, b, c, d] = Self::basis(s);
        let (n0, n1) = (&self.nodes[i], &self.nodes[i + 1]);
        n0.moon * a + n0.moon_dh * b + n1.moon * c + n1.moon_dh * d
    }

    /// Both at once (one index computation): `(sun, moon)`.
    #[inline]
    pub fn sun_moon(&self, t_s: f64) -> (Vector3<f64>, Vector3<f64>) {
        let (i, s) = self.locate(t_s);
        let [a, b, c, d] = Self::basis(s);
        let (n0, n1) = (&self.nodes[i], &self.nodes[i + 1]);
        (
            n0.sun * a + n0.sun_dh * b + n1.sun * c + n1.sun_dh * d,
            n0.moon * a + n0.moon_dh * b + n1.moon * c + n1.moon_dh * d,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances_are_plausible() {
        for k in 0..200 {
            let t = 0.15 + k as f64 * 1e-3;
            let (s, m) = sun_moon_position_j2000(t);
            assert!(
                (0.983 * AU..1.017 * AU).contains(&s.norm()),
                "{}",
                s.norm() / AU
            );
            assert!((356e6..407e6).contains(&m.norm()), "{}", m.norm());
            assert!((sun_position_j2000(t) - s).norm() < 1e-3);
            assert!((moon_position_j2000(t) - m).norm() < 1e-6);
        }
    }

    #[test]
    fn sun_near_the_equinox_direction_at_march_equinox() {
        // 2017-03-20T10:29 UTC: the Sun crosses the equator of date at RA ≈ 0 of date.
        let e = crate::time::parse_utc("2017-03-20T10:29:00Z").unwrap();
        let (s, _) = sun_moon_j2000(&e);
        let s = crate::precession::j2000_to_mean_of_epoch(&e) * s;
        assert!(
            s.z.abs() / s.norm() < 2e-4,
            "declination {}",
            s.z / s.norm()
        );
        assert!(s.x > 0.0 && s.y.abs() / s.norm() < 5e-4);
    }

    #[test]
    fn table_end_and_cover() {
        let e = crate::time::parse_utc("2017-01-01T00:00:00Z").unwrap();
        let tab = SunMoonTable::new(e, 10_000.0, 3600.0, Matrix3::identity());
        assert_eq!(tab.end_s(), 5.0 * 3600.0);
        assert!(tab.covers(0.0) && tab.covers(18_000.0) && !tab.covers(18_000.1));
        assert!((tab.sun(0.0) - sun_moon_j2000(&e).0).norm() < 1e-3);
        assert!((tab.moon(tab.end_s()) - tab.sun_moon(tab.end_s()).1).norm() == 0.0);
    }

    #[test]
    #[cfg(debug_assertions)]
    #[should_panic(expected = "outside the tabulated range")]
    fn table_panics_out_of_range_in_debug() {
        let e = crate::time::parse_utc("2017-01-01T00:00:00Z").unwrap();
        let tab = SunMoonTable::new(e, 3600.0, 3600.0, Matrix3::identity());
        let _ = tab.moon(1e6);
    }
}
