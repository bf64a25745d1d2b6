//! The axes of a grid as the report sees them: which are numeric (get a figure of their own),
//! which is a seed, how the finished cells fall into the lines of a figure along one axis,
//! and the names those lines carry.
//!
//! An axis column is `(fi, j)`: column `j` of factor `fi` (a single axis has one column, a
//! `[[zip]]` group one per path). Rows hold their values in the order of the columns.
//!
//! **Names.** An axis is named in figures by the shortest dotted suffix of its path that ends
//! no other axis path of the grid: `horizon` for `controller.qp_mpc.horizon`, but
//! `controller.kind` and `quantizer.kind` when both are axes (their last segment alone would
//! read `kind=…, kind=…`). The Markdown text names axes by their full path.

use geokeep_experiments::grid::cell::display_value;
use geokeep_experiments::grid::merge::Row;
use geokeep_experiments::grid::spec::Factor;

/// Position of axis column `(fi, j)` among all the columns (in a row's `values`).
pub(super) fn column_index(factors: &[Factor], fi: usize, j: usize) -> usize {
    factors[..fi].iter().map(|f| f.paths.len()).sum::<usize>() + j
}

/// Every axis path of the grid, in the order of the columns.
pub(super) fn all_paths(factors: &[Factor]) -> Vec<&str> {
    factors
        .iter()
        .flat_map(|f| f.paths.iter().map(String::as_str))
        .collect()
}

/// The shortest dotted suffix of `path` that is not also a dotted suffix of another path of
/// `paths` (see the module docs); `path` whole when every suffix is shared.
pub(super) fn short_name<'a>(path: &'a str, paths: &[&str]) -> &'a str {
    let ends = |other: &str, suffix: &str| {
        other == suffix
            || other
                .strip_suffix(suffix)
                .is_some_and(|head| head.ends_with('.'))
    };
    let mut start = path.len();
    while let Some(dot) = path[..start].rfind('.') {
        let suffix = &path[dot + 1..];
        if !paths.iter().any(|&p| p != path && ends(p, suffix)) {
            return suffix;
        }
        start = dot;
    }
    path
}

/// The last segment of a dotted path (`seed` of `uncertainty.seed`).
fn last_segment(path: &str) -> &str {
    path.rsplit('.').next().unwrap_or(path)
}

/// Whether an axis path is a seed (its last segment is `seed`).
pub(super) fn is_seed(path: &str) -> bool {
    last_segment(path) == "seed"
}

/// The first factor that is a seed axis alone (one path, ending in `seed`, two values or
/// more).
pub(super) fn seed_factor(factors: &[Factor]) -> Option<usize> {
    factors
        .iter()
        .position(|f| f.paths.len() == 1 && is_seed(&f.paths[0]) && f.levels.len() >= 2)
}

/// The axes that get a figure of their own: `(factor, column)` whose values are all numbers,
/// or all epochs, with at least two distinct values.
pub(super) fn numeric_axes(factors: &[Factor]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    for (fi, f) in factors.iter().enumerate() {
        for j in 0..f.paths.len() {
            if is_seed(&f.paths[j]) {
                continue;
            }
            let xs: Option<Vec<f64>> = f.levels.iter().map(|l| axis_x(&l[j])).collect();
            if let Some(mut xs) = xs {
                xs.sort_by(f64::total_cmp);
                xs.dedup();
                if xs.len() >= 2 {
                    out.push((fi, j));
                }
            }
        }
    }
    out
}

/// A value's position on a numeric axis: the number, or an epoch in Julian years (TT).
pub(super) fn axis_x(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Integer(i) => Some(*i as f64),
        toml::Value::Float(f) if f.is_finite() => Some(*f),
        toml::Value::String(s) => geokeep_model::time::parse_utc(s)
            .ok()
            .map(|e| 2000.0 + 100.0 * geokeep_model::time::tt_centuries_j2000(&e)),
        _ => None,
    }
}

/// Whether column `j` of a factor is a positive quantity (numbers, all > 0; not epochs), so
/// that a power law in it means something.
pub(super) fn is_quantity(f: &Factor, j: usize) -> bool {
    f.levels.iter().all(|l| match &l[j] {
        toml::Value::Integer(i) => *i > 0,
        toml::Value::Float(x) => x.is_finite() && *x > 0.0,
        _ => false,
    })
}

/// The level of factor `fi` of a row (its values at the factor's columns).
pub(super) fn level_of(row: &Row, factors: &[Factor], fi: usize) -> Vec<toml::Value> {
    let start = column_index(factors, fi, 0);
    row.values[start..start + factors[fi].paths.len()].to_vec()
}

/// One line of a figure along an axis: the rows that share their values of every other axis
/// column, and the legend name those values make.
#[derive(Debug, Clone)]
pub(super) struct Line<'a> {
    /// `(path, value)` of every axis column the line holds fixed.
    pub key: Vec<(String, toml::Value)>,
    /// Its legend name ([`line_name`]).
    pub name: String,
    /// Its rows, in the order given.
    pub members: Vec<&'a Row>,
}

/// Whether column `j` of factor `fi` tells its levels apart (every level has its own value), so
/// that in a `[[zip]]` group the other columns move with it along its axis.
fn leads_its_group(factors: &[Factor], fi: usize, j: usize) -> bool {
    let f = &factors[fi];
    f.levels
        .iter()
        .enumerate()
        .all(|(a, la)| f.levels[..a].iter().all(|lb| lb[j] != la[j]))
}

