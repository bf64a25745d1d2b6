//! The integration tests of geokeep-report, one module per feature.

mod legend;
mod run_report;
