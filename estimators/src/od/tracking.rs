//! Ground tracking: the stations, their two-way range and antenna angles, and the simulator
//! that measures the truth as it is integrated.
//!
//! A station is a geodetic (WGS-84) point on the true-of-date Earth-fixed frame of the truth
//! ([`earth_fixed`]): `C_eg(t) = C3(θ_G(t)) E(t)`, with the model's Greenwich angle θ_G and
//! the Earth of date `E(t)` when it is on (identity otherwise). The same function
//! ([`model_measurement`]) computes the measurement in the simulator and in the orbit
//! determination, so the stations are modelled exactly.

use geokeep_model::constants::geo_radius;
use geokeep_model::error::{require_non_negative, require_positive, ConfigError};
use geokeep_model::rng::SplitMix64;
use geokeep_model::rotation::c3;
use geokeep_model::truth::TruthModel;
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;
use std::sync::Arc;

/// The speed of light in vacuum (m/s).
pub const SPEED_OF_LIGHT: f64 = 299_792_458.0;

/// WGS-84 semi-major axis (m).
pub const WGS84_A: f64 = 6_378_137.0;

/// WGS-84 flattening.
pub const WGS84_F: f64 = 1.0 / 298.257_223_563;

/// The lowest elevation at which a station tracks (rad): 10°.
pub const MIN_ELEVATION_RAD: f64 = 10.0 * std::f64::consts::PI / 180.0;

/// A ground station: geodetic longitude (east positive) and latitude (deg) on WGS-84, and its
/// height above the ellipsoid (m).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Station {
    /// Name, for messages.
    pub name: String,
    /// Geodetic longitude (deg, east positive).
    pub lon_deg: f64,
    /// Geodetic latitude (deg).
    pub lat_deg: f64,
    /// Height above the WGS-84 ellipsoid (m).
    pub alt_m: f64,
}

/// The `[ground.tracking]` table: the stations and the measurement errors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrackingConfig {
    /// The tracking stations.
    pub stations: Vec<Station>,
    /// 1σ white noise of each two-way range (m).
    pub range_sigma_m: f64,
    /// 1σ of each station's range bias (m), drawn once per run and constant.
    pub range_bias_sigma_m: f64,
    /// 1σ white noise of the autotrack azimuth and elevation (deg).
    pub angle_sigma_deg: f64,
    /// Measurement interval (s): every station measures at `t = k interval_s`.
    pub interval_s: f64,
    /// Length of the orbit determination arc (days).
    pub arc_days: f64,
}

impl Default for TrackingConfig {
    fn default() -> Self {
        Self {
            stations: vec![
                Station {
                    name: "Redu".into(),
                    lon_deg: 5.145,
                    lat_deg: 50.002,
                    alt_m: 365.0,
                },
                Station {
                    name: "Kourou".into(),
                    lon_deg: -52.804,
                    lat_deg: 5.251,
                    alt_m: 14.0,
                },
            ],
            range_sigma_m: 2.0,
            range_bias_sigma_m: 5.0,
            angle_sigma_deg: 0.01,
            interval_s: 900.0,
            arc_days: 3.0,
        }
    }
}

