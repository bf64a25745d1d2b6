//! The linear model (paper §III-B, eq. 7) against the nonlinear truth: analytic Jacobian versus a
//! central finite-difference Jacobian of the closed-loop vector field in linear coordinates, the
//! Clohessy–Wiltshire block against its closed form, the ZOH discretisation against an
//! independent exponential, and the forcing quadrature.

use crate::common;

use geokeep_model::attitude::{dcm_from_quat, AttitudeLoopConfig};
use geokeep_model::forces::PerturbationConfig;
use geokeep_model::linear::{idx, InputVector, LinearModel, MatA, MatB, StateVector, NU, NX};
use geokeep_model::rotation::{c1, c2, skew, vee_antisym};
use geokeep_model::spacecraft::N_THRUSTERS;
use geokeep_model::truth::idx as truth_idx;
use geokeep_model::truth::{ThrustInput, TruthModel};
use nalgebra::{DMatrix, Matrix3, Vector3};

const EPOCH: &str = "2017-01-01T00:00:00";

/// Three days of the truth with `pert` and the paper's inner loop, 5 s steps.
fn paper_model(pert: PerturbationConfig) -> TruthModel {
    common::model(EPOCH, 3.0, pert, AttitudeLoopConfig::default(), 5.0)
}

fn quiet_model(att: AttitudeLoopConfig) -> TruthModel {
    common::model(EPOCH, 3.0, PerturbationConfig::none(), att, 5.0)
}

/// 3-2-1 angle rates of `C = C1(x) C2(y) C3(z)` with rate `Ċ`: `Ċ Cᵀ = −Ω^×`,
/// `Ω = ẋ e1 + ẏ C1(x) e2 + ż C1(x) C2(y) e3`.
fn euler321_rates(c: &Matrix3<f64>, cdot: &Matrix3<f64>, ang: &Vector3<f64>) -> Vector3<f64> {
    let om = -vee_antisym(&(cdot * c.transpose()));
    let c1x = c1(ang.x);
    let m = Matrix3::from_columns(&[
        Vector3::x(),
        c1x * Vector3::y(),
        c1x * c2(ang.y) * Vector3::z(),
    ]);
    m.lu().solve(&om).expect("away from gimbal lock")
}

/// The nonlinear closed-loop vector field expressed in linear coordinates: the time derivative
/// of `linear_state(t, X(t))` along `Ẋ = F(t, X, u)`, with `X = truth_state(t, x)`. Every rate
/// comes from the truth's `derivative` (quaternion rate included); only the frame kinematics
/// of the mapping are applied analytically.
fn f_lin(
    lin: &LinearModel,
    truth: &TruthModel,
    t: f64,
    x: &StateVector,
    u: &ThrustInput,
) -> StateVector {
    let xs = lin.truth_state(truth, t, x);
    let f = truth.derivative(t, &xs.0, u);
    let n = truth.nominal.rate;
    let w_h = Vector3::new(0.0, 0.0, n);
    let wx = skew(&w_h);
    let (rn, vn) = truth.nominal.position_velocity(t);
    let an = -n * n * rn; // r̄̈ of the circular nominal orbit
    let c_hg = truth.nominal.c_hg(t);
    let r = xs.r();
    let v = xs.v();
    let rdot: Vector3<f64> = f.fixed_rows::<3>(truth_idx::R).into();
    let vdot: Vector3<f64> = f.fixed_rows::<3>(truth_idx::V).into();
    let dr = c_hg * (r - rn);
    // d/dt δr_h = Ċ_hg (r − r̄) + C_hg (ṙ − v̄),  Ċ_hg = −ω_h^× C_hg
    let dr_dot = -wx * dr + c_hg * (rdot - vn);
    // δṙ_h = C_hg (v − v̄) − ω^× δr_h
    let dv_dot = -wx * (c_hg * (v - vn)) + c_hg * (vdot - an) - wx * dr_dot;
    // Attitude: Ċ_pg from the quaternion rate (dcm_from_quat is quadratic: central difference
    // along q̇ is exact up to rounding).
    let q = xs.q();
    let qd = [0, 1, 2, 3].map(|i| f[truth_idx::Q + i]);
    let h = 100.0;
    let qp = [0, 1, 2, 3].map(|i| q[i] + h * qd[i]);
    let qm = [0, 1, 2, 3].map(|i| q[i] - h * qd[i]);
    let cpg_dot = (dcm_from_quat(&qp) - dcm_from_quat(&qm)) / (2.0 * h);
    let c_pg = dcm_from_quat(&q);
    let c_dg = truth.nominal.c_dg(t);
    let w_d = skew(&truth.nominal.omega_d());
    // Ċ_dg = −ω_d^× C_dg  ⇒  d/dt C_dgᵀ = C_dgᵀ ω_d^×
    let c_pd = c_pg * c_dg.transpose();
    let cpd_dot = cpg_dot * c_dg.transpose() + c_pg * c_dg.transpose() * w_d;
    let ang: Vector3<f64> = x.fixed_rows::<3>(idx::DTHETA).into();
    let th_dot = euler321_rates(&c_pd, &cpd_dot, &ang);
    let mut out = StateVector::zeros();
    out.fixed_rows_mut::<3>(idx::DR).copy_from(&dr_dot);
    out.fixed_rows_mut::<3>(idx::DV).copy_from(&dv_dot);
    out.fixed_rows_mut::<3>(idx::DTHETA).copy_from(&th_dot);
    out.fixed_rows_mut::<3>(idx::DOMEGA)
        .copy_from(&f.fixed_rows::<3>(truth_idx::OMEGA));
    out.fixed_rows_mut::<3>(idx::WHEEL)
        .copy_from(&f.fixed_rows::<3>(truth_idx::WHEEL));
    out.fixed_rows_mut::<6>(idx::XD)
        .copy_from(&f.fixed_rows::<6>(truth_idx::XD));
    out
}

