//! The DARE solver: closed-form scalar cases, a textbook 2×2 case against the Riccati
//! recursion, and the paper's GEO model (residual, stabilising gain).

use geokeep_controllers::riccati::{
    dare, dare_fixed, dare_relative_residual, dare_with, spectral_radius, DareOptions,
};
use geokeep_model::attitude::AttitudeLoopConfig;
use geokeep_model::forces::PerturbationConfig;
use geokeep_model::linear::{LinearModel, NU, NX};
use geokeep_model::truth::{IntegratorConfig, TruthModel};
use nalgebra::{DMatrix, SMatrix};

fn scalar(v: f64) -> DMatrix<f64> {
    DMatrix::from_element(1, 1, v)
}

#[test]
fn scalar_closed_form() {
    // P = q + a² r P / (r + b² P)  ⇒  b² P² + (r − q b² − a² r) P − q r = 0.
    for (a, b, q, r) in [
        (1.0, 1.0, 1.0, 1.0),
        (2.0, 1.0, 1.0, 1.0),
        (0.5, 2.0, 3.0, 0.1),
        (-1.3, 0.7, 1e-3, 1e4),
    ] {
        let (p, k) = dare(&scalar(a), &scalar(b), &scalar(q), &scalar(r)).unwrap();
        let bb = b * b;
        let c1 = r - q * bb - a * a * r;
        let exact = (-c1 + (c1 * c1 + 4.0 * bb * q * r).sqrt()) / (2.0 * bb);
        let kexact = b * exact * a / (r + bb * exact);
        assert!(
            (p[(0, 0)] - exact).abs() < 1e-12 * exact,
            "({a},{b},{q},{r}): {} vs {exact}",
            p[(0, 0)]
        );
        assert!((k[(0, 0)] - kexact).abs() < 1e-12 * kexact.abs());
        assert!((a - b * k[(0, 0)]).abs() < 1.0);
    }
    // The golden ratio for a = b = q = r = 1.
    let (p, _) = dare(&scalar(1.0), &scalar(1.0), &scalar(1.0), &scalar(1.0)).unwrap();
    assert!((p[(0, 0)] - (1.0 + 5f64.sqrt()) / 2.0).abs() < 1e-14);
}

#[test]
fn double_integrator_against_the_riccati_recursion() {
    // Discrete double integrator, h = 0.1 (e.g. Franklin, Powell & Workman).
    let h = 0.1;
    let a = SMatrix::<f64, 2, 2>::new(1.0, h, 0.0, 1.0);
    let b = SMatrix::<f64, 2, 1>::new(0.5 * h * h, h);
    let q = SMatrix::<f64, 2, 2>::new(1.0, 0.0, 0.0, 0.0); // position only: detectable
    let r = SMatrix::<f64, 1, 1>::new(0.01);
    let (p, k) = dare_fixed(&a, &b, &q, &r).unwrap();
    // Value iteration P ← Q + AᵀPA − AᵀPB(R + BᵀPB)⁻¹BᵀPA from P = Q.
    let mut pv = q;
    for _ in 0..20_000 {
        let s = r + b.transpose() * pv * b;
        let kk = s.try_inverse().unwrap() * b.transpose() * pv * a;
        pv = q + a.transpose() * pv * a - a.transpose() * pv * b * kk;
    }
    assert!((p - pv).norm() < 1e-10 * pv.norm(), "{p} vs {pv}");
    let acl = a - b * k;
    let rho = spectral_radius(&DMatrix::from_column_slice(2, 2, acl.as_slice()));
    assert!(rho < 1.0);
    assert!(p.symmetric_eigen().eigenvalues.min() > 0.0);
}

#[test]
fn unstable_and_non_detectable_cases() {
    // An unstable mode that Q hardly sees (detectable, barely): still stabilised.
    let a = DMatrix::from_row_slice(2, 2, &[1.2, 0.0, 0.0, 0.5]);
    let b = DMatrix::from_row_slice(2, 1, &[1.0, 1.0]);
    let r = scalar(1.0);
    let q = DMatrix::<f64>::identity(2, 2) * 1e-8;
    let (p, k) = dare(&a, &b, &q, &r).unwrap();
    assert!(spectral_radius(&(&a - &b * &k)) < 1.0);
    assert!(dare_relative_residual(&a, &b, &q, &r, &p) < 1e-13);
    // Q = 0: the doubling stays at the non-stabilising solution P = 0, which is reported.
    let q = DMatrix::zeros(2, 2);
    assert!(matches!(
        dare(&a, &b, &q, &r),
        Err(geokeep_controllers::riccati::RiccatiError::NotStabilising(
            _
        ))
    ));
    // A marginal mode that neither Q nor B sees: no stabilising solution.
    let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 0.5]);
    let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
    let q = DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 0.0, 1.0]);
    assert!(dare(&a, &b, &q, &r).is_err());
}

