//! The registry of controllers: one line per controller in `controllers!` gives its
//! configuration kind (`controller.kind`), its name on the command line and in outputs, its
//! settings table (`[controller.<field>]`), the "known: …" list of error messages and help
//! texts, and its constructor. Adding a controller is one new file (the controller, its
//! settings type and a [`Registered`] impl) plus one registration line below. What a
//! controller implements and is built from is in [`crate::registered`], which the controllers
//! import; nothing imports this file back.

use crate::controller::{Controller, ControllerError};
use crate::mpc::StateBounds;
use crate::weights::MpcWeights;
use geokeep_model::error::{require_positive, Checked, ConfigError, Validate};
use geokeep_model::linear::LinearModel;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

pub use crate::registered::{BuildContext, Registered};

/// How the station windows become the controller's sampled position bounds: they hold at
/// its samples only, once per Δt, while the windows are judged on the truth at every
/// integration step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BoundsMode {
    /// The windows themselves (eq. 10 as printed). Between samples the orbit-rate motion
    /// bulges past a bound it touches at two samples by up to `1/cos(nΔt/2) − 1` (0.87 % at
    /// Δt = 1 h).
    Window,
    /// Position bounds tightened so that the motion between samples stays within the window:
    /// scaled by `cos(nΔt/2)` for the orbit-rate motion, less the bend the largest
    /// perturbation acceleration can add within the period. Attitude bounds are the windows.
    Intersample,
    /// As `Intersample`, with the largest thrust acceleration along each axis added to the
    /// perturbation's (every thruster that pushes that way at f_max for the whole period): an
    /// inward firing at a bound then cannot bend the path out between two samples either.
    IntersampleThrust,
}

impl BoundsMode {
    /// The TOML spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Window => "window",
            Self::Intersample => "intersample",
            Self::IntersampleThrust => "intersample-thrust",
        }
    }
}

macro_rules! controllers {
    ($( $variant:ident => $field:ident : $ty:ty ),+ $(,)?) => {
        /// Which controller runs (`controller.kind`), one variant per registered controller.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum ControllerKind {
            $(
                #[doc = concat!("[`", stringify!($ty), "`]")]
                $variant,
            )+
        }

        impl ControllerKind {
            /// Every registered controller, in registration order.
            pub const ALL: &'static [ControllerKind] = &[$(ControllerKind::$variant),+];

            /// The configuration and command-line name.
            pub fn as_str(self) -> &'static str {
                match self {
                    $(ControllerKind::$variant => <$ty as Registered>::NAME,)+
                }
            }

            /// One line of help.
            pub fn help(self) -> &'static str {
                match self {
                    $(ControllerKind::$variant => <$ty as Registered>::HELP,)+
                }
            }
        }

        /// The outer-loop controller: its kind, sampling period, weights and bounds shared by
        /// every controller, and one settings table per registered controller.
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
        #[serde(deny_unknown_fields, default)]
        pub struct ControllerConfig {
            /// Which controller runs.
            pub kind: ControllerKind,
            /// Control period Δt (s); the paper uses 1 h.
            pub dt_s: f64,
            /// Cost weights (shared by the MPCs, their terminal cost and the LQR).
            pub weights: MpcWeights,
            /// How the station windows become the controller's sampled position bounds.
            pub bounds: BoundsMode,
            /// Bound the attitude error (eq. 10's ±0.02°). Off only for station keeping alone.
            pub attitude_bounds: bool,
            /// Carry the disturbance torque at the nominal state (SRP) in the forecast
            /// ([`LinearModel::with_torque_forecast`]); the paper's eq. 7 has none.
            pub forecast_torque: bool,
            $(
                #[doc = concat!("Settings of `", stringify!($field), "` ([`", stringify!($ty), "`]).")]
                pub $field: <$ty as Registered>::Settings,
            )+
        }

        impl Default for ControllerConfig {
            fn default() -> Self {
                Self {
                    kind: ControllerKind::QpMpc,
                    dt_s: 3600.0,
                    weights: MpcWeights::default(),
                    bounds: BoundsMode::Intersample,
                    attitude_bounds: true,
                    forecast_torque: false,
                    $($field: Default::default(),)+
                }
            }
        }

        impl ControllerConfig {
            /// Forecast steps the configured controller needs.
            pub fn horizon(&self) -> usize {
                match self.kind {
                    $(ControllerKind::$variant => <$ty as Registered>::horizon(&self.$field),)+
                }
            }

            fn validate_settings(&self, prefix: &str) -> Result<(), ConfigError> {
                $(self.$field.validate(&format!("{prefix}.{}", stringify!($field)))?;)+
                Ok(())
            }
        }

        /// Builds the configured controller on `model` with the given soft state bounds.
        pub fn build(
            cfg: Checked<&ControllerConfig>,
            model: &Arc<LinearModel>,
            bounds: StateBounds,
        ) -> Result<Box<dyn Controller + Send>, ControllerError> {
            build_keeping_out(cfg, model, bounds, None)
        }

        /// [`build`] for a satellite of a coordinated fleet: with the keep-out rows of
        /// [`crate::keep_out`] in units of the separation `keep_out_m` (m) when it is given.
        /// Controllers that cannot keep out refuse it with a configuration error.
        pub fn build_keeping_out(
            cfg: Checked<&ControllerConfig>,
            model: &Arc<LinearModel>,
            bounds: StateBounds,
            keep_out_m: Option<f64>,
        ) -> Result<Box<dyn Controller + Send>, ControllerError> {
            let ctx = BuildContext {
                model,
                weights: cfg.map(|c| &c.weights),
                bounds,
                keep_out_m,
            };
            Ok(match cfg.kind {
                $(ControllerKind::$variant => {
                    Box::new(<$ty as Registered>::build(&ctx, cfg.map(|c| &c.$field))?)
                })+
            })
        }
    };
}

