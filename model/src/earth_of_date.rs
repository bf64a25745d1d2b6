//! The Earth of date seen from the scenario's inertial frame: the true equator of date and the
//! true-of-date Earth-fixed frame (precession, nutation and Earth rotation), as one slowly
//! varying rotation `E(t)` beside the uniform rotation the model already has.
//!
//! The scenario frame `g` is the mean equator and equinox of the epoch (docs/architecture.md §2;
//! `P0 = P(T_epoch)` from J2000). The true equator and equinox of date is `N(t) P(t)` from J2000
//! ([`crate::nutation::precession_nutation`]), so from `g` it is `N(t) P(t) P0ᵀ`; the true-of-date
//! Earth-fixed frame (polar motion neglected) turns from it by the apparent sidereal time GAST(t)
//! ([`crate::nutation::gast_rad`]). Writing GAST(t) = θ_G0 + ω_E t + δ(t), with θ_G0 = GMST(epoch)
//! and ω_E the inertial rotation rate the model uses for the fixed frame,
//!
//! ```text
//! C_eg(t) = C3(θ_G0 + ω_E t) E(t),      E(t) = C3(δ(t)) N(t) P(t) P0ᵀ
//! ```
//!
//! `E` is a rotation of at most a few 10⁻⁴ rad that changes by ≈ 10⁻⁹ rad per hour (general
//! precession, 50″/yr; nutation, 17″ at 18.6 years down to 0.2″ at 13.7 days; δ holds the
//! equation of the equinoxes and the difference between ω_E and the IAU-1982 sidereal rate
//! over the mean equinox of date). Its third row is the true pole of date in `g`. Each factor of
//! the model keeps its uniform rotation `C3(θ0 + ω_E t)`, whose sines and cosines the integrator
//! advances exactly, and multiplies by `E(t)`, tabulated at equal nodes and interpolated
//! linearly: the interpolation error is below 10⁻¹⁰ rad (the shortest significant nutation
//! term, 0.23″ at 13.66 days, bends by (2πh/P)²/8 of its amplitude between hourly nodes).
//!
//! UT1 is taken equal to UTC in GMST (`crate::time`); a leap second inside the span would show
//! as a step of 1 s of Earth rotation in δ (none has been announced after 2016-12-31).

use std::f64::consts::{PI, TAU};

use hifitime::{Epoch, Unit};
use nalgebra::{Matrix3, Vector3};

use crate::constants::OMEGA_EARTH;
use crate::nutation::{
    equation_of_equinoxes, gast_rad, nutation_iau1980, nutation_matrix, precession_nutation,
};
use crate::precession::{mean_obliquity, precession_j2000_to_mean_of_date};
use crate::rotation::c3;
use crate::time::{gmst_rad, tt_centuries_j2000};

/// The Earth's orientation of date at one instant, each part from the very function the truth
/// takes it from (GMST for the Earth-fixed frame at the epoch, the precession for the scenario
/// frame, and the series [`earth_of_date_exact`] evaluates), so that printing it
/// (`geokeep ephemeris`) shows what the truth uses and lets it be checked against other
/// implementations. Angles in rad; the matrices are passive (`r_of_date = M r`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EarthOrientation {
    /// Greenwich mean sidereal time, IAU 1982, UT1 taken equal to UTC ([`gmst_rad`]).
    pub gmst_rad: f64,
    /// Greenwich apparent sidereal time, GMST + the equation of the equinoxes ([`gast_rad`]).
    pub gast_rad: f64,
    /// The equation of the equinoxes, IAU 1994 ([`equation_of_equinoxes`]).
    pub equation_of_equinoxes_rad: f64,
    /// The nutation in longitude Δψ, IAU 1980 ([`nutation_iau1980`]).
    pub nutation_dpsi_rad: f64,
    /// The nutation in obliquity Δε, IAU 1980 ([`nutation_iau1980`]).
    pub nutation_deps_rad: f64,
    /// The mean obliquity of the ecliptic ε_A, IAU 1976 ([`mean_obliquity`]).
    pub mean_obliquity_rad: f64,
    /// `P`: the mean equator and equinox of J2000 to those of date, IAU 1976
    /// ([`precession_j2000_to_mean_of_date`]).
    pub precession: Matrix3<f64>,
    /// `N`: the mean equator and equinox of date to the true ones ([`nutation_matrix`]).
    pub nutation: Matrix3<f64>,
    /// `N P`: J2000 to the true equator and equinox of date ([`precession_nutation`]).
    pub precession_nutation: Matrix3<f64>,
}

