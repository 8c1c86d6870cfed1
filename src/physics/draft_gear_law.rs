//! The draft-gear law of a connection (docs/model.md §2): the force its gears in series give
//! for a compression, its rate and the law's committed state; how that state advances along a
//! step and commits at its end; the energy the law dissipates; and the law's part of the
//! serialized state.
//!
//! One variant per law, each wrapping its own type: VelocityBand (§2.1, `draft_gear.rs`) and
//! Friction (§2.2, `friction_gear.rs`). The choice `DraftGearModel` (variables.toml) says which
//! law a connection follows; `DraftGearLaw` is that law built on the connection's series gear,
//! `DraftGearState` its committed state. A new law is its module (its law type and a state
//! type implementing [`LawState`]), its item in the `DraftGearModel` enumeration of
//! variables.toml, one variant in each of the two enums here and one arm in each of their
//! matches (exhaustive: the compiler lists them).
//!
//! Static dispatch only: the step calls `response` millions of times in a long train.

use super::draft_gear::{GearResponse, SeriesGear, VelocityBand, VelocityBandState};
use super::dual::Scalar;
use super::friction_gear::{DraftGearModel, FrictionGear, FrictionGearState};

/// A law's committed state as numbers, for FMU states and their serialization.
pub trait LawState: Copy + Default + PartialEq + std::fmt::Debug {
    /// The name of each value, in the order of `to_values` (units in the names).
    const VALUE_NAMES: &'static [&'static str];

    /// The state as `VALUE_NAMES.len()` numbers.
    fn to_values(&self) -> Vec<f64>;

    /// The state from `to_values`, given the right number of finite values; refused if it is
    /// no state the law commits.
    fn from_values(values: &[f64]) -> Result<Self, String>;

    /// Every value finite (without building the list: the step checks this every time).
    fn is_finite(&self) -> bool;
}

/// The law of a connection's draft gears, built on its series gear (curves, slack, split).
#[derive(Clone, Debug, PartialEq)]
pub enum DraftGearLaw {
    VelocityBand(VelocityBand),
    Friction(FrictionGear),
}

/// The committed state of a connection's draft-gear law: the variant of its law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DraftGearState {
    VelocityBand(VelocityBandState),
    Friction(FrictionGearState),
}

impl Default for DraftGearState {
    /// The default law's unloaded state (a connection's own is `DraftGearLaw::initial_state`).
    fn default() -> Self {
        DraftGearLaw::initial_state_of(DraftGearModel::default())
    }
}

/// A state of another law than the connection's: a caller's error (the FMU refuses such a
/// serialized state before it reaches the law).
#[cold]
#[inline(never)]
fn foreign_state(law: DraftGearModel, state: &DraftGearState) -> ! {
    panic!("the {} draft-gear law was given a state of the {} law", law.name(), state.law_name())
}

impl DraftGearLaw {
    /// The law `model` on the connection's series gear; `stick_stiffness_n_per_m` are the
    /// sides' Friction stick stiffnesses k_t (None: a Rigid side), checked by that law.
    pub fn new(
        model: DraftGearModel,
        series: &SeriesGear,
        stick_stiffness_n_per_m: [Option<f64>; 2],
    ) -> Result<DraftGearLaw, String> {
        Ok(match model {
            DraftGearModel::VelocityBand => DraftGearLaw::VelocityBand(VelocityBand),
            DraftGearModel::Friction => DraftGearLaw::Friction(FrictionGear::new(series, stick_stiffness_n_per_m)?),
        })
    }

    pub fn model(&self) -> DraftGearModel {
        match self {
            DraftGearLaw::VelocityBand(_) => DraftGearModel::VelocityBand,
            DraftGearLaw::Friction(_) => DraftGearModel::Friction,
        }
    }

    /// The state at initialization: unloaded (for Friction (0, 0, 0), docs/model.md §2.2).
    pub fn initial_state(&self) -> DraftGearState {
        DraftGearLaw::initial_state_of(self.model())
    }

