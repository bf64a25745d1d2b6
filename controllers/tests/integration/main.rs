//! The controllers: every integration test of this package in one test binary (one link
//! instead of one per file), each file a module.

mod keep_out;
mod lqr;
mod milp_mpc;
mod milp_operations;
mod qp_backends;
mod qp_mpc;
mod qp_mpc_options;
mod riccati;
mod stagewise;