/// The rows grouped by their values of every axis column but column `j` of factor `fi`, in
/// first-seen order. In a `[[zip]]` group whose levels column `j` tells apart, the group's
/// other columns move with it and are left out of the key too (a line along `controller.dt_s`
/// zipped with the horizon runs through all its levels); otherwise they are part of the key,
/// so that a line never joins levels which differ in another column of the group.
pub(super) fn lines_without<'a>(
    factors: &[Factor],
    fi: usize,
    j: usize,
    ok: &[&'a Row],
) -> Vec<Line<'a>> {
    let paths = all_paths(factors);
    let start = column_index(factors, fi, 0);
    let skipped = if leads_its_group(factors, fi, j) {
        start..start + factors[fi].paths.len()
    } else {
        start + j..start + j + 1
    };
    // A column with one value in every level tells the lines nothing: left out of the names.
    let constant: Vec<bool> = factors
        .iter()
        .flat_map(|f| {
            (0..f.paths.len()).map(move |c| f.levels.iter().all(|l| l[c] == f.levels[0][c]))
        })
        .collect();
    let mut lines: Vec<Line<'a>> = Vec::new();
    for r in ok {
        let key: Vec<(String, toml::Value)> = paths
            .iter()
            .zip(&r.values)
            .enumerate()
            .filter(|&(c, _)| !skipped.contains(&c) && !constant[c])
            .map(|(_, (p, v))| ((*p).to_string(), v.clone()))
            .collect();
        match lines.iter_mut().find(|l| l.key == key) {
            Some(line) => line.members.push(r),
            None => lines.push(Line {
                name: line_name(&key, &paths),
                key,
                members: vec![r],
            }),
        }
    }
    lines
}

/// The legend name of a line holding `key` fixed: `name=value` of each column, each axis by
/// its [`short_name`] among `paths`; "all cells" when it holds none.
pub(super) fn line_name(key: &[(String, toml::Value)], paths: &[&str]) -> String {
    if key.is_empty() {
        return "all cells".into();
    }
    key.iter()
        .map(|(p, v)| format!("{}={}", short_name(p, paths), display_value(v)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The other columns of a `[[zip]]` group that move with column `j` along its axis (see
/// [`lines_without`]), as text; `None` when there are none.
pub(super) fn alongside(factors: &[Factor], fi: usize, j: usize) -> Option<String> {
    let f = &factors[fi];
    let others: Vec<String> = (0..f.paths.len())
        .filter(|&c| c != j && f.levels.iter().any(|l| l[c] != f.levels[0][c]))
        .map(|c| format!("`{}`", f.paths[c]))
        .collect();
    (f.zipped && !others.is_empty() && leads_its_group(factors, fi, j)).then(|| others.join(", "))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_are_named_by_their_shortest_unique_suffix() {
        let paths = [
            "controller.kind",
            "quantizer.kind",
            "controller.qp_mpc.horizon",
            "uncertainty.seed",
        ];
        let names: Vec<&str> = paths.iter().map(|p| short_name(p, &paths)).collect();
        assert_eq!(
            names,
            ["controller.kind", "quantizer.kind", "horizon", "seed"]
        );
        // Alone, `quantizer.kind` is just `kind`.
        assert_eq!(short_name("quantizer.kind", &["quantizer.kind"]), "kind");
        // Two segments shared: three are needed.
        let deep = ["a.x.kind", "b.x.kind"];
        assert_eq!(short_name("a.x.kind", &deep), "a.x.kind");
        // A segment that merely ends the same way (`fine_kind`) is not a shared suffix.
        assert_eq!(short_name("a.kind", &["a.kind", "b.fine_kind"]), "kind");
        // A path that is itself a suffix of another keeps all of it.
        assert_eq!(short_name("x.kind", &["x.kind", "a.x.kind"]), "x.kind");
        assert_eq!(short_name("a.x.kind", &["x.kind", "a.x.kind"]), "a.x.kind");
    }

    #[test]
    fn two_kind_axes_give_distinguishable_line_names() {
        let paths = ["controller.kind", "quantizer.kind", "controller.dt_s"];
        let key = |c: &str, q: &str| {
            vec![
                ("controller.kind".to_string(), toml::Value::from(c)),
                ("quantizer.kind".to_string(), toml::Value::from(q)),
            ]
        };
        let a = line_name(&key("qp-mpc", "pwm"), &paths);
        let b = line_name(&key("pwm", "qp-mpc"), &paths);
        assert_eq!(a, "controller.kind=qp-mpc, quantizer.kind=pwm");
        assert_eq!(b, "controller.kind=pwm, quantizer.kind=qp-mpc");
        assert_ne!(a, b);
        assert_eq!(line_name(&[], &paths), "all cells");
    }

    #[test]
    fn epochs_and_numbers_are_numeric_axes() {
        assert_eq!(axis_x(&toml::Value::Float(2.5)), Some(2.5));
        assert_eq!(axis_x(&toml::Value::Integer(3)), Some(3.0));
        let y = axis_x(&toml::Value::String("2017-01-01T00:00:00Z".into())).unwrap();
        assert!((y - 2017.0).abs() < 0.01, "{y}");
        assert_eq!(axis_x(&toml::Value::String("pwm".into())), None);
        assert!(is_seed("uncertainty.seed") && !is_seed("quantizer.kind"));
    }
}
