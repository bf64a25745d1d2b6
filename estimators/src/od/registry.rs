//! The registry of orbit determination methods: one line per method in `od_methods!` gives
//! its configuration name (`ground.od`), its help line and its constructor.

use super::OrbitDetermination;

/// The orbit determination method (`ground.od`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum OdKind {
    /// Weighted least squares over the arc ([`super::batch::Batch`]).
    #[default]
    Batch,
}

/// What a registered method provides.
pub trait RegisteredOd: OrbitDetermination + Sized + 'static {
    /// The configuration name.
    const NAME: &'static str;
    /// One line of help.
    const HELP: &'static str;
    /// The method with its default settings.
    fn create() -> Self;
}

macro_rules! od_methods {
    ($( $variant:ident => $ty:ty ),+ $(,)?) => {
        impl OdKind {
            /// Every registered method, in registration order.
            pub const ALL: &'static [OdKind] = &[$(OdKind::$variant),+];

            /// The configuration name.
            pub fn as_str(self) -> &'static str {
                match self {
                    $(OdKind::$variant => <$ty as RegisteredOd>::NAME,)+
                }
            }

            /// One line of help.
            pub fn help(self) -> &'static str {
                match self {
                    $(OdKind::$variant => <$ty as RegisteredOd>::HELP,)+
                }
            }
        }

        /// Builds the configured orbit determination method.
        pub fn build(kind: OdKind) -> Box<dyn OrbitDetermination> {
            match kind {
                $(OdKind::$variant => Box::new(<$ty as RegisteredOd>::create()),)+
            }
        }
    };
}

// The registered methods: one line each.
od_methods! {
    Batch => super::batch::Batch,
}

geokeep_model::registered_names!(OdKind, "orbit determination", "ground.od");
