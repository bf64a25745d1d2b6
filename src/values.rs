//! Command-line values declared to clap rather than checked after parsing: a bad value is
//! refused while the arguments are read, by a message that names the flag, the value and what
//! is accepted, before anything is loaded, run or written.
//!
//! The controllers, quantizers, built-in scenarios and paper cases are read from their
//! registries (`ControllerKind::ALL`, `QuantizerKind::ALL`, `config::SCENARIOS`,
//! `reproduce::CASE_NAMES`), which live in crates that do not depend on clap: a kind added to a
//! registry appears in `--help` and is accepted with no change here.

use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
use geokeep_experiments::config::ControllerKind;
use geokeep_experiments::grid::Shard;
use geokeep_quantizers::QuantizerKind;
use std::num::NonZeroUsize;

/// A kind listed by a registry: its names on the command line, in registration order, each
/// with one line of help.
pub trait Listed: Copy + Send + Sync + 'static {
    /// Every registered kind, in registration order.
    fn all() -> &'static [Self];
    /// The command-line (and configuration) name.
    fn name(self) -> &'static str;
    /// One line of help, shown by `--help`.
    fn help(self) -> &'static str;
}

impl Listed for ControllerKind {
    fn all() -> &'static [Self] {
        ControllerKind::ALL
    }
    fn name(self) -> &'static str {
        self.as_str()
    }
    fn help(self) -> &'static str {
        ControllerKind::help(self)
    }
}

impl Listed for QuantizerKind {
    fn all() -> &'static [Self] {
        &QuantizerKind::ALL
    }
    fn name(self) -> &'static str {
        self.as_str()
    }
    fn help(self) -> &'static str {
        QuantizerKind::help(self)
    }
}

/// The parser of a registry's kinds: accepts exactly the registered names, and lists them
/// with their help in `--help` and in the error of a name it does not know.
pub fn kind<K: Listed>() -> impl TypedValueParser<Value = K> {
    kind_of(K::all())
}

/// As [`kind`], for some of the registered kinds only (a command that knows a few of them).
pub fn kind_of<K: Listed>(kinds: &'static [K]) -> impl TypedValueParser<Value = K> {
    PossibleValuesParser::new(
        kinds
            .iter()
            .map(|k| PossibleValue::new(k.name()).help(k.help())),
    )
    .map(move |name: String| {
        *kinds
            .iter()
            .find(|k| k.name() == name)
            .expect("the parser accepts the listed names only")
    })
}

/// The built-in scenarios (`config::SCENARIOS`), by name.
pub fn scenario() -> PossibleValuesParser {
    PossibleValuesParser::new(geokeep_experiments::config::SCENARIOS)
}

/// The paper's cases (`reproduce::CASE_NAMES`), by name.
pub fn case() -> PossibleValuesParser {
    PossibleValuesParser::new(geokeep_experiments::reproduce::CASE_NAMES)
}

/// `--shard`: `K/N` (1-based) or `slurm`, resolved against the environment when parsed, so a
/// shard that does not exist is refused before the spec is read. The message says which of K
/// and N (or which Slurm variable) is wrong; clap names the flag and the value before it.
pub fn shard(text: &str) -> Result<Shard, String> {
    Shard::parse(text, |name| std::env::var(name).ok()).map_err(|e| {
        let message = e.to_string();
        match message.strip_prefix(&format!("--shard {text}: ")) {
            Some(reason) => reason.to_string(),
            None => message,
        }
    })
}

/// A count of at least one (`--jobs`, `--count`).
pub fn count(text: &str) -> Result<NonZeroUsize, String> {
    let n: usize = text
        .trim()
        .parse()
        .map_err(|_| "must be a whole number ≥ 1".to_string())?;
    NonZeroUsize::new(n).ok_or_else(|| "must be at least 1".to_string())
}

/// A finite number > 0 (days, steps).
pub fn positive(text: &str) -> Result<f64, String> {
    let v: f64 = text
        .trim()
        .parse()
        .map_err(|_| "must be a number".to_string())?;
    if !v.is_finite() || v <= 0.0 {
        return Err("must be a finite number > 0".into());
    }
    Ok(v)
}

/// A UTC epoch (ISO 8601), checked as [`geokeep_model::time::parse_utc`] reads it and kept as
/// written (it goes into the configuration as text, or is read again by the command).
pub fn epoch(text: &str) -> Result<String, geokeep_model::time::TimeError> {
    geokeep_model::time::parse_utc(text).map(|_| text.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_registered_kind_parses_back_to_itself() {
        fn round_trip<K: Listed + PartialEq + std::fmt::Debug>() {
            let cmd = clap::Command::new("t");
            for &k in K::all() {
                let got = kind::<K>()
                    .parse_ref(&cmd, None, std::ffi::OsStr::new(k.name()))
                    .unwrap();
                assert_eq!(got, k);
            }
            assert!(kind::<K>()
                .parse_ref(&cmd, None, std::ffi::OsStr::new("no-such-kind"))
                .is_err());
        }
        round_trip::<ControllerKind>();
        round_trip::<QuantizerKind>();
    }

    #[test]
    fn numbers_and_shards_say_what_is_wrong() {
        assert_eq!(count("3").unwrap().get(), 3);
        assert_eq!(count("0").unwrap_err(), "must be at least 1");
        assert!(count("-1").is_err() && count("two").is_err());
        assert_eq!(positive("0.5").unwrap(), 0.5);
        for bad in ["0", "-1", "NaN", "inf", "x"] {
            assert!(positive(bad).is_err(), "{bad}");
        }
        assert_eq!(shard("2/3").unwrap(), Shard::Part { k: 2, n: 3 });
        let e = shard("3/2").unwrap_err();
        assert!(e.starts_with("K must be between 1 and N = 2"), "{e}");
        assert!(shard("2").unwrap_err().contains("K/N"));
    }
}
