//! The coupler model behind the FMU's variables: inputs become body states, parameters a
//! `Connection`, outputs are read off its `Loads`, and a step advances its state
//! (`physics::step`). What each variable binds to is generated from variables.toml
//! (`bindings`); this file holds what the kinds of binding mean, and the choices.
#![deny(unsafe_code)]

use crate::choices::SystemKind;
use crate::physics::draft_gear_law::DraftGearState;
use crate::physics::step::{self, bodies, Inputs, STATE_VALUES};
use crate::physics::{
    AnglingMechanism, Connection, ConnectionParams, ConnectionState, DraftGearModel, FrictionModel, GeometryError,
    Kinematics, Loads, Preset, ShoulderModel,
};
use crate::runtime::uri::resource_path;
use crate::runtime::{Error, Fmi3Variable, Model, Outcome, Phase, Reader, Writer};
use crate::variables::{Causality, Integer, Real, Str, VarInfo, GUID, INTEGER_ITEMS};
use std::path::{Path, PathBuf};

pub mod bindings {
    //! What each Real variable binds to, generated from modelDescription/variables.toml.
    use crate::physics::{ConnectionParams, ConnectionState, Loads, Preset, Scalar};
    use crate::variables::Real;

    /// A Real variable's meaning in the model.
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    pub enum RealBinding {
        /// Input k (side a's body state, then b's).
        Input(usize),
        /// Output k of `loads_output`.
        Loads(usize),
        /// Output k of `state_output` (a committed state, not a function of the inputs).
        State(usize),
        /// Parameter p, a field of `ConnectionParams` (`apply_parameters`).
        Parameter(usize),
        /// Parameter p overrides system field `field` of `side` when >= 0.
        Override { side: usize, field: usize, parameter: usize },
        /// Parameter p always sets system field `field` of `side`.
        System { side: usize, field: usize, parameter: usize },
        /// The value in effect of system field `field` of `side` (calculatedParameter).
        Effective { side: usize, field: usize },
    }

    include!(concat!(env!("OUT_DIR"), "/bindings.rs"));
}

use bindings::{
    apply_parameters, loads_output, loads_outputs_finite, state_output, state_output_rate, system_field, RealBinding,
    INPUTS, N_INPUTS, N_LOADS_OUTPUTS, N_PARAMETERS, N_SYSTEM_FIELDS, PARAMETERS, REAL_BINDINGS,
};

/// The choices of one side (their meaning is code, not a binding).
const SYSTEM: [Integer; 2] = [Integer::ASystem, Integer::BSystem];
const SHOULDER_MODEL: [Integer; 2] = [Integer::AShoulderModel, Integer::BShoulderModel];
const FRICTION_MODEL: [Integer; 2] = [Integer::AFrictionModel, Integer::BFrictionModel];
const SYSTEM_FILE: [Str; 2] = [Str::ASystemFile, Str::BSystemFile];

/// The item of a choice set through `check_choice` (so always one of its codes).
fn chosen<T>(code: i32, from_code: fn(i32) -> Option<T>) -> T {
    from_code(code).expect("a code checked by check_choice")
}

#[inline]
fn real(vr: u32) -> Result<Real, Error> {
    Real::from_vr(vr).ok_or_else(|| Error::Refused(format!("unknown Real value reference {vr}")))
}

fn geometry(e: GeometryError) -> Error {
    match e {
        GeometryError::Overflow => Error::NotFinite(e.to_string()),
        _ => Error::ImpossibleGeometry(e.to_string()),
    }
}

/// Every output read from `loads` finite: finite inputs far beyond any vehicle's motions
/// (1e300 m/s) can overflow, and a non-finite number is never returned as a result.
fn finite_outputs(loads: &Loads, what: &str) -> Result<(), Error> {
    if loads_outputs_finite(loads) {
        return Ok(());
    }
    match (0..N_LOADS_OUTPUTS).find(|&k| !loads_output(k, loads).is_finite()) {
        None => Ok(()),
        Some(k) => {
            let var = Real::ALL.iter().find(|v| REAL_BINDINGS[**v as usize] == RealBinding::Loads(k));
            Err(Error::NotFinite(format!(
                "{what}`{}` would be {} for these inputs (far beyond any vehicle's motions?)",
                var.map_or("an output", |v| v.info().name),
                loads_output(k, loads)
            )))
        }
    }
}