/// Finite-difference step of each linear coordinate.
fn steps() -> StateVector {
    let mut s = StateVector::zeros();
    for (name, off, len) in idx::BLOCKS {
        let h = match name {
            "dr_h" => 100.0,
            "dv_h" => 1e-3,
            "dtheta" => 1e-5,
            "domega" => 1e-7,
            "wheel" => 1e-2,
            _ => 1e-6,
        };
        for i in 0..len {
            s[off + i] = h;
        }
    }
    s
}

fn fd_jacobian(lin: &LinearModel, truth: &TruthModel, t: f64) -> MatA {
    let h = steps();
    let mut j = MatA::zeros();
    let u0 = ThrustInput::default();
    for c in 0..NX {
        let mut xp = StateVector::zeros();
        xp[c] = h[c];
        let fp = f_lin(lin, truth, t, &xp, &u0);
        let fm = f_lin(lin, truth, t, &(-xp), &u0);
        j.set_column(c, &((fp - fm) / (2.0 * h[c])));
    }
    j
}

/// Thrust input of `u` built from the geometry's force/torque of each firing (γ, f recovered
/// from u_i = [sin γ f, cos γ f]).
fn thrust_from_geometry(truth: &TruthModel, u: &InputVector) -> ThrustInput {
    let mut out = ThrustInput::default();
    for i in 0..N_THRUSTERS {
        let (s, c) = (u[2 * i], u[2 * i + 1]);
        let f = s.hypot(c);
        if f == 0.0 {
            continue;
        }
        let g = s.atan2(c);
        out.force_p += truth.geometry.force(i, f, g);
        out.torque_p += truth.geometry.torque(i, f, g);
    }
    out
}

fn fd_input_jacobian(lin: &LinearModel, truth: &TruthModel, t: f64) -> MatB {
    let h = 1e-2;
    let mut j = MatB::zeros();
    for c in 0..NU {
        let mut up = InputVector::zeros();
        up[c] = h;
        let x0 = StateVector::zeros();
        let fp = f_lin(lin, truth, t, &x0, &thrust_from_geometry(truth, &up));
        let fm = f_lin(lin, truth, t, &x0, &thrust_from_geometry(truth, &(-up)));
        j.set_column(c, &((fp - fm) / (2.0 * h)));
    }
    j
}

