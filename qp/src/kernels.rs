//! Small dense kernels for the active-set solver, written so that the compiler vectorises them.
//!
//! Every kernel is generic over [`Arith`]: [`Plain`] (separate multiply and add, any CPU) or
//! [`Fused`] (fused multiply-add, used only inside functions compiled with the `fma` target
//! feature after run-time detection). All are `#[inline(always)]` so that they are compiled
//! with the target features of their caller.

/// How `a·b + c` is evaluated.
pub(crate) trait Arith: Copy {
    fn madd(a: f64, b: f64, c: f64) -> f64;
}

/// Separate multiply and add.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Plain;

/// Fused multiply-add (only where the CPU has FMA).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Fused;

impl Arith for Plain {
    #[inline(always)]
    fn madd(a: f64, b: f64, c: f64) -> f64 {
        a * b + c
    }
}

impl Arith for Fused {
    #[inline(always)]
    fn madd(a: f64, b: f64, c: f64) -> f64 {
        a.mul_add(b, c)
    }
}

const W: usize = 8;

#[inline(always)]
fn hsum(s: [f64; W]) -> f64 {
    ((s[0] + s[4]) + (s[1] + s[5])) + ((s[2] + s[6]) + (s[3] + s[7]))
}

/// aᵀb over the common length.
#[inline(always)]
pub(crate) fn dot<K: Arith>(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut s = [0.0f64; W];
    let ca = a.chunks_exact(W);
    let cb = b.chunks_exact(W);
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for l in 0..W {
            s[l] = K::madd(x[l], y[l], s[l]);
        }
    }
    let mut t = hsum(s);
    for (x, y) in ra.iter().zip(rb) {
        t = K::madd(*x, *y, t);
    }
    t
}

/// (a₀ᵀb, a₁ᵀb, a₂ᵀb, a₃ᵀb), all rows of length `b.len()`.
#[inline(always)]
pub(crate) fn dot4<K: Arith>(a: [&[f64]; 4], b: &[f64]) -> [f64; 4] {
    let n = b.len();
    let (a0, a1, a2, a3) = (&a[0][..n], &a[1][..n], &a[2][..n], &a[3][..n]);
    const V: usize = 4;
    let mut s = [[0.0f64; V]; 4];
    let full = n - n % V;
    let mut k = 0;
    while k < full {
        let bb = &b[k..k + V];
        let (x0, x1, x2, x3) = (&a0[k..k + V], &a1[k..k + V], &a2[k..k + V], &a3[k..k + V]);
        for l in 0..V {
            s[0][l] = K::madd(x0[l], bb[l], s[0][l]);
            s[1][l] = K::madd(x1[l], bb[l], s[1][l]);
            s[2][l] = K::madd(x2[l], bb[l], s[2][l]);
            s[3][l] = K::madd(x3[l], bb[l], s[3][l]);
        }
        k += V;
    }
    let mut t = [0.0; 4];
    for r in 0..4 {
        t[r] = (s[r][0] + s[r][2]) + (s[r][1] + s[r][3]);
    }
    for k in full..n {
        t[0] = K::madd(a0[k], b[k], t[0]);
        t[1] = K::madd(a1[k], b[k], t[1]);
        t[2] = K::madd(a2[k], b[k], t[2]);
        t[3] = K::madd(a3[k], b[k], t[3]);
    }
    t
}

/// y += α x.
#[inline(always)]
pub(crate) fn axpy<K: Arith>(alpha: f64, x: &[f64], y: &mut [f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi = K::madd(alpha, *xi, *yi);
    }
}

/// y += Σ_r α_r x_r over four rows of length `y.len()` (one pass over y).
#[inline(always)]
pub(crate) fn axpy4<K: Arith>(alpha: [f64; 4], x: [&[f64]; 4], y: &mut [f64]) {
    let n = y.len();
    let (x0, x1, x2, x3) = (&x[0][..n], &x[1][..n], &x[2][..n], &x[3][..n]);
    for k in 0..n {
        let mut v = y[k];
        v = K::madd(alpha[0], x0[k], v);
        v = K::madd(alpha[1], x1[k], v);
        v = K::madd(alpha[2], x2[k], v);
        v = K::madd(alpha[3], x3[k], v);
        y[k] = v;
    }
}

/// y += Σ_r α_r x_r over eight rows of length `y.len()` (one pass over y). Each entry takes
/// the rows in order, one fused step each, so the result is bitwise that of two [`axpy4`].
#[inline(always)]
pub(crate) fn axpy8<K: Arith>(alpha: [f64; 8], x: [&[f64]; 8], y: &mut [f64]) {
    let n = y.len();
    let x: [&[f64]; 8] = std::array::from_fn(|r| &x[r][..n]);
    for k in 0..n {
        let mut v = y[k];
        for r in 0..8 {
            v = K::madd(alpha[r], x[r][k], v);
        }
        y[k] = v;
    }
}

/// Forward substitution with a unit lower-triangular L (row i holds L[i, 0..i] at `l[i·ld..]`):
/// for i in `from..to`, `y[i] −= Σ_{t<i} L[i, t] y[t]`, with `y[..from]` already final.
/// Rows are taken four at a time so that the prefix of y is read once per block.
#[inline(always)]
pub(crate) fn forward_unit_lower<K: Arith>(
    l: &[f64],
    ld: usize,
    from: usize,
    to: usize,
    y: &mut [f64],
) {
    let row = |i: usize, len: usize| &l[i * ld..i * ld + len];
    let mut i = from;
    while i + 4 <= to {
        let d = dot4::<K>(
            [row(i, i), row(i + 1, i), row(i + 2, i), row(i + 3, i)],
            &y[..i],
        );
        let y0 = y[i] - d[0];
        let y1 = y[i + 1] - d[1] - l[(i + 1) * ld + i] * y0;
        let r2 = (i + 2) * ld + i;
        let y2 = y[i + 2] - d[2] - l[r2] * y0 - l[r2 + 1] * y1;
        let r3 = (i + 3) * ld + i;
        let y3 = y[i + 3] - d[3] - l[r3] * y0 - l[r3 + 1] * y1 - l[r3 + 2] * y2;
        y[i] = y0;
        y[i + 1] = y1;
        y[i + 2] = y2;
        y[i + 3] = y3;
        i += 4;
    }
    while i < to {
        let s = dot::<K>(row(i, i), &y[..i]);
        y[i] -= s;
        i += 1;
    }
}