/// Everything an instance's model holds. Clone = an FMU state.
///
/// In declaration order (`repr(C)`): first what every step reads or writes (the inputs, the
/// loads, the state, the flags, the connection), adjacent, then what only set-up reads: a
/// master stepping many instances finds them in no cache, and each cache line a step touches
/// costs a trip to memory (docs/benchmarks.md, "cache lines per connection-step").
#[derive(Clone, Debug)]
#[repr(C)]
pub struct Coupler {
    inputs: Inputs,
    /// The loads for the inputs now set if `loads_current` (kept in place: a step reads
    /// them, and a master stepping many instances would pay for each copy).
    loads: Loads,
    /// False: inputs or state changed since `loads` was computed.
    loads_current: bool,
    state: ConnectionState,
    /// Some input rate is not zero (the step extrapolates).
    moving: bool,
    /// Friction states are referenced to the angles at the end of initialization, or at the
    /// first step if the inputs at its end were impossible (then still provisional).
    initialized: bool,
    /// Built when initialization starts; rebuilt if a parameter changes during it.
    connection: Option<Connection>,
    /// First time derivatives of the inputs, as the master set them (a zero stored as +0, so
    /// that all are +0 whenever `moving` is false).
    input_rates: Inputs,
    /// The built-in presets as read from resources/presets at instantiation, in the order
    /// of `SystemKind::ALL`.
    presets: Vec<Preset>,
    /// The settable Real parameters, by parameter index.
    parameters: [f64; N_PARAMETERS],
    /// The values in effect of the system fields of each side (set by `build`).
    effective: [[f64; N_SYSTEM_FIELDS]; 2],
    integers: [i32; Integer::COUNT],
    strings: [String; Str::COUNT],
    /// User system files as read (path, text): an FMU state carries them, so a restored or
    /// deserialized state does not depend on the file still being there.
    system_files: [Option<(String, String)>; 2],
}

/// The range check of a settable Real parameter (an override's negative values mean "the
/// preset's value").
fn check_parameter(var: Real, value: f64) -> Result<(), Error> {
    let info = var.info();
    if !value.is_finite() {
        return Err(Error::Refused(format!("`{}` = {value} refused: parameters must be finite", info.name)));
    }
    let sentinel = matches!(REAL_BINDINGS[var as usize], RealBinding::Override { .. }) && value < 0.0;
    match info.range {
        Some(range) if !sentinel && !range.contains(value) => {
            Err(Error::Refused(format!("`{}` = {value} is outside {range}", info.name)))
        }
        _ => Ok(()),
    }
}

fn check_choice(var: Integer, value: i32) -> Result<(), Error> {
    let items = INTEGER_ITEMS[var as usize];
    if value < 1 || value as usize > items.len() {
        let list: Vec<String> = items.iter().enumerate().map(|(i, n)| format!("{} = {n}", i + 1)).collect();
        return Err(Error::Refused(format!(
            "`{}` = {value} is not a {}: {}",
            var.info().name,
            var.info().declared_type,
            list.join(", ")
        )));
    }
    Ok(())
}

fn check_settable(name: &str, causality: Causality, phase: Phase) -> Result<(), Error> {
    match (causality, phase) {
        (Causality::Output, _) => Err(Error::Refused(format!("`{name}` is an output and cannot be set"))),
        (Causality::CalculatedParameter, _) => Err(Error::Refused(format!(
            "`{name}` is a calculated parameter (the value in effect) and cannot be set; set its override"
        ))),
        (Causality::Parameter, Phase::Stepping) => {
            Err(Error::Refused(format!("`{name}` is a fixed parameter and cannot be set after initialization")))
        }
        _ => Ok(()),
    }
}

impl Coupler {
    /// The text of a user system file, read once per path.
    fn system_file_text(&mut self, side: usize, file: &str) -> Result<String, String> {
        if let Some((path, text)) = &self.system_files[side] {
            if path == file {
                return Ok(text.clone());
            }
        }
        let path = match file.strip_prefix("file:") {
            Some(_) => resource_path(file)?,
            None => PathBuf::from(file),
        };
        let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
        self.system_files[side] = Some((file.to_string(), text.clone()));
        Ok(text)
    }

    /// One side's system: preset or user file, the chosen laws, the parameters bound to it;
    /// records the values in effect.
    fn side_system(&mut self, side: usize) -> Result<Preset, Error> {
        let file_var = SYSTEM_FILE[side];
        let file = self.strings[file_var as usize].clone();
        let mut preset = if file.is_empty() {
            let kind = chosen(self.integers[SYSTEM[side] as usize], SystemKind::from_code);
            self.presets[SystemKind::ALL.iter().position(|&k| k == kind).expect("every kind")].clone()
        } else {
            let name = file_var.info().name;
            let text = self.system_file_text(side, &file).map_err(|e| Error::Configuration(format!("{name}: {e}")))?;
            Preset::from_json(&file, &text).map_err(|e| Error::Configuration(format!("{name}: {e}")))?
        };
        if let AnglingMechanism::AligningShoulder { model, .. } = &mut preset.angling {
            *model = chosen(self.integers[SHOULDER_MODEL[side] as usize], ShoulderModel::from_code);
        }
        if let Some(pair) = &mut preset.friction {
            pair.model = chosen(self.integers[FRICTION_MODEL[side] as usize], FrictionModel::from_code);
        }
        for binding in REAL_BINDINGS {
            match binding {
                RealBinding::Override { side: s, field, parameter }
                    if s == side && self.parameters[parameter] >= 0.0 =>
                {
                    if let Some(x) = system_field(&mut preset, field) {
                        *x = self.parameters[parameter];
                    }
                }
                RealBinding::System { side: s, field, parameter } if s == side => {
                    if let Some(x) = system_field(&mut preset, field) {
                        *x = self.parameters[parameter];
                    }
                }
                _ => {}
            }
        }
        for field in 0..N_SYSTEM_FIELDS {
            self.effective[side][field] = system_field(&mut preset, field).map_or(0.0, |x| *x);
        }
        if let AnglingMechanism::AligningShoulder { free_angle_rad, max_angle_rad, .. } = preset.angling {
            if max_angle_rad <= free_angle_rad {
                let b = ["a", "b"][side];
                return Err(Error::Configuration(format!(
                    "{b}.maxAngle ({max_angle_rad} rad) must exceed {b}.freeAngle ({free_angle_rad} rad)"
                )));
            }
        }
        Ok(preset)
    }