/// Per-block relative error of `fd` against `an` (rows and columns split by state blocks).
/// A block that is zero analytically is measured against its row band, both scaled by the
/// finite-difference steps (the derivative change of a typical perturbation).
fn block_errors(an: &MatA, fd: &MatA) -> Vec<(String, String, f64, f64)> {
    let h = steps();
    let mut out = Vec::new();
    for (rn, ro, rl) in idx::BLOCKS {
        let mut band = 0.0f64;
        for (_, co, cl) in idx::BLOCKS {
            let b = an.view((ro, co), (rl, cl)).into_owned() * h[co];
            band = band.max(b.norm());
        }
        for (cn, co, cl) in idx::BLOCKS {
            let a = an.view((ro, co), (rl, cl)).into_owned();
            let d = fd.view((ro, co), (rl, cl)).into_owned();
            let err = if a.norm() > 0.0 {
                (&d - &a).norm() / a.norm()
            } else if band > 0.0 {
                (&d - &a).norm() * h[co] / band
            } else {
                (&d - &a).norm()
            };
            out.push((rn.to_string(), cn.to_string(), a.norm(), err));
        }
    }
    out
}

fn check_jacobian(att: AttitudeLoopConfig, t: f64, label: &str) {
    let truth = quiet_model(att);
    let lin = LinearModel::new(&truth, 3600.0).unwrap();
    // The nominal is an equilibrium of the field in linear coordinates.
    let f0 = f_lin(
        &lin,
        &truth,
        t,
        &StateVector::zeros(),
        &ThrustInput::default(),
    );
    for (name, off, len) in idx::BLOCKS {
        let v = f0.rows(off, len).norm();
        let tol = match name {
            "dv_h" => 1e-12, // m/s², two-body cancellation at 0.22 m/s²
            _ => 1e-14,
        };
        assert!(v < tol, "{label}: field at nominal, block {name}: {v:e}");
    }
    let fd = fd_jacobian(&lin, &truth, t);
    let mut worst = 0.0f64;
    println!("{label}: per-block relative error of A (analytic ‖block‖, error)");
    for (r, c, norm, err) in block_errors(&lin.a_c, &fd) {
        if norm > 0.0 || err > 1e-12 {
            println!("  {r:>7} / {c:<7} ‖A‖ = {norm:10.3e}  err = {err:9.2e}");
        }
        assert!(err <= 1e-6, "{label}: block ({r}, {c}) error {err:e}");
        worst = worst.max(err);
    }
    println!("{label}: worst block error of A = {worst:.2e}");

    let fdb = fd_input_jacobian(&lin, &truth, t);
    let mut worst_b = 0.0f64;
    for (name, off, len) in idx::BLOCKS {
        let a = lin.b_c.rows(off, len).into_owned();
        let d = fdb.rows(off, len).into_owned();
        let err = if a.norm() > 0.0 {
            (&d - &a).norm() / a.norm()
        } else {
            (&d - &a).norm()
        };
        println!(
            "  B block {name:<7} ‖B‖ = {:10.3e}  err = {err:9.2e}",
            a.norm()
        );
        let tol = if a.norm() > 0.0 { 1e-6 } else { 1e-14 };
        assert!(err <= tol, "{label}: B block {name} error {err:e}");
        worst_b = worst_b.max(err);
    }
    println!("{label}: worst block error of B = {worst_b:.2e}");
}

#[test]
fn analytic_jacobian_matches_finite_differences_inner_loop_on() {
    check_jacobian(AttitudeLoopConfig::default(), 0.0, "loop on, t = 0");
}

#[test]
fn analytic_jacobian_matches_finite_differences_later_time() {
    // The model is time invariant in these coordinates.
    check_jacobian(
        AttitudeLoopConfig::default(),
        40_000.0,
        "loop on, t = 40000 s",
    );
}

#[test]
fn analytic_jacobian_matches_finite_differences_inner_loop_off() {
    check_jacobian(common::loop_off(), 0.0, "loop off, t = 0");
}

