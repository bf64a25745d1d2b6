//! Keep-out half-spaces along an MPC's horizon: how a satellite of a coordinated fleet stays
//! away from its neighbours' predicted trajectories (docs/fleet.md §6).
//!
//! Two satellites at `r` and `p` are at least `d` apart when, for **any** unit vector `n`,
//! `nᵀ (r − p) ≥ d` (Cauchy–Schwarz). Linearised about the predicted positions `r̂` and `p`,
//! the half-space with `n = (r̂ − p)/‖r̂ − p‖` is the convex keep-out constraint of sequential
//! convex collision avoidance (Schulman et al. 2014; Morgan, Chung and Hadaeghi, JGCD 2014);
//! it is tangent to the keep-out sphere and exact to first order.
//!
//! The condensed QP's rows are built once and factored at set-up; only their bounds are data
//! (`crate::mpc::condense`). So instead of one row per neighbour whose coefficients change each
//! period, every horizon step carries [`KEEP_OUT_DIRECTIONS`] rows with **fixed** unit
//! directions `d_m` ([`keep_out_direction`]): eight in the radial/cross-track plane, 45° apart
//! (where e/i separation keeps co-located satellites apart), and ± along-track. A neighbour
//! bounds the row whose direction is nearest to `n` ([`KeepOut::add`]), with the separation
//! scaled by `c = d_mᵀ n` (≥ 0.678 over the sphere with these ten, the worst 42.7° out of the
//! radial/cross-track plane between two of its directions and the along-track one): `d_mᵀ (r − p) ≥ c d`. At the
//! predictions `d_mᵀ (r̂ − p) = c ‖r̂ − p‖`, so the row binds exactly when the predicted
//! distance is below `d`, as the tangent half-space does; it differs from it in the direction
//! it pushes (by the angle between `n` and `d_m`, at most 47°), and it is no longer a keep-out
//! for every `r`: a plan that moves sideways to `d_m` may come closer than `d` while keeping
//! the row. Unscaled (`d_mᵀ (r − p) ≥ d`, valid for every `r`) the rows bind at up to
//! `d / 0.678` and make the planner fire at full thrust for separations it does not need.
//! Rows no neighbour bounds stay open (`−∞`).
//!
//! Both satellites of a pair plan at once, each on the other's last prediction. Were each to
//! keep the whole separation from the other's prediction, both would move it and the pair
//! would overshoot by as much again. So each keeps **half** of it from the midpoint of the two
//! predictions, `d_mᵀ (r − (r̂ + p)/2) ≥ c d/2`: the buffered Voronoi cells of Zhou, Wang,
//! Bandyopadhyay and Schwager (IEEE RA-L 2017). The direction set is symmetric (`d_{m+4} =
//! −d_m`, `d_9 = −d_8`), so the other satellite bounds the opposite row about the same
//! midpoint, and two plans that keep their rows are `d` apart. Several neighbours on the same
//! side bound the same row by the tightest of them.
//!
//! The rows are soft, like the windows: each with its own slack in units of `d`, at the
//! windows' exact penalty, so that a fleet that starts too close, or a prediction the others
//! did not follow, never makes the QP infeasible; the honest measure is the distance on the
//! truth.

use nalgebra::Vector3;

/// Number of fixed keep-out directions per horizon step (module docs).
pub const KEEP_OUT_DIRECTIONS: usize = 10;

/// Keep-out direction `m` in the Hill frame (h1 radial, h2 along-track, h3 orbit normal):
/// `m < 8` is `(cos(mπ/4), 0, sin(mπ/4))` in the radial/cross-track plane, `8` and `9` are
/// `±h2`.
pub fn keep_out_direction(m: usize) -> Vector3<f64> {
    match m {
        // Written out, so that the opposite of each is exactly its negation.
        0..8 => {
            const H: f64 = std::f64::consts::FRAC_1_SQRT_2;
            const RING: [(f64, f64); 8] = [
                (1.0, 0.0),
                (H, H),
                (0.0, 1.0),
                (-H, H),
                (-1.0, 0.0),
                (-H, -H),
                (0.0, -1.0),
                (H, -H),
            ];
            let (c, s) = RING[m];
            Vector3::new(c, 0.0, s)
        }
        8 => Vector3::new(0.0, 1.0, 0.0),
        9 => Vector3::new(0.0, -1.0, 0.0),
        _ => panic!("keep-out direction {m} of {KEEP_OUT_DIRECTIONS}"),
    }
}

