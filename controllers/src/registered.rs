//! What a controller that configuration can choose implements ([`Registered`]) and what it is
//! built from ([`BuildContext`]). The controllers import these; the registry
//! ([`crate::registry`]) lists the controllers and imports them in turn.

use crate::controller::{Controller, ControllerError};
use crate::mpc::StateBounds;
use crate::weights::MpcWeights;
use geokeep_model::error::{Checked, Validate};
use geokeep_model::linear::LinearModel;
use serde::de::DeserializeOwned;
use serde::Serialize;
use std::fmt::Debug;
use std::sync::Arc;

/// What every controller is built from.
#[derive(Debug, Clone)]
pub struct BuildContext<'a> {
    /// The shared linear model (eq. 7).
    pub model: &'a Arc<LinearModel>,
    /// The cost weights shared by every controller (eq. 10).
    pub weights: Checked<&'a MpcWeights>,
    /// The soft state bounds (SI), already adapted to the sampling
    /// ([`BoundsMode`](crate::registry::BoundsMode)).
    pub bounds: StateBounds,
    /// The separation (m) a coordinated fleet keeps: build the keep-out rows of
    /// [`crate::keep_out`] in units of it. `None` outside a coordinated fleet; a controller
    /// that cannot keep out refuses `Some`.
    pub keep_out_m: Option<f64>,
}

/// A controller that configuration can choose.
pub trait Registered: Controller + Send + Sized + 'static {
    /// The name in configuration files, on the command line and in outputs (`"qp-mpc"`).
    const NAME: &'static str;
    /// One line for help texts.
    const HELP: &'static str;
    /// The settings table `[controller.<field>]`; `Default` is the paper's (or the
    /// documented) choice.
    type Settings: Validate + Default + Clone + PartialEq + Debug + Serialize + DeserializeOwned;

    /// Number of forecast steps the controller will ask for with these settings (0 when it
    /// uses no forecast): it sizes the forecast and the ephemeris span of a run.
    fn horizon(settings: &Self::Settings) -> usize;

    /// Builds the controller.
    fn build(
        ctx: &BuildContext<'_>,
        settings: Checked<&Self::Settings>,
    ) -> Result<Self, ControllerError>;
}