#[test]
fn mapping_round_trip_and_nominal_is_zero() {
    let truth = quiet_model(AttitudeLoopConfig::default());
    let lin = LinearModel::new(&truth, 3600.0).unwrap();
    for t in [0.0, 12_345.0] {
        let mut x = StateVector::zeros();
        for i in 0..NX {
            x[i] = 1e-3 * ((i as f64 + 1.0) * 0.7).sin() * steps()[i];
        }
        x.fixed_rows_mut::<3>(idx::DR)
            .copy_from(&Vector3::new(1200.0, -3400.0, 800.0));
        let back = lin.linear_state(&truth, t, &lin.truth_state(&truth, t, &x));
        // Rounding of |r| ≈ 4.2e7 m and |v| ≈ 3.1e3 m/s limits the orbit blocks.
        for (name, off, len) in idx::BLOCKS {
            let tol = match name {
                "dr_h" => 1e-7,
                "dv_h" => 2e-12,
                "dtheta" => 1e-15,
                "domega" => 1e-19,
                "wheel" => 1e-17,
                _ => 0.0,
            };
            let e = (back.rows(off, len) - x.rows(off, len)).amax();
            assert!(e <= tol, "t {t} block {name}: {e:e}");
        }
        let z = lin.linear_state(
            &truth,
            t,
            &lin.truth_state(&truth, t, &StateVector::zeros()),
        );
        assert!(z.norm() < 1e-8, "{z}");
    }
    // initial_state's Hill offsets land where they say.
    let init = geokeep_model::truth::InitialStateConfig {
        j2_equilibrium: false,
        position_offset_hill_m: [100.0, -200.0, 300.0],
        velocity_offset_hill_m_s: [0.01, 0.02, -0.03],
        ..Default::default()
    };
    let x0 = lin.linear_state(&truth, 0.0, &truth.initial_state(&init));
    assert!((x0.fixed_rows::<3>(idx::DR) - Vector3::new(100.0, -200.0, 300.0)).norm() < 1e-7);
    assert!((x0.fixed_rows::<3>(idx::DV) - Vector3::new(0.01, 0.02, -0.03)).norm() < 1e-10);
}

/// Closed-form Clohessy–Wiltshire state-transition matrix (x radial, y along-track, z normal).
fn cw_stm(n: f64, t: f64) -> DMatrix<f64> {
    let (s, c) = (n * t).sin_cos();
    #[rustfmt::skip]
    let m = DMatrix::from_row_slice(6, 6, &[
        4.0 - 3.0 * c,          0.0, 0.0,  s / n,                 2.0 * (1.0 - c) / n,       0.0,
        6.0 * (s - n * t),      1.0, 0.0, -2.0 * (1.0 - c) / n,   (4.0 * s - 3.0 * n * t) / n, 0.0,
        0.0,                    0.0, c,    0.0,                   0.0,                       s / n,
        3.0 * n * s,            0.0, 0.0,  c,                     2.0 * s,                   0.0,
        -6.0 * n * (1.0 - c),   0.0, 0.0, -2.0 * s,               4.0 * c - 3.0,             0.0,
        0.0,                    0.0, -n * s, 0.0,                 0.0,                       c,
    ]);
    m
}

#[test]
fn orbit_block_is_clohessy_wiltshire() {
    let truth = quiet_model(AttitudeLoopConfig::default());
    let n = truth.nominal.rate;
    let lin = LinearModel::new(&truth, 3600.0).unwrap();
    // Ω = diag(−3n², 0, n²), Coriolis −2ω^×.
    let a = &lin.a_c;
    let omega = a.fixed_view::<3, 3>(idx::DV, idx::DR).into_owned();
    let expect = Matrix3::from_diagonal(&Vector3::new(3.0 * n * n, 0.0, -n * n));
    assert!((omega - expect).norm() < 1e-12 * n * n, "{omega}");
    for dt in [3600.0, 6.0 * 3600.0] {
        let lin = LinearModel::new(&truth, dt).unwrap();
        let phi = cw_stm(n, dt);
        let ad = DMatrix::from_iterator(6, 6, lin.a_d.fixed_view::<6, 6>(0, 0).iter().cloned());
        let rel = (&ad - &phi).norm() / phi.norm();
        println!("Δt = {dt} s: ‖A_d(orbit) − Φ_CW‖/‖Φ_CW‖ = {rel:.2e}");
        assert!(rel < 1e-12, "{rel:e}");
        // The orbit does not see the attitude states (first order).
        assert!(lin.a_d.view((0, 6), (6, 15)).norm() == 0.0);
    }
}

