//! The discrete algebraic Riccati equation (DARE) behind the terminal cost `P` of the MPC
//! (paper eq. 10) and the LQR baseline:
//!
//! ```text
//! P = Q + Aᵀ P A − Aᵀ P B (R + Bᵀ P B)⁻¹ Bᵀ P A,     K = (R + Bᵀ P B)⁻¹ Bᵀ P A,  u = −K x.
//! ```
//!
//! # Method
//!
//! The **structured doubling algorithm** (SDA; Chu, Fan & Lin, *Linear Algebra Appl.* 396,
//! 2005), followed by Newton (Hewer) refinement steps in residual-correction form.
//!
//! SDA needs no stabilising initial gain — which Newton–Kleinman does, and which is awkward to
//! find for the GEO model whose along-track mode is a double integrator and whose wheel modes
//! sit on the unit circle — and it converges quadratically from `H₀ = Q`, `G₀ = B R⁻¹ Bᵀ`,
//! `A₀ = A`:
//!
//! ```text
//! W_k = I + G_k H_k,
//! A_{k+1} = A_k W_k⁻¹ A_k,  G_{k+1} = G_k + A_k W_k⁻¹ G_k A_kᵀ,  H_{k+1} = H_k + A_kᵀ H_k W_k⁻¹ A_k,
//! ```
//!
//! with `H_k → P`. Only linear solves with `W_k` appear (no inverse of A, which may be singular).
//! Each refinement step then solves the Stein equation of the Newton correction,
//! `ΔP − A_Kᵀ ΔP A_K = Res(P)`, `A_K = A − B K`, by Smith's doubling; this removes the
//! rounding that the doubling accumulates when the state scales differ by many orders of
//! magnitude (metres versus radians in the GEO model).
//!
//! Requirements: `R = Rᵀ > 0`, `Q = Qᵀ ≥ 0`, `(A, B)` stabilisable and `(Q^{1/2}, A)`
//! detectable (then the stabilising solution is the unique positive semidefinite one and the
//! doubling converges to it). The result is checked to be stabilising (ρ(A − BK) < 1); an
//! undetectable case shows up as [`RiccatiError::NotStabilising`].

use nalgebra::{DMatrix, SMatrix};
use thiserror::Error;

/// Why a DARE could not be solved.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum RiccatiError {
    /// Matrices of non-conforming sizes.
    #[error("dimension mismatch: {0}")]
    Dimension(String),
    /// NaN or infinity in the data.
    #[error("non-finite entry in {0}")]
    NonFinite(&'static str),
    /// `R` is not symmetric positive definite.
    #[error("R is not symmetric positive definite")]
    RNotPositiveDefinite,
    /// `Q` is not symmetric.
    #[error("Q is not symmetric")]
    QNotSymmetric,
    /// A linear solve in the iteration failed.
    #[error("singular matrix at doubling step {0}")]
    Singular(usize),
    /// The iteration did not converge.
    #[error("no convergence after {iterations} doubling steps (last relative change {change:e})")]
    NoConvergence {
        /// Steps taken.
        iterations: usize,
        /// Relative change of the last step.
        change: f64,
    },
    /// The result does not stabilise `A − B K` (typically `(A, B)` not stabilisable or a
    /// unit-circle mode that `Q` does not see).
    #[error("the solution is not stabilising: spectral radius of A − BK = {0}")]
    NotStabilising(f64),
}

/// Iteration controls of [`dare_with`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DareOptions {
    /// Stop doubling when `‖H_{k+1} − H_k‖ ≤ tol ‖H_{k+1}‖`.
    pub tol: f64,
    /// Maximum doubling steps.
    pub max_iter: usize,
    /// Newton refinement steps after the doubling (0 to skip).
    pub refine_steps: usize,
    /// Accept `ρ(A − BK) < 1 + marginal_tol` instead of `< 1`. A mode on the unit circle that
    /// the cost does not see (a wheel-speed integrator with zero weight) is left where it is
    /// by the minimal solution P, which is then still a valid terminal cost though not a
    /// stabilising gain. 0 (the default) demands a stabilising solution.
    pub marginal_tol: f64,
}

impl Default for DareOptions {
    fn default() -> Self {
        Self {
            tol: 1e-15,
            max_iter: 200,
            refine_steps: 2,
            marginal_tol: 0.0,
        }
    }
}