/// The direction of [`keep_out_direction`] nearest to `v` (the largest `d_mᵀ v`; the first
/// such one, so the choice is deterministic; direction 0 for `v = 0`).
pub fn nearest_direction(v: &Vector3<f64>) -> usize {
    let mut best = (0, f64::NEG_INFINITY);
    for m in 0..KEEP_OUT_DIRECTIONS {
        let c = keep_out_direction(m).dot(v);
        if c > best.1 {
            best = (m, c);
        }
    }
    best.0
}

/// The keep-out bounds of one control period (module docs): for each predicted position
/// x_1 … x_N of the horizon and each direction `d_m`, a lower bound on `d_mᵀ δr_h` of the
/// **planned state** (the state the controller is given, [`crate::controller::StepContext::x`],
/// a tracking error when the satellite tracks a target), in m; `−∞` where the row is open.
#[derive(Debug, Clone, PartialEq)]
pub struct KeepOut {
    /// `lower_m[k][m]`: the bound of direction `m` at x_{k+1}.
    pub lower_m: Vec<[f64; KEEP_OUT_DIRECTIONS]>,
}

impl KeepOut {
    /// Every row open, over a horizon of `n` steps.
    pub fn open(n: usize) -> Self {
        Self {
            lower_m: vec![[f64::NEG_INFINITY; KEEP_OUT_DIRECTIONS]; n],
        }
    }

    /// The horizon covered.
    pub fn len(&self) -> usize {
        self.lower_m.len()
    }

    /// Whether the horizon is empty.
    pub fn is_empty(&self) -> bool {
        self.lower_m.is_empty()
    }

    /// Whether every row is open.
    pub fn is_open(&self) -> bool {
        self.lower_m
            .iter()
            .all(|r| r.iter().all(|b| *b == f64::NEG_INFINITY))
    }