    fn build(&mut self) -> Result<(), Error> {
        let a = self.side_system(0)?;
        let b = self.side_system(1)?;
        let mut params = ConnectionParams::new(a, b);
        params.draft_gear_model =
            chosen(self.integers[Integer::CouplerDraftGearModel as usize], DraftGearModel::from_code);
        params.kinematics = chosen(self.integers[Integer::CouplerKinematics as usize], Kinematics::from_code);
        apply_parameters(&self.parameters, &mut params);
        self.connection = Some(Connection::new(params).map_err(|e| Error::Configuration(e.0))?);
        self.loads_current = false;
        Ok(())
    }

    fn connection(&mut self) -> Result<&Connection, Error> {
        if self.connection.is_none() {
            self.build()?;
        }
        Ok(self.connection.as_ref().expect("built"))
    }

    /// Computes the loads for the inputs now set unless cached.
    fn refresh_loads(&mut self) -> Result<(), Error> {
        if self.loads_current {
            return Ok(());
        }
        let (a, b) = bodies(&self.inputs);
        self.connection()?;
        let connection = self.connection.as_ref().expect("built");
        if !self.initialized {
            // During initialization the friction pairs are released at the current angles.
            self.state = connection.initial_state(&a, &b).map_err(geometry)?;
        }
        connection.loads_into(&self.state, &a, &b, &mut self.loads).map_err(geometry)?;
        finite_outputs(&self.loads, "")?;
        self.loads_current = true;
        Ok(())
    }

    /// Until the state is committed (the end of initialization, or the first step) the inputs
    /// may not be set yet: impossible geometry then gives zero outputs and a warning naming
    /// the cause, never an error.
    fn before_initialization(&self, e: Error) -> Result<Outcome, Error> {
        match e {
            Error::ImpossibleGeometry(m) | Error::NotFinite(m) if !self.initialized => Ok(Outcome::Warning(format!(
                "{m}; the outputs are 0 until the inputs are set (they are provisional until the first step)"
            ))),
            e => Err(e),
        }
    }

    /// The derivatives of the loads along an input direction, the friction state held: the
    /// analytic tangent of the connection.
    fn tangent(&mut self, direction: &Inputs) -> Result<Loads, Error> {
        self.refresh_loads()?;
        let (a, b) = bodies(&self.inputs);
        let (da, db) = bodies(direction);
        let connection = self.connection.as_ref().expect("built by refresh_loads");
        let tangent = if self.initialized {
            connection.loads_derivative(&self.state, &a, &b, &da, &db)
        } else {
            // During initialization the stateful pairs (StickSlip, ElasticSlip) are released at
            // the current angles whatever the inputs: their force is identically zero, and so
            // is its derivative.
            let mut params = connection.params().clone();
            for side in params.sides.iter_mut() {
                if matches!(&side.system.friction, Some(f) if f.model != FrictionModel::AsPrinted) {
                    side.system.friction = None;
                }
            }
            let released = Connection::new(params).map_err(|e| Error::Configuration(e.0))?;
            released.loads_derivative(&self.state, &a, &b, &da, &db)
        };
        let tangent = tangent.map_err(geometry)?.1;
        finite_outputs(&tangent, "the derivative of ")?;
        Ok(tangent)
    }

    fn input_index(var: Real, what: &str) -> Result<usize, Error> {
        match REAL_BINDINGS[var as usize] {
            RealBinding::Input(k) => Ok(k),
            _ => Err(Error::Refused(format!("{what} `{}` is not an input", var.info().name))),
        }
    }

    fn parameters_changed(&mut self, phase: Phase) -> Result<(), Error> {
        self.loads_current = false;
        match phase {
            // Built (and checked) at initialization.
            Phase::Instantiated => {
                self.connection = None;
                Ok(())
            }
            Phase::Initialization => self.build(),
            Phase::Stepping => unreachable!("refused by check_settable"),
        }
    }

