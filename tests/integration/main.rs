//! The cross-crate tests of the command line and the library: every integration test of this package in one test binary (one link
//! instead of one per file), each file a module.

mod cli_config;
mod cli_ephemeris;
mod cli_grid;
mod cli_milp;
mod cli_model;
mod cli_propagate;
mod cli_reproduce;
mod cli_run;
mod cli_values;
