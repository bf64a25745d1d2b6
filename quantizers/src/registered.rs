//! What a quantizer that configuration can choose implements ([`Registered`]), and the
//! settings of one that has none ([`NoSettings`]). The quantizers import these; the registry
//! ([`crate::registry`]) lists the quantizers and imports them in turn.

use crate::{Quantizer, QuantizerError};
use geokeep_model::error::{Checked, ConfigError, Validate};
use geokeep_model::spacecraft::Geometry;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::fmt::Debug;

/// A quantizer that configuration can choose.
pub trait Registered: Quantizer + Sized + 'static {
    /// The name in configuration files, on the command line and in outputs (`"pwm"`).
    const NAME: &'static str;
    /// One line for help texts.
    const HELP: &'static str;
    /// The settings table `[quantizer.<field>]`; `Default` is the paper's (or documented)
    /// choice.
    type Settings: Validate + Default + Clone + PartialEq + Debug + Serialize + DeserializeOwned;

    /// Builds the quantizer for the thrusters of `geometry`.
    fn build(
        settings: Checked<&Self::Settings>,
        geometry: &Geometry,
    ) -> Result<Self, QuantizerError>;
}

/// Settings of a quantizer that has none (an empty table).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoSettings {}

impl Validate for NoSettings {
    fn validate(&self, _prefix: &str) -> Result<(), ConfigError> {
        Ok(())
    }
}
