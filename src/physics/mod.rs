//! The pure physics core: no FFI, no unsafe, no global state (docs/model.md).

pub mod angling;
pub mod connection;
pub mod curve;
pub mod draft_gear;
pub mod draft_gear_law;
pub mod dual;
mod fields;
pub mod friction_gear;
pub mod kinematics;
pub mod presets;
pub mod stability;
pub mod step;
#[doc(hidden)]
pub mod test_rng;

pub use angling::{AnglingMechanism, FrictionModel, FrictionPair, FrictionState, ShoulderModel};
pub use connection::{Connection, ConnectionParams, ConnectionState, GeometryError, Loads, ParamError, Side};
pub use draft_gear::{DraftGear, GearResponse, SeriesGear, VelocityBand, VelocityBandState};
pub use draft_gear_law::{DraftGearLaw, DraftGearState, LawState};
pub use dual::{Dual, Scalar};
pub use friction_gear::{DraftGearModel, FrictionGear, FrictionGearState};
pub use kinematics::{BodyState, Kinematics, PlanarBody};
pub use presets::{Preset, PresetError};
pub use stability::StabilityInputs;
#[cfg(test)]
mod test_support;
