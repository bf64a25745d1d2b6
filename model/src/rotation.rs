//! Principal rotations and small vector helpers (docs/architecture.md §2: passive, frame-to-frame
//! DCMs).
//!
//! `C1(a) = [[1,0,0],[0,c,s],[0,-s,c]]` and so on; `v_b = C_ba v_a`.

use nalgebra::{Matrix3, Vector3};

/// Principal rotation about axis 1 (passive): `C1(a)`.
pub fn c1(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, s, 0.0, -s, c)
}

/// Principal rotation about axis 2 (passive): `C2(a)`.
pub fn c2(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, 0.0, -s, 0.0, 1.0, 0.0, s, 0.0, c)
}

/// Principal rotation about axis 3 (passive): `C3(a)`.
pub fn c3(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0)
}

/// Cross-product matrix `v^×`, so that `v^× u = v × u`.
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// The inverse of [`skew`] applied to the antisymmetric projection `P_a(U) = ½(U − Uᵀ)`:
/// returns `P_a(U)^∨`.
pub fn vee_antisym(u: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(
        0.5 * (u[(2, 1)] - u[(1, 2)]),
        0.5 * (u[(0, 2)] - u[(2, 0)]),
        0.5 * (u[(1, 0)] - u[(0, 1)]),
    )
}

/// The 3-2-1 Euler angles of a DCM `C = C1(a1) C2(a2) C3(a3)` (rotate about axis 3, then 2,
/// then 1; paper §III-B), returned in body-axis order `[a1, a2, a3]` so that element `i` is the
/// rotation about axis `i`. For small angles `C ≈ I − [a1, a2, a3]^×`.
pub fn small_angles_321(c: &Matrix3<f64>) -> Vector3<f64> {
    // C = C1(x) C2(y) C3(z):
    // C[0][2] = -sin y, C[1][2] = sin x cos y, C[2][2] = cos x cos y,
    // C[0][1] = cos y sin z, C[0][0] = cos y cos z.
    let y = asin_small((-c[(0, 2)]).clamp(-1.0, 1.0));
    let x = atan2_small(c[(1, 2)], c[(2, 2)]);
    let z = atan2_small(c[(0, 1)], c[(0, 0)]);
    Vector3::new(x, y, z)
}

/// `asin(x)`, by its Taylor series to x⁷ when |x| < 10⁻² (the next term, 35x⁹/1152, is below
/// 3·10⁻¹⁸ |x|: exact to round-off) and by libm otherwise. Station and pointing errors are
/// 10⁻⁴ rad; the series is a few multiplications where libm's asin is tens of nanoseconds.
#[inline]
pub fn asin_small(x: f64) -> f64 {
    if x.abs() < 1e-2 {
        let x2 = x * x;
        x * (1.0 + x2 * (1.0 / 6.0 + x2 * (3.0 / 40.0 + x2 * (15.0 / 336.0))))
    } else {
        x.asin()
    }
}

/// `atan2(y, x)`, by the Taylor series of atan(y/x) to the 7th power when x > 0 and
/// |y| < 10⁻² x (the next term is below 1.2·10⁻¹⁹ of the result), by libm otherwise.
#[inline]
pub fn atan2_small(y: f64, x: f64) -> f64 {
    if x > 0.0 && y.abs() < 1e-2 * x {
        let t = y / x;
        let t2 = t * t;
        t * (1.0 - t2 * (1.0 / 3.0 - t2 * (1.0 / 5.0 - t2 * (1.0 / 7.0))))
    } else {
        y.atan2(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_angle_series_match_libm() {
        let mut worst: f64 = 0.0;
        for k in -2000..=2000 {
            let x = k as f64 * 0.99e-2 / 2000.0 + 1e-9;
            let e1 = (asin_small(x) - x.asin()).abs() / x.abs().max(1e-300);
            let e2 = (atan2_small(x, 1.3) - x.atan2(1.3)).abs() / x.atan2(1.3).abs();
            worst = worst.max(e1).max(e2);
        }
        assert!(worst < 4.0 * f64::EPSILON, "worst relative error {worst:e}");
        // Outside the series' range: libm.
        assert_eq!(asin_small(0.5), 0.5_f64.asin());
        assert_eq!(atan2_small(1.0, -2.0), 1.0_f64.atan2(-2.0));
        assert_eq!(atan2_small(0.5, 1.0), 0.5_f64.atan2(1.0));
    }

    #[test]
    fn principal_rotations_are_passive() {
        // Rotating the frame by +90° about 3 makes the old x axis appear at −y.
        let v = c3(std::f64::consts::FRAC_PI_2) * Vector3::x();
        assert!((v - Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-15);
        let v = c1(std::f64::consts::FRAC_PI_2) * Vector3::y();
        assert!((v - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-15);
        let v = c2(std::f64::consts::FRAC_PI_2) * Vector3::z();
        assert!((v - Vector3::new(-1.0, 0.0, 0.0)).norm() < 1e-15);
    }

    #[test]
    fn small_angles_round_trip() {
        let (x, y, z) = (0.01, -0.02, 0.03);
        let c = c1(x) * c2(y) * c3(z);
        let a = small_angles_321(&c);
        assert!((a - Vector3::new(x, y, z)).norm() < 1e-14);
        // and small rotations linearise to I − δθ^×
        let e = Vector3::new(1e-6, 2e-6, -3e-6);
        let c = c1(e.x) * c2(e.y) * c3(e.z);
        assert!((c - (Matrix3::identity() - skew(&e))).norm() < 1e-10); // second order: |e|² ≈ 1e-11
    }

    #[test]
    fn vee_inverts_skew() {
        let v = Vector3::new(0.3, -1.2, 2.0);
        assert!((vee_antisym(&skew(&v)) - v).norm() < 1e-15);
    }
}