#[test]
fn thrust_map_matches_geometry() {
    let truth = quiet_model(AttitudeLoopConfig::default());
    let lin = LinearModel::new(&truth, 3600.0).unwrap();
    let g = &truth.geometry;
    for i in 0..N_THRUSTERS {
        let (s, c) = g.gamma_nominal[i].sin_cos();
        let ui = nalgebra::Vector2::new(s, c);
        let bw = lin.b_c.fixed_view::<3, 2>(idx::DOMEGA, 2 * i).into_owned();
        let torque_rate = bw * ui;
        assert!(
            torque_rate.norm() < 1e-14 * bw.norm(),
            "thruster {}: nominal thrust gives δω̇ = {torque_rate}",
            i + 1
        );
        // Force rows = C_dhᵀ B_i^f / m; the nominal firing is a unit force along the thruster
        // line, pushing towards the centre of mass.
        let bf = lin.b_c.fixed_view::<3, 2>(idx::DV, 2 * i).into_owned() * ui * lin.mass;
        assert!((bf.norm() - 1.0).abs() < 1e-14);
        let dir_p = -g.points[i] / g.points[i].norm();
        let dir_h = geokeep_model::truth::NominalOrbit::c_dh().transpose() * dir_p;
        assert!((bf - dir_h).norm() < 1e-14, "{bf} vs {dir_h}");
    }
    // The wheels do not see thrust directly (η depends on the state only).
    assert_eq!(lin.b_c.fixed_view::<3, 8>(idx::WHEEL, 0).norm(), 0.0);
}

/// exp(M) by a Taylor series with scaling and squaring (independent of nalgebra's Padé).
fn expm_taylor(m: &DMatrix<f64>, theta: f64) -> DMatrix<f64> {
    let norm = m.abs().row_sum().max(); // ∞-norm
    let s = if norm > theta {
        (norm / theta).log2().ceil() as i32
    } else {
        0
    };
    let a = m / 2f64.powi(s);
    let nn = m.nrows();
    let mut term = DMatrix::<f64>::identity(nn, nn);
    let mut sum = term.clone();
    for k in 1..40 {
        term = &term * &a / k as f64;
        sum += &term;
        if term.norm() < 1e-20 * sum.norm() {
            break;
        }
    }
    for _ in 0..s {
        sum = &sum * &sum;
    }
    sum
}

