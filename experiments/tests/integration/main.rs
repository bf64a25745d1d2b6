//! The closed loop, its outputs and its studies: every integration test of this package in one test binary (one link
//! instead of one per file), each file a module.

mod common;

mod closed_loop;
mod earth_of_date;
mod efficiency;
mod faults;
mod fleet;
mod ground;
mod lock_step;
mod miqp_export;
mod navigation;
mod operations;
mod seams;
mod timeseries;
mod uncertainty;
