//! The quantizers: every integration test of this package in one test binary (one link
//! instead of one per file), each file a module.

mod common;

mod config;
mod continuous;
mod milp_exact;
mod pwm;
mod sigma_delta;
