//! The FMI 3.0 co-simulation layer: a second thin C skin over the same runtime and model as
//! the FMI 2.0 one (docs/model.md §6); with it and the runtime, the only places with `unsafe`.
//!
//! - `exports`: `export_fmi3!`, every function of fmi3Functions.h for a model (this crate's
//!   export of them compiled with the `fmi3` feature, so that each FMU binary exports exactly
//!   the symbols of its FMI version);
//! - `instance`: the FMI 3.0 state machine over the runtime, the FMI 3.0 logger, and the array
//!   handling the functions share;
//! - the generated description: modelDescription.xml and terminalsAndIcons.xml for FMI 3.0,
//!   and the value-reference layout (build/fmi3.rs).

pub mod exports;
pub mod instance;
pub mod types;

use crate::runtime::Fmi3Variable;
use crate::variables::{Causality, Integer, Real, Str};

include!(concat!(env!("OUT_DIR"), "/fmi3.rs"));

/// What an FMI 3.0 value reference designates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variable {
    Float64(Real),
    Enumeration(Integer),
    String(Str),
    /// `der(u)` of input u.
    InputDerivative(Real),
    /// The independent variable.
    Time,
}

/// The variable of an FMI 3.0 value reference (the layout of build/fmi3.rs).
pub fn lookup(vr: u32) -> Option<Variable> {
    match vr {
        TIME_VR => Some(Variable::Time),
        _ if vr >= TIME_VR => None,
        _ if vr >= INPUT_DERIVATIVE_OFFSET => Real::from_vr(vr - INPUT_DERIVATIVE_OFFSET)
            .filter(|v| v.info().causality == Causality::Input)
            .map(Variable::InputDerivative),
        _ if vr >= STRING_OFFSET => Str::from_vr(vr - STRING_OFFSET).map(Variable::String),
        _ if vr >= ENUMERATION_OFFSET => Integer::from_vr(vr - ENUMERATION_OFFSET).map(Variable::Enumeration),
        _ => Real::from_vr(vr).map(Variable::Float64),
    }
}

/// The FMI 3.0 value reference of a variable (the inverse of `lookup`).
pub fn value_reference(var: Variable) -> u32 {
    match var {
        Variable::Float64(v) => v.info().vr,
        Variable::Enumeration(v) => ENUMERATION_OFFSET + v.info().vr,
        Variable::String(v) => STRING_OFFSET + v.info().vr,
        Variable::InputDerivative(v) => INPUT_DERIVATIVE_OFFSET + v.info().vr,
        Variable::Time => TIME_VR,
    }
}

impl Variable {
    /// The variable with its description, as the model-independent FMI 3.0 skin sees it.
    pub fn described(self) -> Fmi3Variable {
        match self {
            Variable::Float64(v) => Fmi3Variable::Float64(v.info()),
            Variable::Enumeration(v) => Fmi3Variable::Enumeration(v.info()),
            Variable::String(v) => Fmi3Variable::String(v.info()),
            Variable::InputDerivative(v) => Fmi3Variable::InputDerivative(v.info()),
            Variable::Time => Fmi3Variable::Time,
        }
    }
}