fn paper_q_r(lin: &LinearModel) -> (DMatrix<f64>, DMatrix<f64>) {
    let mut qd = vec![0.0; NX];
    qd[1] = 1e-3;
    qd[2] = 1e-3;
    for v in qd.iter_mut().skip(6).take(6) {
        *v = 1e-3;
    }
    for v in qd.iter_mut().skip(12).take(3) {
        *v = 1e-2;
    }
    let q = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(qd));
    let l = lin.torque_map();
    let l = DMatrix::from_column_slice(12, NU, l.as_slice());
    let r = DMatrix::<f64>::identity(NU, NU) * 1e4 + l.transpose() * l * 1e4;
    (q, r)
}

#[test]
fn paper_model_residual_and_stability() {
    let truth = TruthModel::at_epoch(
        "2017-01-01T00:00:00",
        3.0 * 86_400.0,
        &PerturbationConfig::none(),
        &AttitudeLoopConfig::default(),
        &IntegratorConfig {
            step_s: 5.0,
            ..IntegratorConfig::default()
        },
    )
    .unwrap();
    for (label, unit) in [("Q_r in m", 1.0), ("Q_r in km", 1e-6)] {
        let lin = LinearModel::new(&truth, 3600.0).unwrap();
        let a = DMatrix::from_column_slice(NX, NX, lin.a_d.as_slice());
        let b = DMatrix::from_column_slice(NX, NU, lin.b_d.as_slice());
        let (mut q, r) = paper_q_r(&lin);
        for i in 0..6 {
            q[(i, i)] *= unit;
        }
        let t0 = std::time::Instant::now();
        let sol = dare_with(&a, &b, &q, &r, &DareOptions::default()).unwrap();
        let el = t0.elapsed();
        let plain = dare_with(
            &a,
            &b,
            &q,
            &r,
            &DareOptions {
                refine_steps: 0,
                ..DareOptions::default()
            },
        )
        .unwrap();
        println!(
            "{label}: {} doubling steps, {:.1} ms; relative residual {:.2e} (doubling only {:.2e}); \
             ρ(A − BK) = {:.9}",
            sol.iterations,
            el.as_secs_f64() * 1e3,
            sol.relative_residual,
            plain.relative_residual,
            sol.spectral_radius
        );
        // Element-wise, scaled by the magnitudes of the terms on the diagonal (the state
        // units differ by orders of magnitude, so the norm-wise figure could hide a block).
        let res = geokeep_controllers::riccati::dare_residual(&a, &b, &q, &r, &sol.p);
        let atpa = a.transpose() * &sol.p * &a;
        let corr = a.transpose() * &sol.p * &b * &sol.k;
        let t = q.abs() + atpa.abs() + sol.p.abs() + corr.abs();
        let mut scaled = 0.0f64;
        for i in 0..NX {
            for j in 0..NX {
                let s = (t[(i, i)] * t[(j, j)]).sqrt();
                if s > 0.0 {
                    scaled = scaled.max(res[(i, j)].abs() / s);
                }
            }
        }
        println!("{label}: diagonally scaled element-wise residual {scaled:.2e}");
        assert!(sol.relative_residual < 1e-9);
        assert!(scaled < 1e-9);
        assert!(sol.spectral_radius < 1.0);
        let ev = sol.p.clone().symmetric_eigen().eigenvalues;
        assert!(ev.min() > -1e-12 * ev.max(), "P not PSD: {}", ev.min());
        assert!((&sol.p - sol.p.transpose()).norm() == 0.0);
        // The gain is the LQR gain of the solution.
        let k = {
            let bp = b.transpose() * &sol.p;
            (&r + &bp * &b).lu().solve(&(&bp * &a)).unwrap()
        };
        assert!((&k - &sol.k).norm() < 1e-10 * k.norm());
    }
}
