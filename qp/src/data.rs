//! The per-solve data of a QP: its linear term and bounds.

use nalgebra::DVector;

use crate::checks::{check_bound_pair, check_dim, check_vector_finite};
use crate::{QpError, INFINITY};

/// The data of a QP that change between solves: the linear term and the bounds.
///
/// A bound whose magnitude is at least [`INFINITY`] or that is ±∞ means "no bound";
/// `bl[i] = bu[i]` (`lb[i] = ub[i]`) is an equality row (a fixed variable).
#[derive(Debug, Clone, PartialEq)]
pub struct QpData {
    /// Linear term, n entries.
    pub f: DVector<f64>,
    /// Lower bounds on x, n entries.
    pub lb: DVector<f64>,
    /// Upper bounds on x, n entries.
    pub ub: DVector<f64>,
    /// Lower bounds on A x, m entries.
    pub bl: DVector<f64>,
    /// Upper bounds on A x, m entries.
    pub bu: DVector<f64>,
}

impl QpData {
    /// Linear term `f`, unbounded variables and `m` unbounded rows.
    pub fn unbounded(f: DVector<f64>, m: usize) -> Self {
        let n = f.len();
        QpData {
            f,
            lb: DVector::from_element(n, f64::NEG_INFINITY),
            ub: DVector::from_element(n, f64::INFINITY),
            bl: DVector::from_element(m, f64::NEG_INFINITY),
            bu: DVector::from_element(m, f64::INFINITY),
        }
    }

    /// Number of variables (entries of `f`).
    pub fn n(&self) -> usize {
        self.f.len()
    }

    /// Number of general rows (entries of `bl`).
    pub fn m(&self) -> usize {
        self.bl.len()
    }

    /// Checks the sizes against n variables and m rows, finiteness of `f` (NaN nowhere) and
    /// the order of the bounds. O(n + m), no allocation; every solve runs it.
    pub fn validate(&self, n: usize, m: usize) -> Result<(), QpError> {
        check_dim("f", "entries", n, self.f.len())?;
        check_dim("lb", "entries", n, self.lb.len())?;
        check_dim("ub", "entries", n, self.ub.len())?;
        check_dim("bl", "entries", m, self.bl.len())?;
        check_dim("bu", "entries", m, self.bu.len())?;
        // Fast path (one branch-light pass); the detailed checks name the culprit.
        let pair_ok = |lo: &DVector<f64>, hi: &DVector<f64>| {
            lo.iter().zip(hi.iter()).fold(true, |ok, (&l, &u)| {
                ok & (l <= u) & (l < INFINITY) & (u > -INFINITY)
            })
        };
        let f_ok = self.f.iter().fold(true, |ok, v| ok & v.is_finite());
        if f_ok && pair_ok(&self.lb, &self.ub) && pair_ok(&self.bl, &self.bu) {
            return Ok(());
        }
        check_vector_finite("f", &self.f)?;
        check_bound_pair("lb", "ub", &self.lb, &self.ub)?;
        check_bound_pair("bl", "bu", &self.bl, &self.bu)?;
        Ok(())
    }

    /// The lower and upper bound of constraint `c`: variable `c` for `c < n`, general row
    /// `c − n` otherwise.
    #[inline]
    pub(crate) fn limits(&self, c: usize) -> (f64, f64) {
        let n = self.f.len();
        if c < n {
            (self.lb[c], self.ub[c])
        } else {
            (self.bl[c - n], self.bu[c - n])
        }
    }
}