impl EarthOrientation {
    /// The orientation at `epoch`: TT (leap seconds included) for the series, UT1 = UTC for
    /// the sidereal times, as everywhere in the model.
    pub fn at(epoch: &Epoch) -> Self {
        let t = tt_centuries_j2000(epoch);
        let (dpsi, deps) = nutation_iau1980(t);
        Self {
            gmst_rad: gmst_rad(epoch),
            gast_rad: gast_rad(epoch),
            equation_of_equinoxes_rad: equation_of_equinoxes(t),
            nutation_dpsi_rad: dpsi,
            nutation_deps_rad: deps,
            mean_obliquity_rad: mean_obliquity(t),
            precession: precession_j2000_to_mean_of_date(t),
            nutation: nutation_matrix(t),
            precession_nutation: precession_nutation(t),
        }
    }
}

/// `E(t)` evaluated from the series (no table): the rotation from the scenario frame (`frame` =
/// J2000 → mean of epoch, `gmst0` = GMST of the epoch) to the true equator of date, turned about
/// its pole by δ(t) = GAST(t) − gmst0 − ω_E t (see the module docs).
pub fn earth_of_date_exact(
    epoch: Epoch,
    t_s: f64,
    frame: &Matrix3<f64>,
    gmst0: f64,
) -> Matrix3<f64> {
    let e = epoch + t_s * Unit::Second;
    let np = precession_nutation(tt_centuries_j2000(&e));
    let delta = (gast_rad(&e) - gmst0 - OMEGA_EARTH * t_s + PI).rem_euclid(TAU) - PI;
    c3(delta) * np * frame.transpose()
}

/// `E(t)` tabulated at equally spaced nodes over a span and interpolated linearly (see the
/// module docs). Time `t_s` is in SI seconds (TT) since the epoch; outside `[0, end_s()]` the
/// end value is held.
#[derive(Debug, Clone)]
pub struct EarthOfDate {
    step_s: f64,
    inv_step: f64,
    end_s: f64,
    nodes: Vec<Matrix3<f64>>,
}

impl EarthOfDate {
    /// Tabulates `E` from `epoch` over at least `span_s` seconds with nodes every `node_step_s`
    /// seconds, for the scenario frame `frame` (J2000 → mean equator and equinox of the epoch)
    /// and the Greenwich angle `gmst0` the model uses at t = 0.
    ///
    /// # Panics
    /// If `span_s` is negative or not finite, or `node_step_s` is not positive and finite.
    pub fn new(
        epoch: Epoch,
        span_s: f64,
        node_step_s: f64,
        frame: &Matrix3<f64>,
        gmst0: f64,
    ) -> Self {
        assert!(
            span_s.is_finite() && span_s >= 0.0,
            "EarthOfDate: span must be finite and ≥ 0 s, got {span_s}"
        );
        assert!(
            node_step_s.is_finite() && node_step_s > 0.0,
            "EarthOfDate: node step must be finite and > 0 s, got {node_step_s}"
        );
        let segments = ((span_s / node_step_s).ceil() as usize).max(1);
        let nodes = (0..=segments)
            .map(|k| earth_of_date_exact(epoch, k as f64 * node_step_s, frame, gmst0))
            .collect();
        Self {
            step_s: node_step_s,
            inv_step: 1.0 / node_step_s,
            end_s: segments as f64 * node_step_s,
            nodes,
        }
    }

    /// The last tabulated time (s after the epoch).
    pub fn end_s(&self) -> f64 {
        self.end_s
    }

    /// Spacing of the nodes (s).
    pub fn node_step_s(&self) -> f64 {
        self.step_s
    }

    /// Segment index and normalised time in it.
    #[inline]
    fn locate(&self, t_s: f64) -> (usize, f64) {
        let last = self.nodes.len() - 2;
        let x = (t_s * self.inv_step).clamp(0.0, (last + 1) as f64);
        let i = (x as usize).min(last);
        (i, x - i as f64)
    }

