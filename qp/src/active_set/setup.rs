//! What is fixed at setup: the Cholesky factor of H, the normalised Gram matrix of the
//! constraint rows in the H⁻¹ metric, and the original H and A for the final refinement.

use nalgebra::DMatrix;

use crate::cholesky::cholesky_upper;
use crate::kernels::{axpy, dot, Arith};
use crate::{QpError, QpProblem};

/// The part of the solver that depends only on H and A (see the
/// [module documentation](super)): set up once, read by every solve.
#[derive(Debug, Clone)]
pub(super) struct Setup {
    /// Variables.
    pub(super) n: usize,
    /// General rows.
    pub(super) m: usize,
    /// n + m constraints: bounds 0..n, general rows n..n+m.
    pub(super) nc: usize,
    /// nc×nc normalised Gram matrix (row-major).
    pub(super) gram: Vec<f64>,
    /// The nonzero segments of the rows of `gram`.
    pub(super) gram_segs: Segments,
    /// σ_j and 1/σ_j (1/σ_j = 0 for an all-zero general row).
    pub(super) sigma: Vec<f64>,
    pub(super) inv_sigma: Vec<f64>,
    /// General rows that are identically zero (never enter W).
    pub(super) zero_row: Vec<bool>,
    pub(super) zero_rows: Vec<usize>,
    /// The original H (n×n) and A (m×n), for the residuals of the final refinement.
    pub(super) h_rows: SparseRows,
    pub(super) a_rows: SparseRows,
    /// The CPU has AVX2 and FMA (checked once at setup).
    pub(super) use_fma: bool,
}

impl Setup {
    /// Cholesky factor, R⁻¹, the Gram products and the row normalisation of `problem`
    /// (validated by the caller; cones rejected by the caller).
    pub(super) fn new(problem: &QpProblem) -> Result<Self, QpError> {
        let n = problem.n();
        let m = problem.m();
        let nc = n + m;
        let r = cholesky_upper(&problem.h)?;

        // R⁻¹ (upper triangular) by back substitution, column by column of the identity.
        let r_mat = DMatrix::from_row_slice(n, n, &r);
        let rinv = r_mat
            .solve_upper_triangular(&DMatrix::identity(n, n))
            .ok_or(QpError::NotPositiveDefinite {
                pivot: 0,
                value: 0.0,
            })?;
        // Rows of M: bounds → rows of R⁻¹, general → A R⁻¹.
        let ma = &problem.a * &rinv; // m×n
        let hinv = &rinv * rinv.transpose(); // n×n
        let hinv_at = &rinv * ma.transpose(); // n×m  = H⁻¹ Aᵀ
        let gaa = &ma * ma.transpose(); // m×m  = A H⁻¹ Aᵀ

        let mut sigma = vec![0.0; nc];
        let mut inv_sigma = vec![0.0; nc];
        let mut zero_row = vec![false; nc];
        for j in 0..nc {
            let g = if j < n {
                hinv[(j, j)]
            } else {
                gaa[(j - n, j - n)]
            };
            let s = g.max(0.0).sqrt();
            // A general row is "zero" when it is negligible against the bound rows.
            let zero = j >= n && (problem.a.row(j - n).amax() == 0.0 || s.is_nan() || s <= 0.0);
            sigma[j] = if zero { 0.0 } else { s };
            inv_sigma[j] = if zero { 0.0 } else { 1.0 / s };
            zero_row[j] = zero;
        }

        let mut gram = vec![0.0; nc * nc];
        for i in 0..nc {
            for j in 0..nc {
                let g = match (i < n, j < n) {
                    (true, true) => hinv[(i, j)],
                    (true, false) => hinv_at[(i, j - n)],
                    (false, true) => hinv_at[(j, i - n)],
                    (false, false) => gaa[(i - n, j - n)],
                };
                gram[i * nc + j] = g * inv_sigma[i] * inv_sigma[j];
            }
        }
        for j in 0..nc {
            if !zero_row[j] {
                gram[j * nc + j] = 1.0;
            }
        }

        Ok(Setup {
            n,
            m,
            nc,
            gram_segs: Segments::of(&gram, nc, nc),
            gram,
            sigma,
            inv_sigma,
            zero_rows: (0..nc).filter(|&j| zero_row[j]).collect(),
            zero_row,
            h_rows: SparseRows::new(problem.h.transpose().as_slice().to_vec(), n, n),
            a_rows: SparseRows::new(problem.a.transpose().as_slice().to_vec(), m, n),
            use_fma: cpu_has_fma(),
        })
    }

    /// Row `j` of Ĝ.
    #[inline(always)]
    pub(super) fn gram_row(&self, j: usize) -> &[f64] {
        &self.gram[j * self.nc..(j + 1) * self.nc]
    }

