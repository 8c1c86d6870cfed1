//! One harness over both C skins: `Skin` is what the checks below need of an instance,
//! implemented by the FMI 2.0 wrapper (`Fmu`) and the FMI 3.0 wrapper (`Fmu3`). Each check is
//! written once; `skin_checks!(Fmu)` in tests/fmi_robustness.rs and `skin_checks!(Fmu3)` in
//! tests/fmi3.rs run it for each skin.

use super::{outputs, INPUTS};
use coupler_draft_gear::choices::{FrictionModel, Kinematics, SystemKind};
use coupler_draft_gear::physics::test_rng::Rng;
use coupler_draft_gear::variables::{Integer, Real};
use std::fmt::Debug;
use std::os::raw::c_void;
use std::ptr::null_mut;

/// An FMU state (fmi2FMUstate, fmi3FMUState: both `void*`).
pub type State = *mut c_void;

/// One logged message: status, category, text.
pub type Line<S> = (S, String, String);

/// A co-simulation instance of one skin with its log (each wrapper frees it on drop).
pub trait Skin: Sized {
    type Status: Copy + PartialEq + Debug;
    const OK: Self::Status;
    const ERROR: Self::Status;
    const FATAL: Self::Status;
    /// How the skin's function names begin: "fmi2", "fmi3".
    const PREFIX: &'static str;

    /// Instantiated with the model's token and resources (panics with the log if refused).
    fn new(name: &str) -> Self;
    /// Into Initialization Mode with the stop time, if any (FMI 2.0: fmi2SetupExperiment first).
    fn enter_initialization(&self, stop: Option<f64>) -> Self::Status;
    fn exit_initialization(&self) -> Self::Status;
    fn log(&self) -> Vec<Line<Self::Status>>;
    /// Panics on a line that speaks the other standard.
    fn assert_vocabulary(log: &[Line<Self::Status>]);
    /// fmi2SetReal, fmi3SetFloat64.
    fn set_reals(&self, vars: &[Real], values: &[f64]) -> Self::Status;
    /// fmi2GetReal, fmi3GetFloat64 (the buffer starts as NaN).
    fn get_reals(&self, vars: &[Real]) -> (Self::Status, Vec<f64>);
    /// fmi2SetInteger, fmi3SetInt64 (the enumerations).
    fn set_enum(&self, var: Integer, value: i64) -> Self::Status;
    fn get_enum(&self, var: Integer) -> (Self::Status, i64);
    /// The first derivative of an input over the coming steps (fmi2SetRealInputDerivatives of
    /// order 1, fmi3SetFloat64 of der(u)).
    fn set_input_derivative(&self, var: Real, value: f64) -> Self::Status;
    /// A step that must not end early (the FMI 3.0 wrapper checks the returned flags).
    fn do_step(&self, t: f64, h: f64) -> Self::Status;
    fn reset(&self) -> Self::Status;
    fn set_debug_logging(&self, on: bool, categories: &[&str]) -> Self::Status;
    fn get_state(&self, state: &mut State) -> Self::Status;
    fn set_state(&self, state: State) -> Self::Status;
    fn free_state(&self, state: &mut State) -> Self::Status;
    fn serialized_size(&self, state: State, size: &mut usize) -> Self::Status;
    fn serialize(&self, state: State, buf: &mut [u8]) -> Self::Status;
    fn deserialize(&self, bytes: &[u8], state: &mut State) -> Self::Status;

    /// Instantiated, set up, initialized: ready to step from t = 0.
    fn initialized(name: &str, setup: impl FnOnce(&Self)) -> Self {
        let fmu = Self::new(name);
        setup(&fmu);
        assert_eq!(fmu.enter_initialization(None), Self::OK, "{:?}", fmu.log());
        assert_eq!(fmu.exit_initialization(), Self::OK, "{:?}", fmu.log());
        fmu
    }

    fn last_message(&self) -> String {
        self.log().last().map(|l| l.2.clone()).unwrap_or_default()
    }

    fn get_real(&self, var: Real) -> f64 {
        let (status, v) = self.get_reals(&[var]);
        assert_eq!(status, Self::OK, "{:?}", self.log());
        v[0]
    }
}