/// Back substitution with the transpose of the same L: x[..k] ← L⁻ᵀ x[..k].
/// Column-oriented (row t of L updates x[..t]), four rows per pass over x.
#[inline(always)]
pub(crate) fn backward_unit_lower_t<K: Arith>(l: &[f64], ld: usize, k: usize, x: &mut [f64]) {
    let mut t = k;
    while t >= 5 {
        // Rows b..b+4 with b ≥ 1.
        let b = t - 4;
        let r1 = (b + 1) * ld;
        let r2 = (b + 2) * ld;
        let r3 = (b + 3) * ld;
        let v3 = x[b + 3];
        let v2 = x[b + 2] - l[r3 + b + 2] * v3;
        let v1 = x[b + 1] - l[r3 + b + 1] * v3 - l[r2 + b + 1] * v2;
        let v0 = x[b] - l[r3 + b] * v3 - l[r2 + b] * v2 - l[r1 + b] * v1;
        x[b] = v0;
        x[b + 1] = v1;
        x[b + 2] = v2;
        x[b + 3] = v3;
        axpy4::<K>(
            [-v0, -v1, -v2, -v3],
            [
                &l[b * ld..b * ld + b],
                &l[r1..r1 + b],
                &l[r2..r2 + b],
                &l[r3..r3 + b],
            ],
            &mut x[..b],
        );
        t = b;
    }
    for t in (1..t).rev() {
        let v = x[t];
        if v != 0.0 {
            axpy::<K>(-v, &l[t * ld..t * ld + t], &mut x[..t]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kernels_match_naive() {
        for n in [0usize, 1, 3, 4, 7, 8, 9, 17, 33] {
            let a: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
            let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.11).cos()).collect();
            let naive: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
            assert!((dot::<Plain>(&a, &b) - naive).abs() < 1e-12);
            assert!((dot::<Fused>(&a, &b) - naive).abs() < 1e-12);
            let d = dot4::<Plain>([&a, &b, &a, &b], &b);
            let nb: f64 = b.iter().map(|y| y * y).sum();
            assert!((d[0] - naive).abs() < 1e-12 && (d[1] - nb).abs() < 1e-12);
            let mut y = b.clone();
            axpy4::<Plain>([1.0, -2.0, 0.5, 0.0], [&a, &b, &a, &b], &mut y);
            for k in 0..n {
                assert!((y[k] - (b[k] + 1.5 * a[k] - 2.0 * b[k])).abs() < 1e-12);
            }
            let coef = [1.0, -2.0, 0.5, 0.0, 0.25, 3.0, -1.0, 0.125];
            let rows = [&a[..], &b, &a, &b, &b, &a, &b, &a];
            let mut y8 = b.clone();
            axpy8::<Fused>(coef, rows, &mut y8);
            let mut y4 = b.clone();
            axpy4::<Fused>(
                [coef[0], coef[1], coef[2], coef[3]],
                [&a, &b, &a, &b],
                &mut y4,
            );
            axpy4::<Fused>(
                [coef[4], coef[5], coef[6], coef[7]],
                [&b, &a, &b, &a],
                &mut y4,
            );
            assert_eq!(y8, y4);
        }
    }

    #[test]
    fn triangular_solves_invert_l() {
        for k in [0usize, 1, 2, 4, 5, 6, 9, 13, 20] {
            let ld = k + 1;
            let mut l = vec![0.0; ld * ld];
            for i in 0..k {
                for t in 0..i {
                    l[i * ld + t] = ((i * 31 + t * 7) as f64).sin() * 0.5;
                }
            }
            let lmul = |x: &[f64]| -> Vec<f64> {
                (0..k)
                    .map(|i| x[i] + (0..i).map(|t| l[i * ld + t] * x[t]).sum::<f64>())
                    .collect()
            };
            let ltmul = |x: &[f64]| -> Vec<f64> {
                (0..k)
                    .map(|t| x[t] + (t + 1..k).map(|i| l[i * ld + t] * x[i]).sum::<f64>())
                    .collect()
            };
            let b: Vec<f64> = (0..k).map(|i| (i as f64 * 0.7).cos()).collect();
            for from in [0, k / 2] {
                // y[..from] final: start from the exact solution's prefix.
                let mut exact = b.clone();
                forward_unit_lower::<Plain>(&l, ld, 0, k, &mut exact);
                let mut y = b.clone();
                y[..from].copy_from_slice(&exact[..from]);
                forward_unit_lower::<Fused>(&l, ld, from, k, &mut y);
                let back = lmul(&y);
                for i in 0..k {
                    assert!((back[i] - b[i]).abs() < 1e-10, "k={k} from={from}");
                }
            }
            let mut x = b.clone();
            backward_unit_lower_t::<Plain>(&l, ld, k, &mut x);
            let back = ltmul(&x);
            for i in 0..k {
                assert!((back[i] - b[i]).abs() < 1e-10, "k={k}");
            }
        }
    }
}
