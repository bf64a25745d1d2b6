//! Ground in the loop (docs/ground.md): the satellite executes firing tables uploaded at
//! contacts, open loop between them, while ground stations range it; at each contact the ground
//! determines the orbit over the last arc, flies its prediction forward with a controller and a
//! quantizer of the registries, and uploads what they commanded.
//!
//! - [`config`]: the `[ground]` table;
//! - [`table`]: the firing table and the on-board sequencer that executes it;
//! - [`planner`]: the ground's prediction and plan;
//! - [`flight`]: the grounded loop ([`GroundedLoop`]) and its figures.

pub mod config;
pub mod flight;
pub mod planner;
pub mod table;

pub use config::{GroundConfig, Planning};
pub use flight::{ContactRecord, GroundOutput, GroundSummary, GroundedLoop};
pub use planner::{Prediction, RoleFactory};
pub use table::{TableExecutor, UploadTable};
