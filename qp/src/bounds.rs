//! What a bound of "no bound" is: a magnitude of at least [`INFINITY`] (or ±∞).

/// Bounds of at least this magnitude mean "no bound".
pub const INFINITY: f64 = 1e30;

/// `true` when `v` as a lower bound means "no bound".
#[inline]
pub(crate) fn no_lower(v: f64) -> bool {
    v <= -INFINITY
}

/// `true` when `v` as an upper bound means "no bound".
#[inline]
pub(crate) fn no_upper(v: f64) -> bool {
    v >= INFINITY
}