impl TrackingConfig {
    /// Checks every field (named under `prefix`, e.g. `ground.tracking`), and that every
    /// station sees a geostationary satellite at `station_longitude_deg` above 10°.
    pub fn validate(&self, prefix: &str, station_longitude_deg: f64) -> Result<(), ConfigError> {
        let f = |k: &str| format!("{prefix}.{k}");
        if self.stations.is_empty() {
            return Err(ConfigError::invalid(
                f("stations"),
                "[]",
                "at least one station is required",
            ));
        }
        require_positive(&f("range_sigma_m"), self.range_sigma_m)?;
        require_non_negative(&f("range_bias_sigma_m"), self.range_bias_sigma_m)?;
        require_positive(&f("angle_sigma_deg"), self.angle_sigma_deg)?;
        require_positive(&f("interval_s"), self.interval_s)?;
        require_positive(&f("arc_days"), self.arc_days)?;
        if !station_longitude_deg.is_finite() {
            return Err(ConfigError::NonFinite {
                field: "station longitude".into(),
                value: station_longitude_deg.to_string(),
            });
        }
        let lon = station_longitude_deg.to_radians();
        let slot = Vector3::new(lon.cos(), lon.sin(), 0.0) * geo_radius();
        for (i, s) in self.stations.iter().enumerate() {
            let g = |k: &str| format!("{prefix}.stations[{i}].{k}");
            for (k, v) in [
                ("lon_deg", s.lon_deg),
                ("lat_deg", s.lat_deg),
                ("alt_m", s.alt_m),
            ] {
                if !v.is_finite() {
                    return Err(ConfigError::NonFinite {
                        field: g(k),
                        value: v.to_string(),
                    });
                }
            }
            if !(-90.0..=90.0).contains(&s.lat_deg) {
                return Err(ConfigError::invalid(
                    g("lat_deg"),
                    s.lat_deg,
                    "must be in [-90, 90]",
                ));
            }
            let site = Site::new(s);
            let el = site.elevation_earth_fixed(&slot);
            if el <= MIN_ELEVATION_RAD {
                return Err(ConfigError::invalid(
                    format!("{prefix}.stations[{i}]"),
                    format!("\"{}\"", s.name),
                    format!(
                        "sees the slot at longitude {station_longitude_deg}° at elevation {:.2}°, \
                         below the 10° minimum",
                        el.to_degrees()
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The angle noise σ (rad).
    pub fn angle_sigma_rad(&self) -> f64 {
        self.angle_sigma_deg.to_radians()
    }
}

/// A station's fixed geometry: its Earth-fixed position and local east-north-up axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Site {
    /// Position in the Earth-fixed frame (m).
    pub earth_fixed: Vector3<f64>,
    /// Rows: east, north and up (geodetic) in the Earth-fixed frame.
    pub enu: Matrix3<f64>,
}

impl Site {
    /// From geodetic coordinates on WGS-84.
    pub fn new(s: &Station) -> Self {
        let (sl, cl) = s.lon_deg.to_radians().sin_cos();
        let (sp, cp) = s.lat_deg.to_radians().sin_cos();
        let e2 = WGS84_F * (2.0 - WGS84_F);
        let n = WGS84_A / (1.0 - e2 * sp * sp).sqrt();
        let earth_fixed = Vector3::new(
            (n + s.alt_m) * cp * cl,
            (n + s.alt_m) * cp * sl,
            (n * (1.0 - e2) + s.alt_m) * sp,
        );
        let enu = Matrix3::new(-sl, cl, 0.0, -sp * cl, -sp * sl, cp, cp * cl, cp * sl, sp);
        Self { earth_fixed, enu }
    }

    /// Elevation (rad) of a point given in the Earth-fixed frame.
    pub fn elevation_earth_fixed(&self, p: &Vector3<f64>) -> f64 {
        let d = self.enu * (p - self.earth_fixed);
        (d.z / d.norm()).asin()
    }

    /// Position in the inertial frame `g` at `t`.
    pub fn position(&self, truth: &TruthModel, t: f64) -> Vector3<f64> {
        earth_fixed(truth, t).tr_mul(&self.earth_fixed)
    }
}

/// `C_eg(t)`: the inertial frame `g` to the (true-of-date when the Earth of date is on)
/// Earth-fixed frame of the truth, `C3(θ_G(t)) E(t)`.
pub fn earth_fixed(truth: &TruthModel, t: f64) -> Matrix3<f64> {
    let p = &truth.perturbations;
    let rot = c3(p.greenwich_angle(t));
    match p.of_date_at(t) {
        None => rot,
        Some(e) => rot * e,
    }
}

/// One tracking measurement: the two-way range and the autotrack angles of one station.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    /// Receive time (s since the epoch).
    pub t: f64,
    /// Index of the station in [`TrackingConfig::stations`].
    pub station: usize,
    /// Two-way range `c (t − t_transmit) / 2` (m), bias and noise included.
    pub range_m: f64,
    /// Topocentric azimuth from north through east (rad).
    pub azimuth_rad: f64,
    /// Topocentric elevation (rad).
    pub elevation_rad: f64,
}

/// The noise-free measurement of a station's site at receive time `t`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Predicted {
    /// Geometric two-way range `c (t − t_transmit) / 2` (m).
    pub range_m: f64,
    /// Azimuth (rad).
    pub azimuth_rad: f64,
    /// Elevation (rad).
    pub elevation_rad: f64,
    /// Bounce time at the satellite (s).
    pub t_bounce: f64,
}

/// The two-way range and angles at receive time `t` from `site`, with the satellite's
/// position at any time from `position(τ)` (the light time is solved by fixed-point
/// iteration: the downlink `t − t_b`, then the uplink `t_b − t_t`, the station on the
/// rotating Earth at each instant). The angles are those of the satellite at `t_b` seen from
/// the station at `t` in its local east-north-up frame.
pub fn model_measurement(
    truth: &TruthModel,
    site: &Site,
    t: f64,
    position: impl Fn(f64) -> Vector3<f64>,
) -> Predicted {
    let c_eg = earth_fixed(truth, t);
    let rs = c_eg.tr_mul(&site.earth_fixed);
    // The legs as lengths, not as differences of times since the epoch (whose rounding is
    // 10⁻¹¹ s, i.e. millimetres of range).
    let mut d = position(t) - rs;
    let mut down = d.norm();
    for _ in 0..4 {
        d = position(t - down / SPEED_OF_LIGHT) - rs;
        down = d.norm();
    }
    let tb = t - down / SPEED_OF_LIGHT;
    let rb = d + rs;
    let mut up = down;
    for _ in 0..3 {
        up = (rb - site.position(truth, tb - up / SPEED_OF_LIGHT)).norm();
    }
    let local = site.enu * (c_eg * d);
    Predicted {
        range_m: 0.5 * (down + up),
        azimuth_rad: local.x.atan2(local.y),
        elevation_rad: (local.z / local.norm()).asin(),
        t_bounce: tb,
    }
}

/// Cubic Hermite interpolation between `(t0, r0, v0)` and `(t1, r1, v1)`: position and
/// velocity at `t`.
pub fn hermite(
    (t0, r0, v0): (f64, &Vector3<f64>, &Vector3<f64>),
    (t1, r1, v1): (f64, &Vector3<f64>, &Vector3<f64>),
    t: f64,
) -> (Vector3<f64>, Vector3<f64>) {
    let h = t1 - t0;
    geokeep_model::truth::hermite(r0, v0, r1, v1, h, (t - t0) / h)
}

/// `a` wrapped into (−π, π].
pub fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let w = (a + PI).rem_euclid(TAU) - PI;
    if w == -PI {
        PI
    } else {
        w
    }
}

/// The samples the tracker keeps behind the latest one (s): the light time is below 0.3 s.
const BUFFER_S: f64 = 2.0;

/// Simulates the tracking measurements of the truth as it is integrated: call
/// [`Tracker::sample`] with the truth's position and velocity at the start and after every
/// integration step; every station measures at `t = k interval_s` (k ≥ 1 once the light time
/// lies within the samples) when it sees the satellite above 10°.
#[derive(Debug, Clone)]
pub struct Tracker {
    truth: Arc<TruthModel>,
    sites: Vec<Site>,
    interval: f64,
    range_sigma: f64,
    angle_sigma: f64,
    biases: Vec<f64>,
    rng: SplitMix64,
    buffer: VecDeque<(f64, Vector3<f64>, Vector3<f64>)>,
    next: u64,
    measurements: Vec<Measurement>,
}

impl Tracker {
    /// A tracker with the configured noise: each station's range bias is drawn first (in
    /// station order) from `seed`'s stream, then every measurement's noise.
    pub fn new(config: &TrackingConfig, truth: Arc<TruthModel>, seed: u64) -> Self {
        let mut rng = SplitMix64::new(seed);
        let biases = config
            .stations
            .iter()
            .map(|_| config.range_bias_sigma_m * rng.normal())
            .collect();
        Self {
            truth,
            sites: config.stations.iter().map(Site::new).collect(),
            interval: config.interval_s,
            range_sigma: config.range_sigma_m,
            angle_sigma: config.angle_sigma_rad(),
            biases,
            rng,
            buffer: VecDeque::new(),
            next: 1,
            measurements: Vec::new(),
        }
    }

    /// A tracker without noise or biases: the measurements are the model's exactly.
    pub fn noise_free(config: &TrackingConfig, truth: Arc<TruthModel>) -> Self {
        let mut t = Self::new(config, truth, 0);
        t.biases.iter_mut().for_each(|b| *b = 0.0);
        t.range_sigma = 0.0;
        t.angle_sigma = 0.0;
        t
    }

    /// The truth's position and velocity (inertial) at `t`, later than the previous sample.
    pub fn sample(&mut self, t: f64, r: &Vector3<f64>, v: &Vector3<f64>) {
        if let Some(&(tl, _, _)) = self.buffer.back() {
            if t <= tl {
                return;
            }
        }
        self.buffer.push_back((t, *r, *v));
        let t_first = self.buffer[0].0;
        loop {
            let td = self.next as f64 * self.interval;
            if td > t {
                break;
            }
            self.next += 1;
            self.measure(td, t_first);
        }
        // Later bounce times are within the light time of `t`.
        while self.buffer.len() > 2 && self.buffer[1].0 < t - BUFFER_S {
            self.buffer.pop_front();
        }
    }

    /// The satellite's position at `tau` from the buffer (clamped to its span).
    fn position(&self, tau: f64) -> Vector3<f64> {
        let b = &self.buffer;
        let i = b.partition_point(|s| s.0 <= tau).clamp(1, b.len() - 1);
        let (a, c) = (&b[i - 1], &b[i]);
        hermite((a.0, &a.1, &a.2), (c.0, &c.1, &c.2), tau).0
    }

    /// Every station's measurement at receive time `td`.
    fn measure(&mut self, td: f64, t_first: f64) {
        if self.buffer.len() < 2 {
            return;
        }
        for (k, site) in self.sites.iter().enumerate() {
            let p = model_measurement(&self.truth, site, td, |tau| self.position(tau));
            // The first measurement time whose bounce precedes the first sample is skipped.
            if p.t_bounce - 0.5 < t_first || p.elevation_rad <= MIN_ELEVATION_RAD {
                continue;
            }
            let m = Measurement {
                t: td,
                station: k,
                range_m: p.range_m + self.biases[k] + self.range_sigma * self.rng.normal(),
                azimuth_rad: wrap_angle(p.azimuth_rad + self.angle_sigma * self.rng.normal()),
                elevation_rad: p.elevation_rad + self.angle_sigma * self.rng.normal(),
            };
            self.measurements.push(m);
        }
    }

    /// Every measurement so far, in time order (stations in order at one time).
    pub fn measurements(&self) -> &[Measurement] {
        &self.measurements
    }

    /// The measurements received in `[t0, t1]`.
    pub fn arc(&self, t0: f64, t1: f64) -> &[Measurement] {
        let a = self.measurements.partition_point(|m| m.t < t0);
        let b = self.measurements.partition_point(|m| m.t <= t1);
        &self.measurements[a..b.max(a)]
    }

    /// The true range bias of each station (m).
    pub fn biases(&self) -> &[f64] {
        &self.biases
    }

    /// The stations' geometry, in station order.
    pub fn sites(&self) -> &[Site] {
        &self.sites
    }
}