#[test]
fn zoh_discretisation_matches_an_independent_exponential() {
    let truth = quiet_model(AttitudeLoopConfig::default());
    let lin = LinearModel::new(&truth, 3600.0).unwrap();
    let naug = NX + NU + 3;
    let mut m = DMatrix::<f64>::zeros(naug, naug);
    for r in 0..NX {
        for c in 0..NX {
            m[(r, c)] = lin.a_c[(r, c)] * lin.dt;
        }
        for c in 0..NU {
            m[(r, NX + c)] = lin.b_c[(r, c)] * lin.dt;
        }
        for c in 0..3 {
            m[(r, NX + NU + c)] = lin.bw_c[(r, c)] * lin.dt;
        }
    }
    // Independent: a Taylor series with scaling and squaring, on the matrix balanced by a
    // simple diagonal scaling of the wheel rows (exact powers of two), then unscaled.
    let mut d = vec![1.0; naug];
    d[idx::WHEEL..idx::WHEEL + 3].fill(2f64.powi(12));
    let mut mb = m.clone();
    for i in 0..naug {
        for j in 0..naug {
            mb[(i, j)] *= d[j] / d[i];
        }
    }
    let mut e = expm_taylor(&mb, 0.25);
    for i in 0..naug {
        for j in 0..naug {
            e[(i, j)] *= d[i] / d[j];
        }
    }
    println!(
        "‖M Δt‖∞ = {:.3e}, balanced for the Taylor series: {:.3e}",
        m.abs().row_sum().max(),
        mb.abs().row_sum().max()
    );
    let e_raw = expm_taylor(&m, 0.25);
    println!(
        "unbalanced Taylor vs balanced Taylor: {:.2e}",
        (&e_raw - &e).norm() / e.norm()
    );
    let ad = e.view((0, 0), (NX, NX)).into_owned();
    let bd = e.view((0, NX), (NX, NU)).into_owned();
    let bwd = e.view((0, NX + NU), (NX, 3)).into_owned();
    let rel = |a: &DMatrix<f64>, b: &[f64]| {
        let bm = DMatrix::from_column_slice(a.nrows(), a.ncols(), b);
        (a - &bm).norm() / a.norm()
    };
    let ea = rel(&ad, lin.a_d.as_slice());
    let eb = rel(&bd, lin.b_d.as_slice());
    let ew = rel(&bwd, lin.bw_d.as_slice());
    println!("‖ΔA_d‖/‖A_d‖ = {ea:.2e}, ‖ΔB_d‖/‖B_d‖ = {eb:.2e}, ‖ΔBw_d‖/‖Bw_d‖ = {ew:.2e}");
    assert!(ea < 1e-11 && eb < 1e-11 && ew < 1e-11);
    // Per block of A_d relative to the block-row band (the attitude blocks are tiny after 1 h).
    for (rn, ro, rl) in idx::BLOCKS {
        let band = ad.view((ro, 0), (rl, NX)).norm();
        let d = (ad.view((ro, 0), (rl, NX)).into_owned()
            - DMatrix::from_column_slice(NX, NX, lin.a_d.as_slice()).view((ro, 0), (rl, NX)))
        .norm();
        println!(
            "  A_d row band {rn:<7}: ‖band‖ = {band:9.3e}, rel err = {:.2e}",
            d / band
        );
        assert!(d <= 1e-10 * band, "{rn}");
    }
    // Semigroup: A_d(Δt) = A_d(Δt/2)².
    let half = LinearModel::new(&truth, 1800.0).unwrap();
    let sq = half.a_d * half.a_d;
    assert!((sq - lin.a_d).norm() < 1e-10 * lin.a_d.norm());
}

#[test]
fn forcing_of_a_constant_disturbance_is_bw_d_w() {
    let truth = quiet_model(AttitudeLoopConfig::default());
    let lin = LinearModel::new(&truth, 3600.0).unwrap();
    let w = Vector3::new(3e-9, -7e-10, 1.2e-7);
    let f = lin.forcing_constant(&w);
    let g = lin.bw_d * w;
    let rel = (f - g).norm() / g.norm();
    println!("constant w: ‖f − Bw_d w‖/‖Bw_d w‖ = {rel:.2e}");
    assert!(rel < 1e-13, "{rel:e}");
    // No perturbations: zero forcing.
    assert_eq!(lin.forcing(&truth, 0.0).norm(), 0.0);
}

#[test]
fn forcing_quadrature_converges_with_the_paper_perturbations() {
    let truth = paper_model(PerturbationConfig::default());
    let l8 = LinearModel::new(&truth, 3600.0).unwrap();
    let l32 = LinearModel::with_quadrature(&truth, 3600.0, 32).unwrap();
    for t in [0.0, 7.0 * 3600.0, 30.0 * 3600.0] {
        let a = l8.forcing(&truth, t);
        let b = l32.forcing(&truth, t);
        let rel = (a - b).norm() / b.norm();
        assert!(rel < 1e-10, "t {t}: {rel:e}");
        // and it is near the left-point rule Bw_d w(t_k) only to first order
        let left = l8.bw_d * l8.w_hill(&truth, t);
        assert!((left - b).norm() < 0.2 * b.norm());
    }
    // w is the Hill-frame perturbation at the nominal position: J2 + Sun + Moon + SRP ~ 1e-7.
    let w = l8.w_hill(&truth, 0.0);
    assert!(w.norm() > 1e-8 && w.norm() < 1e-5, "{w}");
}