/// Both bodies' inputs at t, in INPUTS order: b in buff and draft with yaw and sway.
pub fn motion(t: f64) -> Vec<f64> {
    let mut u = vec![0.0; 24];
    u[12] = -17.312 + 0.06 * (2.0 * t).sin();
    u[18] = 0.12 * (2.0 * t).cos();
    u[17] = 0.01 * t.sin();
    u[23] = 0.01 * t.cos();
    u[13] = 0.02 * (0.7 * t).sin();
    u[19] = 0.014 * (0.7 * t).cos();
    u
}

/// n 1-ms steps of `motion` from t0: the bits of every output (finite) before each step.
pub fn run<F: Skin>(fmu: &F, t0: f64, n: usize) -> Vec<u64> {
    let outs = outputs();
    let mut bits = Vec::new();
    for k in 0..n {
        let t = t0 + k as f64 * 1e-3;
        assert_eq!(fmu.set_reals(&INPUTS, &motion(t)), F::OK);
        let (status, y) = fmu.get_reals(&outs);
        assert_eq!(status, F::OK, "{:?}", fmu.log());
        assert!(y.iter().all(|v| v.is_finite()), "t = {t}: {y:?}");
        bits.extend(y.iter().map(|v| v.to_bits()));
        assert_eq!(fmu.do_step(t, 1e-3), F::OK, "{:?}", fmu.log());
    }
    bits
}

/// QKX100_13A on both sides.
pub fn qkx<F: Skin>(f: &F) {
    assert_eq!(f.set_enum(Integer::ASystem, SystemKind::QKX100_13A.code().into()), F::OK);
    assert_eq!(f.set_enum(Integer::BSystem, SystemKind::QKX100_13A.code().into()), F::OK);
}

/// The current state, serialized.
pub fn serialized<F: Skin>(fmu: &F) -> Vec<u8> {
    let mut s = null_mut();
    assert_eq!(fmu.get_state(&mut s), F::OK);
    let mut n = 0usize;
    assert_eq!(fmu.serialized_size(s, &mut n), F::OK);
    let mut buf = vec![0u8; n];
    assert_eq!(fmu.serialize(s, &mut buf), F::OK);
    assert_eq!(fmu.free_state(&mut s), F::OK);
    buf
}

/// Deserializes into a state of `fmu` and frees it again: the status.
fn try_load<F: Skin>(fmu: &F, bytes: &[u8]) -> F::Status {
    let mut s = null_mut();
    let status = fmu.deserialize(bytes, &mut s);
    if !s.is_null() {
        fmu.free_state(&mut s);
    }
    status
}

/// One function of a skin's C API called with valid arguments, and the states its standard
/// permits it in.
pub type Call<F, S> = (&'static str, fn(&F) -> <F as Skin>::Status, &'static [S]);

/// The call-order matrix of one standard (its states and function table stay with the skin's
/// tests): every call in every state, each reached afresh by `reach` (an instance named
/// "matrix"). A permitted call succeeds, or in `failed` (after the step that impossible
/// geometry failed) may fail for that geometry, never fatally; any other call is refused with
/// Error, naming itself and the standard's name of the state. Every line speaks the skin's
/// standard. Returns the number of cells checked.
pub fn check_call_order<F: Skin, S: Copy + PartialEq + Debug>(
    table: &[Call<F, S>],
    states: &[S],
    reach: fn(S) -> F,
    standard_name: fn(S) -> &'static str,
    failed: S,
) -> usize {
    let mut checked = 0;
    for (name, invoke, allowed) in table {
        for &state in states {
            let fmu = reach(state);
            let status = invoke(&fmu);
            if allowed.contains(&state) {
                // After the failed step the inputs are still the impossible geometry:
                // functions that need the loads refuse for that reason, not for the state.
                let geometry = state == failed && fmu.last_message().contains("impossible geometry");
                let expected = status == F::OK || (geometry && status != F::FATAL);
                assert!(expected, "{name} in {state:?}: {status:?} {:?}", fmu.log());
            } else {
                assert_eq!(status, F::ERROR, "{name} must be refused in {state:?}");
                let msg = fmu.last_message();
                let refusal = format!("{name} is not allowed in state {}", standard_name(state));
                assert!(msg.contains(&refusal), "{name} in {state:?}: {msg}");
                assert!(msg.starts_with("[matrix] "), "the instance name leads every line: {msg}");
            }
            F::assert_vocabulary(&fmu.log());
            checked += 1;
        }
    }
    checked
}

