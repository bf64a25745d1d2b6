//! Helpers shared by the closed-loop integration tests.

use geokeep_experiments::config::{CheckedConfig, Config};
use geokeep_experiments::run::{run, Summary};
use geokeep_sim::{Protocol, RunOutput};

/// Runs `cfg` for `days`, scoring the last `scored` of them.
pub fn run_days(cfg: &Config, days: f64, scored: f64) -> (Summary, RunOutput) {
    run(
        &cfg.clone().check().unwrap(),
        Protocol {
            days,
            scored_days: scored,
        },
        |_| {},
    )
    .unwrap()
}

/// A configuration from TOML text on top of its scenario, checked.
pub fn config(toml: &str) -> CheckedConfig {
    Config::from_toml_str(toml, "<test>")
        .unwrap()
        .check()
        .unwrap()
}