/// Solution and diagnostics of [`dare_with`].
#[derive(Debug, Clone)]
pub struct DareSolution {
    /// The stabilising solution P (symmetric).
    pub p: DMatrix<f64>,
    /// The gain `K = (R + Bᵀ P B)⁻¹ Bᵀ P A` (u = −K x).
    pub k: DMatrix<f64>,
    /// Doubling steps taken.
    pub iterations: usize,
    /// Relative residual (see [`dare_relative_residual`]).
    pub relative_residual: f64,
    /// Spectral radius of `A − B K`.
    pub spectral_radius: f64,
}

fn check_finite(name: &'static str, m: &DMatrix<f64>) -> Result<(), RiccatiError> {
    if m.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(RiccatiError::NonFinite(name))
    }
}

fn sym(m: &DMatrix<f64>) -> DMatrix<f64> {
    (m + m.transpose()) * 0.5
}

/// `K = (R + Bᵀ P B)⁻¹ Bᵀ P A`.
pub fn dare_gain(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    r: &DMatrix<f64>,
    p: &DMatrix<f64>,
) -> Option<DMatrix<f64>> {
    let bp = b.transpose() * p;
    let s = sym(&(r + &bp * b));
    let rhs = &bp * a;
    match s.clone().cholesky() {
        Some(c) => Some(c.solve(&rhs)),
        None => s.lu().solve(&rhs),
    }
}

/// The DARE residual `Q + AᵀPA − P − AᵀPB (R + BᵀPB)⁻¹ BᵀPA`.
pub fn dare_residual(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    p: &DMatrix<f64>,
) -> DMatrix<f64> {
    let (res, _) = residual_parts(a, b, q, r, p);
    res
}

/// Residual and the norm of the sum of the magnitudes of its terms.
fn residual_parts(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    p: &DMatrix<f64>,
) -> (DMatrix<f64>, f64) {
    let atpa = a.transpose() * p * a;
    let k = dare_gain(a, b, r, p)
        .unwrap_or_else(|| DMatrix::from_element(b.ncols(), a.ncols(), f64::NAN));
    let atpb = a.transpose() * p * b;
    let corr = &atpb * &k;
    let res = sym(&(q + &atpa - p - &corr));
    let scale = q.norm() + atpa.norm() + p.norm() + corr.norm();
    (res, scale)
}

/// `‖Res(P)‖_F / (‖Q‖_F + ‖AᵀPA‖_F + ‖P‖_F + ‖AᵀPB(R + BᵀPB)⁻¹BᵀPA‖_F)`.
pub fn dare_relative_residual(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    p: &DMatrix<f64>,
) -> f64 {
    let (res, scale) = residual_parts(a, b, q, r, p);
    if scale == 0.0 {
        res.norm()
    } else {
        res.norm() / scale
    }
}

/// Spectral radius of a square matrix (eigenvalues from the real Schur form).
pub fn spectral_radius(m: &DMatrix<f64>) -> f64 {
    m.complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max)
}

/// Solves `X − Fᵀ X F = M` by Smith's doubling (ρ(F) < 1).
fn stein(f: &DMatrix<f64>, m: &DMatrix<f64>, max_iter: usize) -> DMatrix<f64> {
    let mut x = m.clone();
    let mut fk = f.clone();
    for _ in 0..max_iter {
        let dx = fk.transpose() * &x * &fk;
        let done = dx.norm() <= 1e-17 * x.norm();
        x += dx;
        fk = &fk * &fk;
        if done {
            break;
        }
    }
    sym(&x)
}

/// Solves the DARE with default options; returns `(P, K)` with `u = −K x`.
pub fn dare(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<(DMatrix<f64>, DMatrix<f64>), RiccatiError> {
    dare_with(a, b, q, r, &DareOptions::default()).map(|s| (s.p, s.k))
}

/// [`dare`] for fixed-size matrices.
pub fn dare_fixed<const N: usize, const M: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SMatrix<f64, N, M>,
    q: &SMatrix<f64, N, N>,
    r: &SMatrix<f64, M, M>,
) -> Result<(SMatrix<f64, N, N>, SMatrix<f64, M, N>), RiccatiError> {
    dare_fixed_with(a, b, q, r, &DareOptions::default())
}

/// [`dare_with`] for fixed-size matrices.
pub fn dare_fixed_with<const N: usize, const M: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SMatrix<f64, N, M>,
    q: &SMatrix<f64, N, N>,
    r: &SMatrix<f64, M, M>,
    opts: &DareOptions,
) -> Result<(SMatrix<f64, N, N>, SMatrix<f64, M, N>), RiccatiError> {
    let d = |m: &[f64], rows, cols| DMatrix::from_column_slice(rows, cols, m);
    let s = dare_with(
        &d(a.as_slice(), N, N),
        &d(b.as_slice(), N, M),
        &d(q.as_slice(), N, N),
        &d(r.as_slice(), M, M),
        opts,
    )?;
    let (p, k) = (s.p, s.k);
    Ok((
        SMatrix::<f64, N, N>::from_column_slice(p.as_slice()),
        SMatrix::<f64, M, N>::from_column_slice(k.as_slice()),
    ))
}