    /// Ĝ[j, ..n] · v.
    #[inline(always)]
    pub(super) fn gram_dot_n<K: Arith>(&self, j: usize, v: &[f64]) -> f64 {
        let (n, nc) = (self.n, self.nc);
        let row = &self.gram[j * nc..j * nc + n];
        if !self.gram_segs.sparse[j] {
            return dot::<K>(row, v);
        }
        let mut t = 0.0;
        for &(a, b) in self.gram_segs.of_row(j) {
            if a < n {
                let b = b.min(n);
                t += dot::<K>(&row[a..b], &v[a..b]);
            }
        }
        t
    }

    /// y[..n] += α Ĝ[j, ..n].
    #[inline(always)]
    pub(super) fn gram_axpy_n<K: Arith>(&self, j: usize, alpha: f64, y: &mut [f64]) {
        let (n, nc) = (self.n, self.nc);
        let row = &self.gram[j * nc..j * nc + n];
        if !self.gram_segs.sparse[j] {
            return axpy::<K>(alpha, row, &mut y[..n]);
        }
        for &(a, b) in self.gram_segs.of_row(j) {
            if a < n {
                let b = b.min(n);
                axpy::<K>(alpha, &row[a..b], &mut y[a..b]);
            }
        }
    }
}

/// The nonzero segments of the rows of a row-major matrix, for the rows that are used
/// sparsely.
#[derive(Debug, Clone)]
pub(super) struct Segments {
    /// Row `j` is used through its segments (else densely).
    pub(super) sparse: Vec<bool>,
    /// `segs[ptr[j]..ptr[j + 1]]` are the (start, end) segments of a sparse row `j`.
    ptr: Vec<usize>,
    segs: Vec<(usize, usize)>,
}

impl Segments {
    /// Nonzero segments of the rows of the row-major `rows`×`cols` matrix `mat`. Runs of
    /// nonzeros separated by fewer than `GAP` zeros are merged (short segments do not
    /// vectorise). Only rows whose segments cover less than half of them are used sparsely:
    /// dense rows are processed four at a time, which more than pays for some zeros.
    pub(super) fn of(mat: &[f64], rows: usize, cols: usize) -> Self {
        const GAP: usize = 8;
        let mut sparse = vec![false; rows];
        let mut ptr = Vec::with_capacity(rows + 1);
        let mut segs = Vec::new();
        let mut row_segs: Vec<(usize, usize)> = Vec::new();
        ptr.push(0);
        for j in 0..rows {
            row_segs.clear();
            let row = &mat[j * cols..(j + 1) * cols];
            for (k, &v) in row.iter().enumerate() {
                if v == 0.0 {
                    continue;
                }
                match row_segs.last_mut() {
                    Some(last) if k - last.1 < GAP => last.1 = k + 1,
                    _ => row_segs.push((k, k + 1)),
                }
            }
            let covered: usize = row_segs.iter().map(|(a, b)| b - a).sum();
            if 2 * covered < cols {
                sparse[j] = true;
                segs.extend_from_slice(&row_segs);
            }
            ptr.push(segs.len());
        }
        Segments { sparse, ptr, segs }
    }

    /// The segments of row `j` (empty for a dense row).
    #[inline(always)]
    pub(super) fn of_row(&self, j: usize) -> &[(usize, usize)] {
        &self.segs[self.ptr[j]..self.ptr[j + 1]]
    }
}

/// A row-major matrix whose rows are used through their nonzero segments when sparse.
#[derive(Debug, Clone)]
pub(super) struct SparseRows {
    data: Vec<f64>,
    cols: usize,
    segs: Segments,
}

impl SparseRows {
    fn new(data: Vec<f64>, rows: usize, cols: usize) -> Self {
        let segs = Segments::of(&data, rows, cols);
        SparseRows { data, cols, segs }
    }

    /// Row `i` · v.
    #[inline(always)]
    pub(super) fn dot<K: Arith>(&self, i: usize, v: &[f64]) -> f64 {
        let row = &self.data[i * self.cols..(i + 1) * self.cols];
        if !self.segs.sparse[i] {
            return dot::<K>(row, v);
        }
        let mut t = 0.0;
        for &(a, b) in self.segs.of_row(i) {
            t += dot::<K>(&row[a..b], &v[a..b]);
        }
        t
    }

    /// y += α row `i`.
    #[inline(always)]
    pub(super) fn axpy<K: Arith>(&self, i: usize, alpha: f64, y: &mut [f64]) {
        let row = &self.data[i * self.cols..(i + 1) * self.cols];
        if !self.segs.sparse[i] {
            return axpy::<K>(alpha, row, y);
        }
        for &(a, b) in self.segs.of_row(i) {
            axpy::<K>(alpha, &row[a..b], &mut y[a..b]);
        }
    }
}

fn cpu_has_fma() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}