    /// Input k (variable `var`) set: the loads are dropped only if it changed.
    #[inline(always)]
    fn set_input(&mut self, var: Real, k: usize, value: f64) -> Result<(), Error> {
        if !value.is_finite() {
            return Err(Error::Refused(format!("`{}` = {value} refused: inputs must be finite", var.info().name)));
        }
        if self.inputs[k] != value {
            self.inputs[k] = value;
            self.loads_current = false;
        }
        Ok(())
    }

    #[inline]
    fn set_real(&mut self, var: Real, value: f64, phase: Phase) -> Result<(), Error> {
        let info = var.info();
        match REAL_BINDINGS[var as usize] {
            RealBinding::Input(k) => self.set_input(var, k, value),
            RealBinding::Parameter(p)
            | RealBinding::Override { parameter: p, .. }
            | RealBinding::System { parameter: p, .. } => {
                check_settable(info.name, info.causality, phase)?;
                check_parameter(var, value)?;
                let old = self.parameters[p];
                self.parameters[p] = value;
                self.parameters_changed(phase).map_err(|e| {
                    self.parameters[p] = old;
                    e
                })
            }
            RealBinding::Loads(_) | RealBinding::State(_) | RealBinding::Effective { .. } => {
                check_settable(info.name, info.causality, phase)
            }
        }
    }

    fn set_integer(&mut self, var: Integer, value: i32, phase: Phase) -> Result<(), Error> {
        let info = var.info();
        check_settable(info.name, info.causality, phase)?;
        check_choice(var, value)?;
        let old = self.integers[var as usize];
        self.integers[var as usize] = value;
        self.parameters_changed(phase).map_err(|e| {
            self.integers[var as usize] = old;
            e
        })
    }
}

impl Model for Coupler {
    const INSTANTIATION_TOKEN: &'static str = GUID;
    const FMI3_INSTANTIATION_TOKEN: &'static str = crate::fmi3::INSTANTIATION_TOKEN;
    /// 3: the draft-gear law's state tagged with its law.
    const STATE_FORMAT_VERSION: u32 = 3;