/// Solves the DARE by structured doubling plus Newton refinement (see the module docs).
pub fn dare_with(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    opts: &DareOptions,
) -> Result<DareSolution, RiccatiError> {
    let n = a.nrows();
    let m = b.ncols();
    if a.ncols() != n || b.nrows() != n || q.shape() != (n, n) || r.shape() != (m, m) {
        return Err(RiccatiError::Dimension(format!(
            "A {:?}, B {:?}, Q {:?}, R {:?}",
            a.shape(),
            b.shape(),
            q.shape(),
            r.shape()
        )));
    }
    check_finite("A", a)?;
    check_finite("B", b)?;
    check_finite("Q", q)?;
    check_finite("R", r)?;
    let sym_tol = |x: &DMatrix<f64>| 1e-12 * x.norm().max(f64::MIN_POSITIVE);
    if (r - r.transpose()).norm() > sym_tol(r) {
        return Err(RiccatiError::RNotPositiveDefinite);
    }
    if (q - q.transpose()).norm() > sym_tol(q) {
        return Err(RiccatiError::QNotSymmetric);
    }
    let rc = sym(r)
        .cholesky()
        .ok_or(RiccatiError::RNotPositiveDefinite)?;
    let eye = DMatrix::<f64>::identity(n, n);
    let mut ak = a.clone();
    let mut gk = sym(&(b * rc.solve(&b.transpose())));
    let mut hk = sym(q);
    let mut iterations = 0;
    let mut change = f64::INFINITY;
    while iterations < opts.max_iter {
        iterations += 1;
        let w = &eye + &gk * &hk;
        let lu = w.lu();
        let wa = lu.solve(&ak).ok_or(RiccatiError::Singular(iterations))?;
        let wg = lu.solve(&gk).ok_or(RiccatiError::Singular(iterations))?;
        let h1 = sym(&(&hk + ak.transpose() * &hk * &wa));
        let g1 = sym(&(&gk + &ak * &wg * ak.transpose()));
        let a1 = &ak * &wa;
        check_finite("the doubling iterate", &h1)
            .map_err(|_| RiccatiError::Singular(iterations))?;
        change = (&h1 - &hk).norm() / h1.norm().max(f64::MIN_POSITIVE);
        hk = h1;
        gk = g1;
        ak = a1;
        if change <= opts.tol {
            break;
        }
    }
    if change > opts.tol.max(1e-10) {
        return Err(RiccatiError::NoConvergence { iterations, change });
    }
    let mut p = hk;
    let gain = |p: &DMatrix<f64>| dare_gain(a, b, r, p).ok_or(RiccatiError::Singular(iterations));
    let mut k = gain(&p)?;
    let mut rel = dare_relative_residual(a, b, q, r, &p);
    for _ in 0..opts.refine_steps {
        let acl = a - b * &k;
        if spectral_radius(&acl) >= 1.0 {
            break;
        }
        let res = dare_residual(a, b, q, r, &p);
        let dp = stein(&acl, &res, 200);
        let p_new = sym(&(&p + dp));
        let k_new = gain(&p_new)?;
        let rel_new = dare_relative_residual(a, b, q, r, &p_new);
        if rel_new.is_nan() || rel_new >= rel {
            break;
        }
        p = p_new;
        k = k_new;
        rel = rel_new;
    }
    let rho = spectral_radius(&(a - b * &k));
    if rho >= 1.0 + opts.marginal_tol {
        return Err(RiccatiError::NotStabilising(rho));
    }
    Ok(DareSolution {
        p,
        k,
        iterations,
        relative_residual: rel,
        spectral_radius: rho,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_bad_input() {
        let a = DMatrix::<f64>::identity(2, 2);
        let b = DMatrix::<f64>::identity(2, 1);
        let q = DMatrix::<f64>::identity(2, 2);
        let r = DMatrix::<f64>::from_element(1, 1, -1.0);
        assert_eq!(
            dare(&a, &b, &q, &r).unwrap_err(),
            RiccatiError::RNotPositiveDefinite
        );
        let r = DMatrix::<f64>::identity(2, 2);
        assert!(matches!(
            dare(&a, &b, &q, &r),
            Err(RiccatiError::Dimension(_))
        ));
    }
}