    fn initial_state_of(model: DraftGearModel) -> DraftGearState {
        match model {
            DraftGearModel::VelocityBand => DraftGearState::VelocityBand(VelocityBandState),
            DraftGearModel::Friction => DraftGearState::Friction(FrictionGearState::default()),
        }
    }

    /// Whether `state` is a state of this law.
    pub fn accepts(&self, state: &DraftGearState) -> bool {
        state.model() == self.model()
    }

    /// Whether the law's state follows a step's path and the law computes the energy it
    /// dissipates itself, exactly, in `advance` and `commit` (Friction, §2.2); if not, a step
    /// integrates the law's dissipated power over time (VelocityBand, §2.1).
    #[inline]
    pub fn follows_path(&self) -> bool {
        match self {
            DraftGearLaw::VelocityBand(_) => false,
            DraftGearLaw::Friction(_) => true,
        }
    }

    /// F at compression x and rate v from the committed state (on `f64`, or on dual numbers
    /// for its derivative along a direction of (x, v)).
    #[inline(always)]
    pub fn response<S: Scalar>(&self, series: &SeriesGear, state: &DraftGearState, x: S, v: S) -> GearResponse<S> {
        match (self, state) {
            (DraftGearLaw::VelocityBand(law), DraftGearState::VelocityBand(_)) => law.response(series, x, v),
            (DraftGearLaw::Friction(law), DraftGearState::Friction(state)) => law.response(series, state, x, v),
            _ => foreign_state(self.model(), state),
        }
    }

    /// Moves the state to compression x along a monotone path from the committed one and adds
    /// the energy dissipated on the way to `dissipated_energy_j` (a law that does not
    /// `follows_path` neither moves nor adds).
    #[inline]
    pub fn advance(&self, series: &SeriesGear, state: &mut DraftGearState, x: f64, dissipated_energy_j: &mut f64) {
        match (self, state) {
            (DraftGearLaw::VelocityBand(_), DraftGearState::VelocityBand(_)) => {}
            (DraftGearLaw::Friction(law), DraftGearState::Friction(state)) => {
                *dissipated_energy_j += law.advance(series, state, x);
            }
            (_, state) => foreign_state(self.model(), state),
        }
    }

    /// `advance` to the compression x at which `response` was evaluated from this state (the
    /// response the outputs were read from), without evaluating the law again.
    #[inline]
    pub fn commit(
        &self,
        series: &SeriesGear,
        state: &mut DraftGearState,
        x: f64,
        response: &GearResponse,
        dissipated_energy_j: &mut f64,
    ) {
        match (self, state) {
            (DraftGearLaw::VelocityBand(_), DraftGearState::VelocityBand(_)) => {}
            (DraftGearLaw::Friction(law), DraftGearState::Friction(state)) => {
                *dissipated_energy_j += law.commit(series, state, x, response);
            }
            (_, state) => foreign_state(self.model(), state),
        }
    }
}

impl DraftGearState {
    pub fn model(&self) -> DraftGearModel {
        match self {
            DraftGearState::VelocityBand(_) => DraftGearModel::VelocityBand,
            DraftGearState::Friction(_) => DraftGearModel::Friction,
        }
    }

