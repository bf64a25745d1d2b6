//! One module per command; `shared` holds what several of them use.

pub mod config;
pub mod ephemeris;
pub mod grid;
pub mod model;
pub mod propagate;
pub mod qp_sample;
pub mod report;
pub mod reproduce;
pub mod run;
pub mod shared;
