//! The registry of quantizers: one line per quantizer in `quantizers!` gives its
//! configuration kind (`quantizer.kind`), its name on the command line and in outputs, its
//! settings table (`[quantizer.<field>]`), the "known: …" list of error messages and help
//! texts, and its constructor. Adding a quantizer to geokeep is one new file (the quantizer,
//! its settings type and a [`Registered`] impl) plus one registration line below; a quantizer
//! defined outside geokeep plugs into the closed loop through the [`Quantizer`] trait alone.
//! What a quantizer implements is in [`crate::registered`], which the quantizers import;
//! nothing imports this file back.

use crate::{Quantizer, QuantizerError};
use geokeep_model::error::{Checked, ConfigError, Validate};
use geokeep_model::spacecraft::Geometry;
use serde::{Deserialize, Serialize};

pub use crate::registered::{NoSettings, Registered};

macro_rules! quantizers {
    (default $default:ident; $( $variant:ident => $field:ident : $ty:ty ),+ $(,)?) => {
        /// Which quantizer runs (`quantizer.kind`), one variant per registered quantizer.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum QuantizerKind {
            $(
                #[doc = concat!("[`", stringify!($ty), "`]")]
                $variant,
            )+
        }

        impl QuantizerKind {
            /// Every registered quantizer, in registration order.
            pub const ALL: [QuantizerKind; 0 $(+ { let _ = stringify!($variant); 1 })+] =
                [$(QuantizerKind::$variant),+];

            /// The configuration and command-line name.
            pub fn as_str(self) -> &'static str {
                match self {
                    $(QuantizerKind::$variant => <$ty as Registered>::NAME,)+
                }
            }

            /// One line of help.
            pub fn help(self) -> &'static str {
                match self {
                    $(QuantizerKind::$variant => <$ty as Registered>::HELP,)+
                }
            }
        }

        impl Default for QuantizerKind {
            fn default() -> Self {
                QuantizerKind::$default
            }
        }

        /// The `[quantizer]` table: which quantizer, and one settings table per registered
        /// quantizer. `Default` is the paper's §IV: sequential PWM with `N_p = 5`.
        #[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
        #[serde(deny_unknown_fields, default)]
        pub struct QuantizerConfig {
            /// The quantizer used.
            pub kind: QuantizerKind,
            $(
                #[doc = concat!("Settings of `", stringify!($field), "` ([`", stringify!($ty), "`]).")]
                pub $field: <$ty as Registered>::Settings,
            )+
        }

        impl Validate for QuantizerConfig {
            /// Checks the settings of every quantizer, used or not.
            fn validate(&self, prefix: &str) -> Result<(), ConfigError> {
                $(self.$field.validate(&format!("{prefix}.{}", stringify!($field)))?;)+
                Ok(())
            }
        }

        /// Builds the configured quantizer for the thrusters of `geometry`.
        pub fn build(
            cfg: Checked<&QuantizerConfig>,
            geometry: &Geometry,
        ) -> Result<Box<dyn Quantizer>, QuantizerError> {
            Ok(match cfg.kind {
                $(QuantizerKind::$variant => {
                    Box::new(<$ty as Registered>::build(cfg.map(|c| &c.$field), geometry)?)
                })+
            })
        }
    };
}

// The registered quantizers: one line each.
quantizers! {
    default Pwm;
    Continuous => continuous: crate::continuous::Continuous,
    Pwm => pwm: crate::pwm::SequentialPwm,
    SigmaDelta => sigma_delta: crate::sigma_delta::SigmaDelta,
    MilpExact => milp_exact: crate::milp_exact::MilpExact,
}

geokeep_model::registered_names!(QuantizerKind, "quantizer", "quantizer.kind");