    /// `E(t)`: the scenario frame to the true equator of date, turned by δ(t) (module docs).
    #[inline]
    pub fn at(&self, t_s: f64) -> Matrix3<f64> {
        let (i, s) = self.locate(t_s);
        self.nodes[i] * (1.0 - s) + self.nodes[i + 1] * s
    }

    /// `Ė(t)` (1/s), the slope of the interpolant.
    #[inline]
    pub fn rate(&self, t_s: f64) -> Matrix3<f64> {
        let (i, _) = self.locate(t_s);
        (self.nodes[i + 1] - self.nodes[i]) * self.inv_step
    }

    /// The true pole of date (the Earth's rotation axis) as a unit vector in the scenario frame.
    pub fn pole(&self, t_s: f64) -> Vector3<f64> {
        let e = self.at(t_s);
        Vector3::new(e[(2, 0)], e[(2, 1)], e[(2, 2)]).normalize()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::constants::{ARCSEC, DAY_S};
    use crate::nutation::{equation_of_equinoxes, nutation_iau1980};
    use crate::precession::{j2000_to_mean_of_epoch, mean_obliquity};
    use crate::time::{gmst_rad, parse_utc};

    fn setup() -> (Epoch, Matrix3<f64>, f64) {
        let e = parse_utc("2017-01-01T00:00:00Z").unwrap();
        (e, j2000_to_mean_of_epoch(&e), gmst_rad(&e))
    }

    #[test]
    fn earth_fixed_frame_is_gast_times_np() {
        // C3(gmst0 + ω_E t) E(t) must equal C3(GAST(t)) N P P0ᵀ at any t, the definition.
        let (e0, p0, g0) = setup();
        for days in [0.0, 0.37, 100.0, 425.0] {
            let t = days * DAY_S;
            let e = e0 + t * Unit::Second;
            let lhs = c3(g0 + OMEGA_EARTH * t) * earth_of_date_exact(e0, t, &p0, g0);
            let rhs =
                c3(gast_rad(&e)) * precession_nutation(tt_centuries_j2000(&e)) * p0.transpose();
            assert!(
                (lhs - rhs).norm() < 1e-12,
                "day {days}: {:e}",
                (lhs - rhs).norm()
            );
        }
    }

    #[test]
    fn at_the_epoch_e_is_the_nutation_and_the_equation_of_the_equinoxes() {
        // P P0ᵀ = I at t = 0, so E(0) = C3(E_eq) N: the pole of date is off the mean pole by the
        // nutation, Δε about the equinox and Δψ sin ε_A about the solstice axis.
        let (e0, p0, g0) = setup();
        let t = tt_centuries_j2000(&e0);
        let (dpsi, deps) = nutation_iau1980(t);
        let eps = mean_obliquity(t);
        let e = earth_of_date_exact(e0, 0.0, &p0, g0);
        let pole = Vector3::new(e[(2, 0)], e[(2, 1)], e[(2, 2)]);
        // N's third row ≈ (Δψ sin ε, Δε, 1) to first order (the second-order terms, e.g.
        // Δψ Δε cos ε, are ≈ 1e-9).
        assert!(
            (pole.x - dpsi * eps.sin()).abs() < 5e-9,
            "{} vs {}",
            pole.x,
            dpsi * eps.sin()
        );
        assert!((pole.y - deps).abs() < 5e-9, "{} vs {}", pole.y, deps);
        // The rotation about the pole: E_eq − Δψ cos ε (N's own) ≈ 0 to first order, since
        // N turns the equinox by −Δψ cos ε and C3(δ(0)) = C3(E_eq) turns it back.
        let about_pole = (e[(0, 1)] - e[(1, 0)]) * 0.5;
        let want = equation_of_equinoxes(t) - dpsi * eps.cos();
        assert!((about_pole - want).abs() < 5e-9, "{about_pole} vs {want}");
        assert!(want.abs() < 0.01 * ARCSEC);
    }

    #[test]
    fn the_printed_orientation_is_the_one_the_truth_tabulates() {
        // E(0) from the scenario's frame and Greenwich angle, rebuilt from the printed parts:
        // C3(GAST − GMST) N P P0ᵀ with P0 = P, the frame of a scenario starting at that epoch.
        let (e0, p0, g0) = setup();
        let o = EarthOrientation::at(&e0);
        assert_eq!(o.precession, p0);
        assert_eq!(o.gmst_rad, g0);
        assert_eq!(o.precession_nutation, o.nutation * o.precession);
        let rebuilt =
            c3(o.gast_rad - o.gmst_rad) * o.precession_nutation * o.precession.transpose();
        let truth = earth_of_date_exact(e0, 0.0, &p0, g0);
        assert!((rebuilt - truth).amax() < 1e-15, "{rebuilt} vs {truth}");
        let eq = (o.gast_rad - o.gmst_rad + PI).rem_euclid(TAU) - PI;
        assert!((eq - o.equation_of_equinoxes_rad).abs() < 1e-15);
        let n = crate::nutation::nutation_matrix_from(
            o.mean_obliquity_rad,
            o.nutation_dpsi_rad,
            o.nutation_deps_rad,
        );
        assert_eq!(n, o.nutation);
    }

    #[test]
    fn table_interpolates_the_series() {
        let (e0, p0, g0) = setup();
        let span = 30.0 * DAY_S;
        let table = EarthOfDate::new(e0, span, 3600.0, &p0, g0);
        let mut worst: f64 = 0.0;
        let mut worst_rate: f64 = 0.0;
        for k in 0..200 {
            let t = k as f64 * span / 200.0 + 1234.5;
            let exact = earth_of_date_exact(e0, t, &p0, g0);
            worst = worst.max((table.at(t) - exact).amax());
            let h = 60.0;
            let fd = (earth_of_date_exact(e0, t + h, &p0, g0)
                - earth_of_date_exact(e0, t - h, &p0, g0))
                / (2.0 * h);
            worst_rate = worst_rate.max((table.rate(t) - fd).amax());
        }
        assert!(worst < 1e-10, "interpolation error {worst:e}");
        // The rate is ~1e-11 /s; the chord's slope differs from the derivative by at most half a
        // node step times the second derivative (≈ 3e-17 /s² from the 13.66-day term).
        assert!(worst_rate < 1e-13, "rate error {worst_rate:e}");
        // Orthonormal to round-off and a small rotation.
        let m = table.at(0.5 * span);
        assert!((m * m.transpose() - Matrix3::identity()).norm() < 1e-13);
        assert!((m - Matrix3::identity()).amax() < 2e-4);
    }

    #[test]
    fn the_pole_moves_by_precession_and_nutation() {
        // Over 425 days from 2017-01-01 the true pole moves by the precession in declination
        // (20.04″/yr, so ≈ 23.3″) plus the change of the nutation, a few arcseconds.
        let (e0, p0, g0) = setup();
        let span = 425.0 * DAY_S;
        let table = EarthOfDate::new(e0, span, 3600.0, &p0, g0);
        let a = table.pole(0.0);
        let b = table.pole(span);
        let moved = a.cross(&b).norm().asin() / ARCSEC;
        let from_mean = (0..=425)
            .map(|d| {
                table
                    .pole(d as f64 * DAY_S)
                    .cross(&Vector3::z())
                    .norm()
                    .asin()
                    / ARCSEC
            })
            .fold(0.0_f64, f64::max);
        eprintln!(
            "425 days from 2017-01-01: the true pole moves {moved:.2}″ ({:.5}°); it is at most \
             {from_mean:.2}″ ({:.5}°) from the mean pole of the epoch",
            moved / 3600.0,
            from_mean / 3600.0
        );
        assert!(moved > 15.0 && moved < 35.0, "pole moved {moved}″");
        // The mean pole of date alone moves by the precession: P(t) P0ᵀ's third row.
        let e1 = e0 + span * Unit::Second;
        let pm = crate::precession::precession_j2000_to_mean_of_date(tt_centuries_j2000(&e1))
            * p0.transpose();
        let mean_moved = pm[(2, 2)].acos() / ARCSEC;
        assert!(
            (mean_moved - 20.04 * 425.0 / 365.25).abs() < 0.1,
            "mean pole moved {mean_moved}″"
        );
    }
}