    /// Keeps step `k` on its side of a neighbour predicted at `neighbour` (the slot's Hill
    /// frame), half the separation `d` (m) from the midpoint of the two predictions, its own
    /// being `own` (module docs); `offset` is what the planned state leaves out of the position
    /// (the target's position at that time, zero without a target): the row is
    /// `d_mᵀ (x_pos + offset − (own + neighbour)/2) ≥ c d/2` for the direction `d_m` nearest
    /// to `n = (own − neighbour)/‖own − neighbour‖`, `c = d_mᵀ n`. Returns the direction
    /// bounded.
    pub fn add(
        &mut self,
        k: usize,
        own: &Vector3<f64>,
        neighbour: &Vector3<f64>,
        offset: &Vector3<f64>,
        d: f64,
    ) -> usize {
        let v = own - neighbour;
        let m = nearest_direction(&v);
        let dir = keep_out_direction(m);
        let c = if v.norm() > 0.0 {
            dir.dot(&v) / v.norm()
        } else {
            1.0
        };
        let mid = (own + neighbour) * 0.5;
        let bound = dir.dot(&mid) + 0.5 * c * d - dir.dot(offset);
        let row = &mut self.lower_m[k][m];
        *row = row.max(bound);
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_directions_are_unit_vectors_and_cover_the_sphere_within_the_documented_cosine() {
        for m in 0..KEEP_OUT_DIRECTIONS {
            assert!((keep_out_direction(m).norm() - 1.0).abs() < 1e-15);
        }
        // Over a fine grid of the sphere, the nearest direction is never further than the
        // module docs say (cos ≥ sin(atan(cos 22.5°)) = 0.6784), and the grid comes near it.
        let mut worst = 1.0_f64;
        for i in 0..=90 {
            for j in 0..180 {
                let (th, ph) = (i as f64 * std::f64::consts::PI / 90.0, j as f64 * 0.0349);
                let v = Vector3::new(th.sin() * ph.cos(), th.cos(), th.sin() * ph.sin());
                worst = worst.min(keep_out_direction(nearest_direction(&v)).dot(&v));
            }
        }
        assert!((0.6784..0.69).contains(&worst), "{worst}");
        for m in 0..8 {
            assert_eq!(keep_out_direction((m + 4) % 8), -keep_out_direction(m));
        }
        assert_eq!(keep_out_direction(9), -keep_out_direction(8));
    }

    #[test]
    fn a_neighbour_bounds_the_row_facing_away_from_it_by_half_the_separation_from_the_midpoint() {
        let mut k = KeepOut::open(3);
        assert!(k.is_open());
        let d = 5_000.0;
        // A neighbour 2 km below (radially) at step 1: the +radial row, 2.5 km above the
        // midpoint at 0.
        let own = Vector3::new(1_000.0, 0.0, 0.0);
        let nb = Vector3::new(-1_000.0, 0.0, 0.0);
        let m = k.add(1, &own, &nb, &Vector3::zeros(), d);
        assert_eq!(m, 0);
        assert_eq!(k.lower_m[1][0], 2_500.0);
        // The neighbour's own row about the same midpoint is the opposite one: the two rows
        // together keep the pair d apart.
        let mut other = KeepOut::open(3);
        assert_eq!(other.add(1, &nb, &own, &Vector3::zeros(), d), 4);
        assert_eq!(other.lower_m[1][4], 2_500.0);
        assert_eq!(keep_out_direction(4), -keep_out_direction(0));
        // A second neighbour on the same side, further: the bound stays the tightest.
        k.add(
            1,
            &own,
            &Vector3::new(-3_000.0, 0.0, 0.0),
            &Vector3::zeros(),
            d,
        );
        assert_eq!(k.lower_m[1][0], 2_500.0);
        // With a target offset of +500 m radial, the planned error needs 500 m less.
        let mut t = KeepOut::open(3);
        t.add(0, &own, &nb, &Vector3::new(500.0, 0.0, 0.0), d);
        assert_eq!(t.lower_m[0][0], 2_000.0);
        // A neighbour 4 km ahead: the −along-track row, −δr_2 ≥ −2 km + 2.5 km (2.5 km behind
        // the midpoint at +2 km).
        let m = k.add(
            2,
            &Vector3::zeros(),
            &Vector3::new(0.0, 4_000.0, 0.0),
            &Vector3::zeros(),
            d,
        );
        assert_eq!(m, 9);
        assert_eq!(k.lower_m[2][9], 500.0);
        assert!(!k.is_open());
        // Off a direction, the separation is scaled by the cosine: the row binds exactly when
        // the predictions are closer than d. Neighbour 3 km away at 10° from +radial in the
        // radial/along-track plane: the +radial row, c = cos 10°.
        let (s10, c10) = 10f64.to_radians().sin_cos();
        let own = Vector3::new(1_500.0 * c10, 1_500.0 * s10, 0.0);
        let mut a = KeepOut::open(1);
        assert_eq!(a.add(0, &own, &(-own), &Vector3::zeros(), d), 0);
        assert!((a.lower_m[0][0] - 2_500.0 * c10).abs() < 1e-9);
        // At the prediction the row falls short by c (d − 3 km)/2: it binds.
        assert!(own.x < a.lower_m[0][0]);
        let far = own * (6_000.0 / 3_000.0);
        let mut b = KeepOut::open(1);
        b.add(0, &far, &(-far), &Vector3::zeros(), d);
        assert!(far.x > b.lower_m[0][0], "6 km apart: the row holds");
    }
}