/// The shared checks as #[test] functions of the calling test file, on the given skin.
#[macro_export]
macro_rules! skin_checks {
    ($skin:ty) => {
        $crate::skin_checks!(
            $skin;
            get_set_state_reruns_bit_identically,
            get_set_and_serialized_state_carry_the_elastic_slip_state,
            serialized_state_continues_bit_identically_in_a_new_process,
            corrupt_truncated_and_mutated_buffers_are_refused,
            deserializer_survives_random_mutation,
            a_panic_in_model_code_becomes_fatal_and_the_host_survives,
            debug_logging_switches_call_logging_by_category,
            reset_returns_to_instantiated_with_the_start_values,
            input_derivatives_give_the_exact_energy_of_a_ramp_over_one_large_step,
            interleaved_instances_equal_sequential_runs,
            eight_instances_in_eight_threads,
        );
    };
    ($skin:ty; $($check:ident),* $(,)?) => {
        $(
            #[test]
            fn $check() {
                $crate::common::skin::$check::<$skin>();
            }
        )*
    };
}

pub fn get_set_state_reruns_bit_identically<F: Skin>() {
    let fmu = F::initialized("state", qkx);
    run(&fmu, 0.0, 700);
    let mut s = null_mut();
    assert_eq!(fmu.get_state(&mut s), F::OK);
    let first = run(&fmu, 0.7, 900);
    assert_eq!(fmu.set_state(s), F::OK);
    let again = run(&fmu, 0.7, 900);
    assert!(first == again, "the rerun differs");
    // Reusing the pointer overwrites the state in place; freeing clears it.
    assert_eq!(fmu.get_state(&mut s), F::OK);
    assert_eq!(fmu.free_state(&mut s), F::OK);
    assert!(s.is_null());
}

/// The paper's mechanism: ElasticSlip pairs (committed state z, theta_ref) and followers.
fn qkx_mechanism<F: Skin>(f: &F) {
    qkx(f);
    assert_eq!(f.set_enum(Integer::AFrictionModel, FrictionModel::ElasticSlip.code().into()), F::OK);
    assert_eq!(f.set_enum(Integer::BFrictionModel, FrictionModel::ElasticSlip.code().into()), F::OK);
    assert_eq!(f.set_enum(Integer::CouplerKinematics, Kinematics::Followers.code().into()), F::OK);
}

pub fn get_set_and_serialized_state_carry_the_elastic_slip_state<F: Skin>() {
    let fmu = F::initialized("elastic", qkx_mechanism);
    let before = run(&fmu, 0.0, 700);
    let outs = outputs();
    let friction = outs.iter().position(|&v| v == Real::BFrictionForce).unwrap();
    assert!(
        before.chunks(outs.len()).any(|row| f64::from_bits(row[friction]) != 0.0),
        "the friction pair never carried anything"
    );
    let mut s = null_mut();
    assert_eq!(fmu.get_state(&mut s), F::OK);
    let bytes = serialized(&fmu);
    let first = run(&fmu, 0.7, 900);
    assert_eq!(fmu.set_state(s), F::OK);
    assert!(run(&fmu, 0.7, 900) == first, "the rerun differs");
    assert_eq!(fmu.free_state(&mut s), F::OK);
    // Deserialized into a fresh instance (its parameters come with the state).
    let other = F::new("elastic-copy");
    let mut t = null_mut();
    assert_eq!(other.deserialize(&bytes, &mut t), F::OK);
    assert_eq!(other.set_state(t), F::OK);
    assert!(run(&other, 0.7, 900) == first, "the deserialized run differs");
    assert_eq!(other.free_state(&mut t), F::OK);
}