    /// Reads the presets from `resources/presets/<name>.json`.
    fn instantiate(resources: &Path) -> Result<Coupler, Error> {
        let presets = SystemKind::ALL
            .iter()
            .map(|kind| kind.name())
            .map(|name| Preset::from_file(&resources.join("presets").join(format!("{name}.json"))))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| Error::Configuration(format!("cannot load the presets from the FMU's resources: {e}")))?;
        let mut model = Coupler {
            presets,
            inputs: INPUTS.map(|v| v.info().start),
            input_rates: [0.0; N_INPUTS],
            moving: false,
            parameters: PARAMETERS.map(|v| v.info().start),
            effective: [[0.0; N_SYSTEM_FIELDS]; 2],
            integers: Integer::ALL.map(|v| v.info().start),
            strings: Str::ALL.map(|v| v.info().start.to_string()),
            connection: None,
            state: ConnectionState::default(),
            initialized: false,
            loads: Loads::zero(),
            loads_current: false,
            system_files: [None, None],
        };
        // The defaults must make a connection; the values in effect are known from the start.
        model.build().map_err(|e| e.context("default configuration"))?;
        model.connection = None;
        Ok(model)
    }

    fn real_variable(vr: u32) -> Option<&'static VarInfo<f64>> {
        Real::from_vr(vr).map(Real::info)
    }

    fn fmi3_variable(vr: u32) -> Option<Fmi3Variable> {
        crate::fmi3::lookup(vr).map(crate::fmi3::Variable::described)
    }

    /// One pass over the values: the loads are computed (once) when the first output that
    /// reads them comes, the connection built when the first value in effect does.
    fn get_reals(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<Outcome, Error> {
        let mut outcome = Outcome::Ok;
        let (mut loads_refreshed, mut built) = (false, false);
        for (&vr, slot) in vrs.iter().zip(values.iter_mut()) {
            *slot = match REAL_BINDINGS[real(vr)? as usize] {
                RealBinding::Input(k) => self.inputs[k],
                RealBinding::Loads(k) => {
                    if !loads_refreshed {
                        loads_refreshed = true;
                        if let Err(e) = self.refresh_loads() {
                            outcome = self.before_initialization(e)?;
                        }
                    }
                    // Not current: zero, before initialization.
                    if self.loads_current {
                        loads_output(k, &self.loads)
                    } else {
                        0.0
                    }
                }
                RealBinding::State(k) => state_output(k, &self.state),
                RealBinding::Parameter(p)
                | RealBinding::Override { parameter: p, .. }
                | RealBinding::System { parameter: p, .. } => self.parameters[p],
                RealBinding::Effective { side, field } => {
                    if !built {
                        built = true;
                        self.connection()?;
                    }
                    self.effective[side][field]
                }
            };
        }
        Ok(outcome)
    }

    fn set_reals(&mut self, vrs: &[u32], values: &[f64], phase: Phase) -> Result<(), Error> {
        for (&vr, &v) in vrs.iter().zip(values) {
            self.set_real(real(vr)?, v, phase)?;
        }
        Ok(())
    }

    /// In one pass: each input's rate is cleared where it is set, and whether any rate is left
    /// is found once at the end (what `set_input_derivatives` of a zero rate per input does).
    /// Held inputs (no rate set) leave the rates untouched: they are all +0 already.
    fn set_reals_held(&mut self, vrs: &[u32], values: &[f64], phase: Phase) -> Result<(), Error> {
        let moving = self.moving;
        let result = vrs.iter().zip(values).try_for_each(|(&vr, &v)| {
            let var = real(vr)?;
            match REAL_BINDINGS[var as usize] {
                RealBinding::Input(k) => {
                    self.set_input(var, k, v)?;
                    if moving {
                        self.input_rates[k] = 0.0;
                    }
                    Ok(())
                }
                _ => self.set_real(var, v, phase),
            }
        });
        if moving {
            self.moving = self.input_rates.iter().any(|&d| d != 0.0);
        }
        result
    }

    fn get_integers(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), Error> {
        for (&vr, slot) in vrs.iter().zip(values.iter_mut()) {
            let var =
                Integer::from_vr(vr).ok_or_else(|| Error::Refused(format!("unknown Integer value reference {vr}")))?;
            *slot = self.integers[var as usize];
        }
        Ok(())
    }

    fn set_integers(&mut self, vrs: &[u32], values: &[i32], phase: Phase) -> Result<(), Error> {
        for (&vr, &v) in vrs.iter().zip(values) {
            let var =
                Integer::from_vr(vr).ok_or_else(|| Error::Refused(format!("unknown Integer value reference {vr}")))?;
            self.set_integer(var, v, phase)?;
        }
        Ok(())
    }

    fn get_string(&mut self, vr: u32) -> Result<&str, Error> {
        let var = Str::from_vr(vr).ok_or_else(|| Error::Refused(format!("unknown String value reference {vr}")))?;
        Ok(&self.strings[var as usize])
    }

    fn set_string(&mut self, vr: u32, value: &str, phase: Phase) -> Result<(), Error> {
        let var = Str::from_vr(vr).ok_or_else(|| Error::Refused(format!("unknown String value reference {vr}")))?;
        let info = var.info();
        check_settable(info.name, info.causality, phase)?;
        let old = std::mem::replace(&mut self.strings[var as usize], value.to_string());
        self.parameters_changed(phase).map_err(|e| {
            self.strings[var as usize] = old;
            e
        })
    }

    fn enter_initialization(&mut self) -> Result<(), Error> {
        self.build()
    }

    /// Parameters and files are judged here; the inputs are not: a master may still update
    /// them before the first step (upstream FMUs that report only after their own
    /// initialization). Impossible inputs leave the state uncommitted until the first step.
    fn exit_initialization(&mut self) -> Result<Outcome, Error> {
        let (a, b) = bodies(&self.inputs);
        self.loads_current = false;
        match self.connection()?.initial_state(&a, &b) {
            Ok(state) => {
                self.state = state;
                self.initialized = true;
                Ok(Outcome::Ok)
            }
            Err(e) => Ok(Outcome::Warning(format!(
                "{}; the inputs are taken as provisional: nothing is committed, the first step judges the inputs it then has",
                geometry(e).message()
            ))),
        }
    }

    fn step(&mut self, h: f64) -> Result<(), Error> {
        #[cfg(feature = "fault-injection")]
        fault_injection::panic_if_armed();
        self.refresh_loads()?;
        let (connection, loads) = (self.connection.as_ref().expect("built"), &self.loads);
        let rates = if self.moving { Some(&self.input_rates) } else { None };
        if step::step(connection, &mut self.state, loads, &mut self.inputs, rates, h).map_err(geometry)? {
            self.loads_current = false;
        }
        // A state left provisional by the end of initialization is committed by this step.
        self.initialized = true;
        Ok(())
    }

    fn directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        values: &mut [f64],
    ) -> Result<Outcome, Error> {
        let mut direction = [0.0; N_INPUTS];
        for (&vr, &dv) in knowns.iter().zip(seed) {
            let var = real(vr)?;
            let k = Self::input_index(var, "known")?;
            if !dv.is_finite() {
                return Err(Error::Refused(format!("seed for `{}` is not finite", var.info().name)));
            }
            direction[k] += dv;
        }
        let (tangent, outcome) = match self.tangent(&direction) {
            Ok(t) => (t, Outcome::Ok),
            Err(e) => (Loads::zero(), self.before_initialization(e)?),
        };
        for (&vr, slot) in unknowns.iter().zip(values.iter_mut()) {
            let var = real(vr)?;
            *slot = match REAL_BINDINGS[var as usize] {
                RealBinding::Loads(k) => loads_output(k, &tangent),
                // A state: no direct dependence on the inputs.
                RealBinding::State(_) => 0.0,
                _ => return Err(Error::Refused(format!("unknown `{}` is not an output", var.info().name))),
            };
        }
        Ok(outcome)
    }

    fn set_input_derivatives(&mut self, vrs: &[u32], orders: &[i32], values: &[f64]) -> Result<(), Error> {
        for ((&vr, &order), &value) in vrs.iter().zip(orders).zip(values) {
            let var = real(vr)?;
            let name = var.info().name;
            let k = Self::input_index(var, "")?;
            if order != 1 {
                return Err(Error::Refused(format!(
                    "`{name}`: derivative order {order} refused; this FMU interpolates with order 1"
                )));
            }
            if !value.is_finite() {
                return Err(Error::Refused(format!("`{name}`: derivative {value} refused: must be finite")));
            }
            // + 0.0: a rate of -0 is stored as +0 (held inputs' rates are +0, `input_rates`).
            self.input_rates[k] = value + 0.0;
            // Zero rates everywhere: the step holds the inputs instead of extrapolating.
            self.moving = value != 0.0 || (self.moving && self.input_rates.iter().any(|&d| d != 0.0));
        }
        Ok(())
    }

    fn get_input_derivatives(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), Error> {
        for (&vr, slot) in vrs.iter().zip(values.iter_mut()) {
            *slot = self.input_rates[Self::input_index(real(vr)?, "")?];
        }
        Ok(())
    }

    fn output_derivatives(&mut self, vrs: &[u32], orders: &[i32], values: &mut [f64]) -> Result<(), Error> {
        let rates = self.input_rates;
        let mut tangent = None;
        for ((&vr, &order), slot) in vrs.iter().zip(orders).zip(values.iter_mut()) {
            let var = real(vr)?;
            let name = var.info().name;
            if order != 1 {
                return Err(Error::Refused(format!(
                    "`{name}`: derivative order {order} refused (maxOutputDerivativeOrder = 1)"
                )));
            }
            *slot = match REAL_BINDINGS[var as usize] {
                RealBinding::State(k) => {
                    self.refresh_loads()?;
                    state_output_rate(k, &self.loads)
                }
                RealBinding::Loads(k) => {
                    if tangent.is_none() {
                        tangent = Some(self.tangent(&rates)?);
                    }
                    loads_output(k, tangent.as_ref().expect("computed"))
                }
                _ => return Err(Error::Refused(format!("`{name}` is not an output"))),
            };
        }
        Ok(())
    }

    /// Everything a restored instance needs (the connection itself is rebuilt from the
    /// parameters, the built-in presets come from the FMU's resources).
    fn encode(&self, w: &mut Writer) {
        w.u32(N_INPUTS as u32);
        self.inputs.iter().chain(&self.input_rates).for_each(|&v| w.f64(v));
        w.u32(N_PARAMETERS as u32);
        self.parameters.iter().for_each(|&v| w.f64(v));
        w.u32(Integer::COUNT as u32);
        self.integers.iter().for_each(|&i| w.i32(i));
        w.u32(Str::COUNT as u32);
        self.strings.iter().for_each(|s| w.str(s));
        for file in &self.system_files {
            w.bool(file.is_some());
            if let Some((path, text)) = file {
                w.str(path);
                w.str(text);
            }
        }
        w.u32(STATE_VALUES as u32);
        self.state.to_values().iter().for_each(|&v| w.f64(v));
        // The draft-gear law's state, tagged with the law's name (its values depend on the law).
        let gear = &self.state.gear;
        w.str(gear.law_name());
        let gear_values = gear.to_values();
        w.u32(gear_values.len() as u32);
        gear_values.iter().for_each(|&v| w.f64(v));
        w.bool(self.initialized);
        w.bool(self.connection.is_some());
    }

    fn decode(&self, r: &mut Reader) -> Result<Coupler, Error> {
        let bad = |e: String| Error::Refused(format!("serialized FMU state: {e}"));
        let count = |r: &mut Reader, n: usize, what: &str| -> Result<(), Error> {
            let got = r.u32().map_err(bad)? as usize;
            if got == n {
                Ok(())
            } else {
                Err(bad(format!("holds {got} {what}, this FMU has {n}")))
            }
        };
        let mut m = self.clone();
        count(r, N_INPUTS, "inputs")?;
        for (k, v) in m.inputs.iter_mut().chain(m.input_rates.iter_mut()).enumerate() {
            *v = r.finite(INPUTS[k % N_INPUTS].info().name).map_err(bad)?;
        }
        // A rate of -0 as +0, as `set_input_derivatives` stores it.
        m.input_rates.iter_mut().for_each(|d| *d += 0.0);
        count(r, N_PARAMETERS, "Real parameters")?;
        for (k, v) in m.parameters.iter_mut().enumerate() {
            *v = r.f64().map_err(bad)?;
            check_parameter(PARAMETERS[k], *v).map_err(|e| e.context("serialized FMU state"))?;
        }
        count(r, Integer::COUNT, "Integer variables")?;
        for (k, v) in m.integers.iter_mut().enumerate() {
            *v = r.i32().map_err(bad)?;
            check_choice(Integer::ALL[k], *v).map_err(|e| e.context("serialized FMU state"))?;
        }
        count(r, Str::COUNT, "String variables")?;
        for s in m.strings.iter_mut() {
            *s = r.str().map_err(bad)?;
        }
        for file in m.system_files.iter_mut() {
            *file = if r.bool().map_err(bad)? { Some((r.str().map_err(bad)?, r.str().map_err(bad)?)) } else { None };
        }
        count(r, STATE_VALUES, "connection state values")?;
        let mut values = [0.0; STATE_VALUES];
        for v in values.iter_mut() {
            *v = r.f64().map_err(bad)?;
        }
        let law = r.str().map_err(bad)?;
        let n = r.u32().map_err(bad)?;
        // Read one by one: a count beyond the bytes left is "truncated", not a large allocation.
        let gear_values = (0..n).map(|_| r.f64()).collect::<Result<Vec<f64>, String>>().map_err(bad)?;
        let gear = DraftGearState::from_values(&law, &gear_values).map_err(bad)?;
        m.state = ConnectionState::from_values(&values, gear).map_err(bad)?;
        m.moving = m.input_rates.iter().any(|&d| d != 0.0);
        m.initialized = r.bool().map_err(bad)?;
        let built = r.bool().map_err(bad)?;
        m.loads_current = false;
        m.connection = None;
        if built {
            m.build()?;
        }
        // Initialized, the state is the connection's law's (before, initialization resets it).
        if m.initialized {
            let connection = m.connection.as_ref().ok_or_else(|| bad("initialized without a connection".into()))?;
            if !connection.law().accepts(&m.state.gear) {
                return Err(bad(format!(
                    "holds a {} draft-gear state, the connection's law is {}",
                    m.state.gear.law_name(),
                    connection.law().model().name()
                )));
            }
        }
        Ok(m)
    }
}