#[test]
fn one_step_prediction_matches_the_truth() {
    // From an offset state with the paper perturbations, thrusters off, one hour of truth
    // against x₁ = A_d x₀ + f₀ in the orbit block.
    let truth = paper_model(PerturbationConfig::default());
    let lin = LinearModel::new(&truth, 3600.0).unwrap();
    let mut x0 = StateVector::zeros();
    x0.fixed_rows_mut::<3>(idx::DR)
        .copy_from(&Vector3::new(500.0, -2000.0, 1000.0));
    x0.fixed_rows_mut::<3>(idx::DV)
        .copy_from(&Vector3::new(0.02, -0.01, 0.05));
    let t0 = 3.0 * 3600.0;
    let mut xs = lin.truth_state(&truth, t0, &x0);
    truth.propagate(&mut xs, t0, t0 + 3600.0, &[], |_, _| {});
    let x1 = lin.linear_state(&truth, t0 + 3600.0, &xs);
    let pred = lin.step(&x0, &InputVector::zeros(), &lin.forcing(&truth, t0));
    let pos_err = (x1.fixed_rows::<3>(idx::DR) - pred.fixed_rows::<3>(idx::DR)).norm();
    let vel_err = (x1.fixed_rows::<3>(idx::DV) - pred.fixed_rows::<3>(idx::DV)).norm();
    let without = lin.step(&x0, &InputVector::zeros(), &StateVector::zeros());
    let pos_err_nof = (x1.fixed_rows::<3>(idx::DR) - without.fixed_rows::<3>(idx::DR)).norm();
    println!(
        "1 h prediction: position error {pos_err:.3e} m (without forcing {pos_err_nof:.3e} m), \
         velocity error {vel_err:.3e} m/s"
    );
    assert!(pos_err < 0.05, "{pos_err}");
    assert!(vel_err < 2e-5, "{vel_err}");
    assert!(pos_err < 0.2 * pos_err_nof);
}

#[test]
fn analytic_jacobian_matches_finite_differences_with_thrust_torque_feedforward() {
    let att = AttitudeLoopConfig {
        thrust_torque_feedforward: true,
        ..AttitudeLoopConfig::default()
    };
    check_jacobian(att, 0.0, "loop on with thrust-torque feed-forward, t = 0");
}

#[test]
fn torque_forecast_predicts_the_srp_torque_response() {
    // From the nominal state, thrusters off, the SRP torque turns the body within the hour;
    // eq. 7's forecast misses it, the torque forecast carries it.
    let truth = paper_model(PerturbationConfig::default());
    assert!(truth.perturbations.config.srp_torque);
    let plain = LinearModel::new(&truth, 3600.0).unwrap();
    let with = LinearModel::new(&truth, 3600.0)
        .unwrap()
        .with_torque_forecast(true);
    let (mut e_plain, mut e_with) = (0.0f64, 0.0f64);
    for h in [3.0, 9.0, 15.0, 21.0] {
        let t0 = h * 3600.0;
        let tau = truth.nominal_disturbance_torque(t0);
        assert!(tau.norm() > 1e-7 && tau.norm() < 1e-3, "{tau}");
        let x0 = StateVector::zeros();
        let mut xs = plain.truth_state(&truth, t0, &x0);
        truth.propagate(&mut xs, t0, t0 + 3600.0, &[], |_, _| {});
        let x1 = plain.linear_state(&truth, t0 + 3600.0, &xs);
        let att = |m: &LinearModel| {
            let p = m.step(&x0, &InputVector::zeros(), &m.forcing(&truth, t0));
            (x1.fixed_rows::<3>(idx::DTHETA) - p.fixed_rows::<3>(idx::DTHETA)).norm()
        };
        let moved = x1.fixed_rows::<3>(idx::DTHETA).norm();
        println!(
            "t0 {h} h: attitude moved {moved:.3e} rad; prediction error {:.3e} rad without the \
             torque, {:.3e} rad with it",
            att(&plain),
            att(&with)
        );
        e_plain = e_plain.max(att(&plain));
        e_with = e_with.max(att(&with));
    }
    assert!(e_with < 0.1 * e_plain, "{e_with:e} against {e_plain:e}");
    // Without SRP torque in the truth the forecast adds nothing.
    let no_torque = paper_model(PerturbationConfig {
        srp_torque: false,
        ..PerturbationConfig::default()
    });
    let a = LinearModel::new(&no_torque, 3600.0).unwrap();
    let b = LinearModel::new(&no_torque, 3600.0)
        .unwrap()
        .with_torque_forecast(true);
    assert_eq!(a.forcing(&no_torque, 7200.0), b.forcing(&no_torque, 7200.0));
}
