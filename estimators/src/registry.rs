//! The registry of estimators: one line per estimator in `estimators!` gives its
//! configuration name (`navigation.estimator`), its help line and its constructor. Adding an
//! estimator is one new file (the estimator and a [`Registered`] impl), its variant of
//! [`EstimatorKind`] (in [`crate::config`], the `[navigation]` table) and one registration
//! line below; a variant without its line, or a line without its variant, does not compile.
//! What an estimator implements and is built from is in [`crate::registered`], which the
//! estimators import; nothing imports this file back.

use crate::estimator::Estimator;

pub use crate::config::EstimatorKind;
pub use crate::registered::{BuildContext, EstimatorError, Registered};

macro_rules! estimators {
    ($( $variant:ident => $ty:ty ),+ $(,)?) => {
        impl EstimatorKind {
            /// Every registered estimator, in registration order.
            pub const ALL: &'static [EstimatorKind] = &[$(EstimatorKind::$variant),+];

            /// The configuration name.
            pub fn as_str(self) -> &'static str {
                match self {
                    $(EstimatorKind::$variant => <$ty as Registered>::NAME,)+
                }
            }

            /// One line of help.
            pub fn help(self) -> &'static str {
                match self {
                    $(EstimatorKind::$variant => <$ty as Registered>::HELP,)+
                }
            }
        }

        /// Builds the configured estimator.
        pub fn build(ctx: &BuildContext<'_>) -> Result<Box<dyn Estimator>, EstimatorError> {
            Ok(match ctx.nav.estimator {
                $(EstimatorKind::$variant => Box::new(<$ty as Registered>::build(ctx)?),)+
            })
        }
    };
}

// The registered estimators: one line each.
estimators! {
    Perfect => crate::perfect::Perfect,
    Raw => crate::raw::Raw,
    Kalman => crate::kalman::Kalman,
    Ekf => crate::ekf::Ekf,
}

geokeep_model::registered_names!(EstimatorKind, "estimator", "navigation.estimator");