/// Test builds only: a panic forced inside model code, to prove none crosses the C boundary.
#[cfg(feature = "fault-injection")]
pub mod fault_injection {
    use std::cell::Cell;

    thread_local!(static ARMED: Cell<bool> = const { Cell::new(false) });

    /// The next model step on this thread panics.
    pub fn arm() {
        ARMED.with(|a| a.set(true));
    }

    pub(super) fn panic_if_armed() {
        if ARMED.with(|a| a.replace(false)) {
            panic!("fault injection: forced panic in model code");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::kinematics::BODY_INPUTS;
    use crate::physics::BodyState;

    #[test]
    fn inputs_are_bound_in_body_state_order() {
        let names: Vec<&str> = INPUTS.iter().map(|v| v.info().name).collect();
        assert_eq!(&names[..3], ["a.x", "a.y", "a.z"]);
        assert_eq!(names[BODY_INPUTS], "b.x");
        assert_eq!(names[2 * BODY_INPUTS - 1], "b.wz");
        let u: [f64; BODY_INPUTS] = std::array::from_fn(|k| k as f64);
        assert_eq!(BodyState::from_array(&u).to_array(), u);
    }

    /// A serialized state round-trips; one whose draft-gear state is of another law than the
    /// connection's is refused by name (the law would otherwise be given a foreign state).
    #[test]
    fn a_serialized_state_of_another_draft_gear_law_is_refused() {
        use crate::physics::FrictionGearState;
        use crate::runtime::snapshot::{open, seal};
        let resources = Path::new(env!("CARGO_MANIFEST_DIR")).join("resources");
        let mut model = Coupler::instantiate(&resources).unwrap();
        model.enter_initialization().unwrap();
        model.exit_initialization().unwrap();
        let decode = |m: &Coupler| {
            let mut w = Writer::default();
            m.encode(&mut w);
            let sealed = seal(w, GUID, Coupler::STATE_FORMAT_VERSION);
            model.decode(&mut open(&sealed, GUID, Coupler::STATE_FORMAT_VERSION).unwrap())
        };
        assert_eq!(decode(&model).unwrap().state, model.state);
        let mut foreign = model.clone();
        foreign.state.gear = DraftGearState::Friction(FrictionGearState::default());
        let err = format!("{:?}", decode(&foreign).unwrap_err());
        assert!(err.contains("holds a Friction draft-gear state, the connection's law is VelocityBand"), "{err}");
    }

    /// `set_reals_held` in one pass does what fmi2SetReal did value by value (set, then a zero
    /// rate for an input), errors included: the values before a refused one stay set.
    #[test]
    fn set_reals_held_equals_setting_value_by_value() {
        for var in Real::ALL {
            let bound = matches!(REAL_BINDINGS[var as usize], RealBinding::Input(_));
            assert_eq!(bound, var.info().causality == Causality::Input, "{}", var.info().name);
        }
        let resources = Path::new(env!("CARGO_MANIFEST_DIR")).join("resources");
        let mut start = Coupler::instantiate(&resources).unwrap();
        start.enter_initialization().unwrap();
        start.exit_initialization().unwrap();
        let vr = |name: &str| Real::ALL.iter().find(|v| v.info().name == name).unwrap().info().vr;
        let (ax, avx, bx, byaw, force) = (vr("a.x"), vr("a.vx"), vr("b.x"), vr("b.yaw"), vr("a.Fx"));
        let by_value = |m: &mut Coupler, vrs: &[u32], values: &[f64]| -> Result<(), Error> {
            for (&r, &v) in vrs.iter().zip(values) {
                m.set_reals(&[r], &[v], Phase::Stepping)?;
                if Coupler::real_variable(r).map_or(false, |i| i.causality == Causality::Input) {
                    m.set_input_derivatives(&[r], &[1], &[0.0])?;
                }
            }
            Ok(())
        };
        let cases: [(&[u32], &[f64]); 4] = [
            (&[ax, avx, bx], &[-0.5, 1.0, -18.0]),
            (&[byaw], &[0.01]),
            (&[ax, force, bx], &[-0.4, 1.0, -17.9]),
            (&[bx, ax], &[-17.9, f64::NAN]),
        ];
        for rates in [[0.0, 0.0, 0.0], [-0.0, 0.0, -0.0], [0.5, 0.0, 0.0], [0.5, -0.2, 0.1]] {
            for (vrs, values) in cases {
                let (mut one_pass, mut each) = (start.clone(), start.clone());
                for m in [&mut one_pass, &mut each] {
                    m.set_input_derivatives(&[ax, bx, byaw], &[1, 1, 1], &rates).unwrap();
                }
                let a = one_pass.set_reals_held(vrs, values, Phase::Stepping);
                let b = by_value(&mut each, vrs, values);
                assert_eq!(format!("{a:?}"), format!("{b:?}"));
                assert_eq!(one_pass.inputs.map(f64::to_bits), each.inputs.map(f64::to_bits));
                assert_eq!(one_pass.input_rates.map(f64::to_bits), each.input_rates.map(f64::to_bits));
                assert_eq!(one_pass.moving, each.moving);
                assert_eq!(one_pass.loads_current, each.loads_current);
            }
        }
    }

    /// Any one scalar of the loads infinite or NaN: refused, naming the first output that is
    /// not finite, if it is an output; finite loads pass however large.
    #[test]
    fn finite_outputs_finds_each_non_finite_output() {
        use std::cell::Cell;
        let huge = Loads::<f64>::zero().map(|_: f64| f64::MAX);
        assert!(finite_outputs(&huge, "").is_ok());
        let count = Cell::new(0);
        let _ = Loads::<f64>::zero().map(|x: f64| {
            count.set(count.get() + 1);
            x
        });
        let mut refused = 0;
        for j in 0..count.get() {
            for bad in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
                let n = Cell::new(0);
                let loads = huge.map(|x: f64| {
                    n.set(n.get() + 1);
                    if n.get() == j + 1 {
                        bad
                    } else {
                        x
                    }
                });
                match (0..N_LOADS_OUTPUTS).find(|&k| !loads_output(k, &loads).is_finite()) {
                    None => assert!(finite_outputs(&loads, "").is_ok(), "scalar {j}"),
                    Some(k) => {
                        let var = Real::ALL.iter().find(|v| REAL_BINDINGS[**v as usize] == RealBinding::Loads(k));
                        let err = format!("{:?}", finite_outputs(&loads, "").unwrap_err());
                        assert!(err.contains(var.unwrap().info().name), "{err}");
                        refused += 1;
                    }
                }
            }
        }
        assert_eq!(refused, 3 * N_LOADS_OUTPUTS, "each output refused once per bad value");
    }

    #[test]
    fn every_system_kind_is_a_builtin_preset() {
        let mut kinds = SystemKind::ALL.map(SystemKind::name);
        let mut builtins = crate::physics::presets::BUILTIN_NAMES;
        kinds.sort_unstable();
        builtins.sort_unstable();
        assert_eq!(kinds, builtins);
    }

    #[test]
    fn every_override_and_its_effective_value_name_the_same_field() {
        for var in Real::ALL {
            if let RealBinding::Override { side, field, .. } = REAL_BINDINGS[var as usize] {
                let name = var.info().name.replace(".override", "");
                let effective = Real::ALL.iter().find(|v| v.info().name == name).expect("its calculated parameter");
                assert_eq!(REAL_BINDINGS[*effective as usize], RealBinding::Effective { side, field }, "{name}");
            }
        }
    }
}