pub fn serialized_state_continues_bit_identically_in_a_new_process<F: Skin>() {
    let child_env = format!("CDG_{}_DESERIALIZE_CHILD", F::PREFIX.to_uppercase());
    if let Ok(dir) = std::env::var(&child_env) {
        // Child: a fresh process deserializes and continues.
        let dir = std::path::PathBuf::from(dir);
        let bytes = std::fs::read(dir.join("state.bin")).unwrap();
        let fmu = F::new("child");
        let mut s = null_mut();
        assert_eq!(fmu.deserialize(&bytes, &mut s), F::OK);
        assert_eq!(fmu.set_state(s), F::OK);
        assert_eq!(fmu.free_state(&mut s), F::OK);
        let text: Vec<String> = run(&fmu, 0.7, 900).iter().map(|b| b.to_string()).collect();
        std::fs::write(dir.join("child.txt"), text.join("\n")).unwrap();
        return;
    }
    let dir = std::env::temp_dir().join(format!("cdg-{}-serialize-{}", F::PREFIX, std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let fmu = F::initialized("parent", qkx);
    run(&fmu, 0.0, 700);
    std::fs::write(dir.join("state.bin"), serialized(&fmu)).unwrap();
    let parent = run(&fmu, 0.7, 900);
    let status = std::process::Command::new(std::env::current_exe().unwrap())
        .args(["--exact", "serialized_state_continues_bit_identically_in_a_new_process", "--test-threads=1"])
        .env(&child_env, &dir)
        .status()
        .unwrap();
    assert!(status.success());
    let child: Vec<u64> =
        std::fs::read_to_string(dir.join("child.txt")).unwrap().lines().map(|l| l.parse().unwrap()).collect();
    assert_eq!(parent.len(), child.len());
    assert!(parent == child, "the deserialized run differs");
    std::fs::remove_dir_all(&dir).unwrap();
}

pub fn corrupt_truncated_and_mutated_buffers_are_refused<F: Skin>() {
    let fmu = F::initialized("corrupt", qkx);
    run(&fmu, 0.0, 50);
    let good = serialized(&fmu);
    assert_eq!(try_load(&fmu, &good), F::OK);
    for n in [0, 4, 8, 20, good.len() / 2, good.len() - 1] {
        assert_eq!(try_load(&fmu, &good[..n]), F::ERROR, "truncated to {n}");
    }
    assert!(fmu.last_message().contains("truncated"), "{}", fmu.last_message());
    let mut extra = good.clone();
    extra.push(0);
    assert_eq!(try_load(&fmu, &extra), F::ERROR);
    // Every single flipped byte is caught (magic, version, token, length, payload, checksum).
    for i in 0..good.len() {
        let mut bad = good.clone();
        bad[i] ^= 0x5a;
        assert_eq!(try_load(&fmu, &bad), F::ERROR, "byte {i} flipped");
    }
    // Too small a buffer for serialization.
    let mut s = null_mut();
    assert_eq!(fmu.get_state(&mut s), F::OK);
    let mut small = vec![0u8; 10];
    assert_eq!(fmu.serialize(s, &mut small), F::ERROR);
    assert!(fmu.last_message().contains("too small"));
    assert_eq!(fmu.free_state(&mut s), F::OK);
    F::assert_vocabulary(&fmu.log());
}

pub fn deserializer_survives_random_mutation<F: Skin>() {
    // Property test: random truncations, byte flips, garbage and insertions never crash and
    // are refused or give a usable state (a mutation can only pass the checksum by chance).
    let fmu = F::initialized("fuzz", qkx);
    run(&fmu, 0.0, 20);
    let good = serialized(&fmu);
    let mut rng = Rng::new(11);
    for _ in 0..20_000 {
        let mut bytes = good.clone();
        match (rng.next_f64() * 4.0) as u32 {
            0 => bytes.truncate((rng.next_f64() * bytes.len() as f64) as usize),
            1 => {
                let i = (rng.next_f64() * bytes.len() as f64) as usize;
                bytes[i] = (rng.next_f64() * 256.0) as u8;
            }
            2 => {
                let n = (rng.next_f64() * 64.0) as usize;
                bytes = (0..n).map(|_| (rng.next_f64() * 256.0) as u8).collect();
            }
            _ => {
                let i = (rng.next_f64() * bytes.len() as f64) as usize;
                bytes.insert(i, 7);
            }
        }
        let status = try_load(&fmu, &bytes);
        assert!(status == F::OK || status == F::ERROR, "{status:?}");
    }
}

pub fn a_panic_in_model_code_becomes_fatal_and_the_host_survives<F: Skin>() {
    let fmu = F::initialized("panic", |_| {});
    coupler_draft_gear::coupler::fault_injection::arm();
    assert_eq!(fmu.do_step(0.0, 0.001), F::FATAL);
    let log = fmu.log();
    let last = log.last().unwrap();
    assert_eq!(last.0, F::FATAL);
    let do_step = format!("{}DoStep", F::PREFIX);
    assert!(last.2.contains("panic") && last.2.contains(&do_step), "{last:?}");
    // After fatal, everything but freeing the instance is refused with Fatal.
    assert_eq!(fmu.do_step(0.0, 0.001), F::FATAL);
    assert_eq!(fmu.get_reals(&[Real::AFx]).0, F::FATAL);
    // Other instances in the process are unaffected.
    let other = F::initialized("other", |_| {});
    assert_eq!(other.do_step(0.0, 0.001), F::OK);
}

pub fn debug_logging_switches_call_logging_by_category<F: Skin>() {
    let fmu = F::initialized("logging", |_| {});
    let n0 = fmu.log().len();
    fmu.do_step(0.0, 0.001);
    assert_eq!(fmu.log().len(), n0, "calls are not logged when logging is off");
    assert_eq!(fmu.set_debug_logging(true, &["logCalls"]), F::OK);
    fmu.do_step(0.001, 0.001);
    let log = fmu.log();
    let line = log.last().unwrap();
    assert_eq!(line.1, "logCalls");
    let call = format!("[logging] {}DoStep(currentCommunicationPoint=0.001", F::PREFIX);
    assert!(line.2.starts_with(&call), "{line:?}");
    assert_eq!(fmu.set_debug_logging(true, &["logNonsense"]), F::ERROR);
    assert!(fmu.last_message().contains("logNonsense"));
    F::assert_vocabulary(&fmu.log());
}

pub fn reset_returns_to_instantiated_with_the_start_values<F: Skin>() {
    let fmu = F::initialized("reset", |f| {
        assert_eq!(f.set_enum(Integer::ASystem, SystemKind::QKX100_13A.code().into()), F::OK);
        assert_eq!(f.set_reals(&[Real::CouplerGap], &[0.02]), F::OK);
    });
    fmu.set_reals(&[Real::BX], &[-17.25]);
    fmu.do_step(0.0, 0.01);
    assert_eq!(fmu.reset(), F::OK);
    // Only the just-instantiated calls are allowed now, and every value is its start value.
    assert_eq!(fmu.do_step(0.01, 0.01), F::ERROR);
    assert_eq!(fmu.enter_initialization(Some(1.0)), F::OK);
    assert_eq!(fmu.get_real(Real::CouplerGap), 0.010);
    assert_eq!(fmu.get_real(Real::BX), -17.312);
    assert_eq!(fmu.get_real(Real::CouplerDissipatedEnergy), 0.0);
    assert_eq!(fmu.get_enum(Integer::ASystem), (F::OK, SystemKind::default().code().into()));
    assert_eq!(fmu.exit_initialization(), F::OK);
    // The stop time given on entering Initialization Mode bounds the steps.
    assert_eq!(fmu.do_step(0.0, 2.0), F::ERROR);
    assert!(fmu.last_message().contains("stop time"));
}

pub fn input_derivatives_give_the_exact_energy_of_a_ramp_over_one_large_step<F: Skin>() {
    // b closes in at 0.5 m/s (> e = 0.2 m/s for two gears) from the slack edge through 60 mm of
    // gear travel in ONE step of 0.13 s. The gear then dissipates, per unit total travel S,
    // (U(S) - L(S))/2 (band saturated): the exact energy is the integral of that over S.
    let (x0, speed, h) = (-17.312 + 0.005, 0.5, 0.13);
    let fmu = F::initialized("ramp", |f| {
        assert_eq!(f.set_reals(&[Real::BX, Real::BVx], &[x0, speed]), F::OK);
    });
    assert_eq!(fmu.set_reals(&[Real::BX, Real::BVx], &[x0, speed]), F::OK);
    // The derivative after the value: in FMI 2.0 a value set after it is held over the step
    // (FMI 3.0 keeps der(u): tests/fmi3.rs).
    assert_eq!(fmu.set_input_derivative(Real::BX, speed), F::OK);
    assert_eq!(fmu.do_step(0.0, h), F::OK);
    let energy = fmu.get_real(Real::CouplerDissipatedEnergy);
    // The exact integral, from the core's own curves, by the trapezoid rule on a grid that
    // contains every breakpoint of the piecewise-linear U and L (exact for them).
    use coupler_draft_gear::physics::*;
    let dfc = Preset::builtin("DFC_E100").unwrap();
    let conn = Connection::new(ConnectionParams::symmetric(&dfc)).unwrap();
    let gear = conn.gear();
    let s_end = speed * h;
    let mut grid: Vec<f64> = gear
        .loading()
        .breakpoints()
        .chain(gear.unloading().breakpoints())
        .map(|(s, _)| s)
        .filter(|&s| s < s_end)
        .collect();
    grid.push(s_end);
    grid.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let band = |s: f64| 0.5 * (gear.loading().eval(s) - gear.unloading().eval(s));
    let exact: f64 = grid.windows(2).map(|w| 0.5 * (band(w[0]) + band(w[1])) * (w[1] - w[0])).sum();
    let rel = (energy - exact).abs() / exact;
    eprintln!("{}: ramp energy {energy} J, exact {exact} J, relative error {rel:e}", F::PREFIX);
    assert!(rel < 1e-9, "energy {energy} J vs exact {exact} J (rel {rel:e})");
    // Held inputs (no derivative) over the same step give the start-point power times h: far off.
    let held = F::initialized("held", |f| {
        assert_eq!(f.set_reals(&[Real::BX, Real::BVx], &[x0, speed]), F::OK);
    });
    held.do_step(0.0, h);
    let held_energy = held.get_real(Real::CouplerDissipatedEnergy);
    assert!((held_energy - exact).abs() / exact > 0.5, "held {held_energy} J");
    // The inputs moved along their derivatives to the end of the step.
    assert!((fmu.get_real(Real::BX) - (x0 + speed * h)).abs() < 1e-12);
    // Outputs and non-finite derivatives are refused, the latter with the variable named.
    assert_eq!(fmu.set_input_derivative(Real::AFx, speed), F::ERROR);
    assert_eq!(fmu.set_input_derivative(Real::BX, f64::NAN), F::ERROR);
    assert!(fmu.last_message().contains("b.x"), "{}", fmu.last_message());
}

pub fn interleaved_instances_equal_sequential_runs<F: Skin>() {
    let (a, b) = (F::initialized("one", qkx), F::initialized("two", |_| {}));
    let (mut ra, mut rb) = (Vec::new(), Vec::new());
    for k in 0..400 {
        ra.extend(run(&a, k as f64 * 1e-3, 1));
        rb.extend(run(&b, k as f64 * 1e-3, 1));
    }
    let sa = run(&F::initialized("one-alone", qkx), 0.0, 400);
    let sb = run(&F::initialized("two-alone", |_| {}), 0.0, 400);
    assert!(ra == sa, "interleaved run of one differs");
    assert!(rb == sb, "interleaved run of two differs");
    assert!(sa != sb, "the two systems gave the same outputs");
}

pub fn eight_instances_in_eight_threads<F: Skin + 'static>() {
    let reference = run(&F::initialized("ref", qkx), 0.0, 1500);
    let handles: Vec<_> = (0..8)
        .map(|i| std::thread::spawn(move || run(&F::initialized(&format!("thread{i}"), qkx), 0.0, 1500)))
        .collect();
    for h in handles {
        assert!(h.join().unwrap() == reference, "a thread's run differs");
    }
}