    /// The name of the law this is a state of (the tag of the state when serialized).
    pub fn law_name(&self) -> &'static str {
        self.model().name()
    }

    /// The names of the state's values, in the order of `to_values`.
    pub fn value_names(&self) -> &'static [&'static str] {
        match self {
            DraftGearState::VelocityBand(_) => VelocityBandState::VALUE_NAMES,
            DraftGearState::Friction(_) => FrictionGearState::VALUE_NAMES,
        }
    }

    pub fn to_values(&self) -> Vec<f64> {
        match self {
            DraftGearState::VelocityBand(state) => state.to_values(),
            DraftGearState::Friction(state) => state.to_values(),
        }
    }

    /// The state of the law named `law` from its `to_values`, checked.
    pub fn from_values(law: &str, values: &[f64]) -> Result<DraftGearState, String> {
        match DraftGearModel::from_name(law) {
            Some(DraftGearModel::VelocityBand) => Ok(DraftGearState::VelocityBand(checked(law, values)?)),
            Some(DraftGearModel::Friction) => Ok(DraftGearState::Friction(checked(law, values)?)),
            None => Err(format!("a draft-gear state of an unknown law `{law}`")),
        }
    }

    #[inline]
    pub fn is_finite(&self) -> bool {
        match self {
            DraftGearState::VelocityBand(state) => state.is_finite(),
            DraftGearState::Friction(state) => state.is_finite(),
        }
    }
}

/// A law's state from its values: their number and finiteness checked here, the rest by the law.
fn checked<T: LawState>(law: &str, values: &[f64]) -> Result<T, String> {
    let names = T::VALUE_NAMES;
    if values.len() != names.len() {
        return Err(format!("a {law} draft-gear state has {} values, got {}", names.len(), values.len()));
    }
    if let Some(k) = values.iter().position(|v| !v.is_finite()) {
        return Err(format!("{law} draft-gear state value {} is not finite ({})", names[k], values[k]));
    }
    T::from_values(values).map_err(|e| format!("{law} draft-gear state: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_law_is_built_from_its_choice_and_starts_in_its_own_state() {
        let series = SeriesGear::new(0.01, None, None, 1e8);
        for model in DraftGearModel::ALL {
            let law = DraftGearLaw::new(model, &series, [None, None]).unwrap();
            assert_eq!(law.model(), model);
            assert!(law.accepts(&law.initial_state()));
            assert_eq!(law.initial_state().law_name(), model.name());
        }
    }

    #[test]
    fn every_law_state_round_trips_through_its_values() {
        let friction = FrictionGearState { force_n: 3e5, travel_m: 0.02, sign: -1.0 };
        for state in [DraftGearState::VelocityBand(VelocityBandState), DraftGearState::Friction(friction)] {
            let values = state.to_values();
            assert_eq!(values.len(), state.value_names().len());
            assert_eq!(DraftGearState::from_values(state.law_name(), &values), Ok(state));
            assert!(state.is_finite());
        }
        assert_eq!(DraftGearState::default(), DraftGearState::VelocityBand(VelocityBandState));
    }

    #[test]
    fn a_state_of_another_law_or_not_committed_is_refused() {
        let err = DraftGearState::from_values("Hydraulic", &[]).unwrap_err();
        assert!(err.contains("unknown law `Hydraulic`"), "{err}");
        let err = DraftGearState::from_values("Friction", &[]).unwrap_err();
        assert!(err.contains("a Friction draft-gear state has 3 values, got 0"), "{err}");
        let err = DraftGearState::from_values("VelocityBand", &[1.0]).unwrap_err();
        assert!(err.contains("has 0 values, got 1"), "{err}");
        let err = DraftGearState::from_values("Friction", &[1.0, f64::NAN, 1.0]).unwrap_err();
        assert!(err.contains("travel_m is not finite"), "{err}");
        let err = DraftGearState::from_values("Friction", &[1.0, 0.01, 0.5]).unwrap_err();
        assert!(err.contains("Friction draft-gear state") && err.contains("committed"), "{err}");
    }

    #[test]
    #[should_panic(expected = "the Friction draft-gear law was given a state of the VelocityBand law")]
    fn a_law_given_a_foreign_state_panics_with_a_clear_message() {
        let series = SeriesGear::new(0.01, None, None, 1e8);
        let law = DraftGearLaw::new(DraftGearModel::Friction, &series, [None, None]).unwrap();
        assert!(!law.accepts(&DraftGearState::default()));
        law.response(&series, &DraftGearState::default(), 0.1, 0.0);
    }
}
