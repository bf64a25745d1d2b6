//! One satellite at a time (`fleet.one_at_a_time`, docs/fleet.md §3): each control period is
//! cut into as many equal firing slots as the fleet has satellites, and satellite `j` may fire
//! in slot `j` only. The planners are told the other slots as forbidden time, as they are told
//! a forbidden shadow, and the physics delivers nothing outside the satellite's own slot, so
//! no two satellites of the fleet ever fire at once.

use crate::operations::Interval;

/// Satellite `index`'s firing slot among `of` in every period of `dt`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FiringSlot {
    /// The satellite's slot (0-based).
    pub index: usize,
    /// Slots per period (the fleet's size, ≥ 1).
    pub of: usize,
    /// The control period (s); periods start at multiples of it.
    pub dt: f64,
}

impl FiringSlot {
    /// The slot's own time in the period starting at `t0`.
    pub fn allowed(&self, t0: f64) -> Interval {
        let w = self.dt / self.of as f64;
        let start = t0 + self.index as f64 * w;
        // The last slot ends exactly at the period's end.
        let end = if self.index + 1 == self.of {
            t0 + self.dt
        } else {
            start + w
        };
        Interval::new(start, end)
    }

    /// The forbidden time of the period starting at `t0` (sorted, disjoint).
    pub fn forbidden(&self, t0: f64) -> Vec<Interval> {
        if self.of <= 1 {
            return Vec::new();
        }
        let own = self.allowed(t0);
        let mut out = Vec::with_capacity(2);
        if own.start > t0 {
            out.push(Interval::new(t0, own.start));
        }
        if own.end < t0 + self.dt {
            out.push(Interval::new(own.end, t0 + self.dt));
        }
        out
    }
}

/// The union of two sorted, disjoint interval lists, sorted and disjoint.
pub fn union(a: &[Interval], b: &[Interval]) -> Vec<Interval> {
    if b.is_empty() {
        return a.to_vec();
    }
    if a.is_empty() {
        return b.to_vec();
    }
    let mut all: Vec<Interval> = a.iter().chain(b).copied().collect();
    all.sort_by(|x, y| x.start.total_cmp(&y.start));
    let mut out: Vec<Interval> = Vec::with_capacity(all.len());
    for iv in all {
        match out.last_mut() {
            Some(last) if iv.start <= last.end => last.end = last.end.max(iv.end),
            _ => out.push(iv),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_slots_of_a_fleet_tile_the_period_without_overlap() {
        let dt = 3600.0;
        let t0 = 7.0 * dt;
        let slots: Vec<Interval> = (0..7)
            .map(|index| FiringSlot { index, of: 7, dt }.allowed(t0))
            .collect();
        assert_eq!(slots[0].start, t0);
        assert_eq!(slots[6].end, t0 + dt);
        for w in slots.windows(2) {
            assert!((w[0].end - w[1].start).abs() < 1e-9);
        }
        let s = FiringSlot {
            index: 3,
            of: 7,
            dt,
        };
        let f = s.forbidden(t0);
        let total: f64 = f.iter().map(|iv| iv.end - iv.start).sum();
        assert!((total - dt * 6.0 / 7.0).abs() < 1e-9);
        assert!(FiringSlot {
            index: 0,
            of: 1,
            dt
        }
        .forbidden(t0)
        .is_empty());
    }

    #[test]
    fn union_merges_overlaps() {
        let a = [Interval::new(0.0, 2.0), Interval::new(5.0, 6.0)];
        let b = [Interval::new(1.0, 3.0), Interval::new(7.0, 8.0)];
        let u = union(&a, &b);
        assert_eq!(
            u,
            vec![
                Interval::new(0.0, 3.0),
                Interval::new(5.0, 6.0),
                Interval::new(7.0, 8.0)
            ]
        );
    }
}