// The registered controllers: one line each.
controllers! {
    QpMpc => qp_mpc: crate::qp_mpc::QpMpc,
    Lqr => lqr: crate::lqr::LqrController,
    MilpMpc => milp_mpc: crate::milp_mpc::MilpMpc,
}

geokeep_model::registered_names!(ControllerKind, "controller", "controller.kind");

// Written out because the enum is generated by `controllers!`: the default is the paper's
// controller, whichever position its registration line has.
#[allow(clippy::derivable_impls)]
impl Default for ControllerKind {
    fn default() -> Self {
        ControllerKind::QpMpc
    }
}

impl Validate for ControllerConfig {
    fn validate(&self, prefix: &str) -> Result<(), ConfigError> {
        require_positive(&format!("{prefix}.dt_s"), self.dt_s)?;
        if self.dt_s < 60.0 || self.dt_s > 86_400.0 {
            return Err(ConfigError::invalid(
                format!("{prefix}.dt_s"),
                self.dt_s,
                "must be between 60 s and one day",
            ));
        }
        if self.bounds != BoundsMode::Window && self.dt_s > 6.0 * 3600.0 {
            return Err(ConfigError::invalid(
                format!("{prefix}.dt_s"),
                self.dt_s,
                format!(
                    "must be at most 6 h with bounds = \"{}\" (cos(nΔt/2) ≥ 0.7); \
                     use bounds = \"window\" for longer periods",
                    self.bounds.as_str()
                ),
            ));
        }
        self.weights.validate(&format!("{prefix}.weights"))?;
        self.validate_settings(prefix)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_unknown_names_list_the_registry() {
        for &k in ControllerKind::ALL {
            assert_eq!(ControllerKind::parse(k.as_str()).unwrap(), k);
            let json = serde_json::to_string(&k).unwrap();
            assert_eq!(serde_json::from_str::<ControllerKind>(&json).unwrap(), k);
            assert!(!k.help().is_empty());
        }
        let e = ControllerKind::parse("pid").unwrap_err().to_string();
        assert!(e.contains("controller.kind") && e.contains("pid"), "{e}");
        assert!(e.contains(&ControllerKind::known()), "{e}");
        let e = serde_json::from_str::<ControllerKind>("\"pid\"").unwrap_err();
        assert!(e.to_string().contains("qp-mpc"), "{e}");
    }

    #[test]
    fn defaults_validate_and_the_horizon_follows_the_kind() {
        let c = ControllerConfig::default();
        c.validate("controller").unwrap();
        assert_eq!(c.horizon(), 15);
        let lqr = ControllerConfig {
            kind: ControllerKind::Lqr,
            ..ControllerConfig::default()
        };
        assert_eq!(lqr.horizon(), 0);
        let bad = ControllerConfig {
            dt_s: 30.0,
            ..ControllerConfig::default()
        };
        let e = bad.validate("controller").unwrap_err().to_string();
        assert!(e.contains("controller.dt_s") && e.contains("30"), "{e}");
    }
}
