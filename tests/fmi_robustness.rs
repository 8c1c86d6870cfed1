//! FMI robustness through the FMI 2.0 C API in-process: the state machine, instantiation
//! failures, bad inputs, time, derivatives; and the checks shared with the FMI 3.0 skin
//! (tests/common/skin.rs: FMU states and their serialization, input derivatives, many
//! instances, panics, logging, reset).

mod common;

use common::skin::{check_call_order, qkx, serialized, Call};
use common::*;
use coupler_draft_gear::choices::SystemKind;
use coupler_draft_gear::fmi2::exports::*;
use coupler_draft_gear::fmi2::types::*;
use coupler_draft_gear::physics::test_rng::Rng;
use coupler_draft_gear::variables::{Integer, Real, Str, GUID};
use std::ffi::CString;
use std::ptr::{null, null_mut};

skin_checks!(Fmu);

/// The states a test can reach (stepInProgress and stepCanceled need an asynchronous FMU;
/// error is never entered: refused calls leave the state unchanged).
#[derive(Clone, Copy, Debug, PartialEq)]
enum S {
    Instantiated,
    Init,
    StepComplete,
    StepFailed,
    Terminated,
}
const STATES: [S; 5] = [S::Instantiated, S::Init, S::StepComplete, S::StepFailed, S::Terminated];

/// The name of each state in the FMI 2.0 standard (4.2.4).
fn standard_name(state: S) -> &'static str {
    match state {
        S::Instantiated => "instantiated",
        S::Init => "initializationMode",
        S::StepComplete => "stepComplete",
        S::StepFailed => "stepFailed",
        S::Terminated => "terminated",
    }
}

fn reach(state: S) -> Fmu {
    let fmu = Fmu::new("matrix");
    let c = fmu.c;
    unsafe {
        if state == S::Instantiated {
            return fmu;
        }
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), Fmi2Status::Ok);
        assert_eq!(fmi2EnterInitializationMode(c), Fmi2Status::Ok);
        if state == S::Init {
            return fmu;
        }
        assert_eq!(fmi2ExitInitializationMode(c), Fmi2Status::Ok);
        match state {
            S::StepFailed => {
                // Pivots 80 m apart: impossible geometry makes the step fail.
                assert_eq!(fmu.set_real(Real::BX, -100.0), Fmi2Status::Ok);
                assert_eq!(fmu.do_step(0.0, 0.001), Fmi2Status::Discard);
            }
            S::Terminated => assert_eq!(fmi2Terminate(c), Fmi2Status::Ok),
            _ => {}
        }
    }
    fmu
}

/// Every function with valid arguments, and the states FMI 2.0 (4.2.4) permits it in.
fn table() -> Vec<Call<Fmu, S>> {
    use S::*;
    const ALL: &[S] = &[Instantiated, Init, StepComplete, StepFailed, Terminated];
    const READ: &[S] = &[Init, StepComplete, StepFailed, Terminated];
    const SET: &[S] = &[Instantiated, Init, StepComplete];
    vec![
        ("fmi2SetDebugLogging", |f| unsafe { fmi2SetDebugLogging(f.c, 0, 0, null()) }, ALL),
        ("fmi2SetupExperiment", |f| unsafe { fmi2SetupExperiment(f.c, 0, 0.0, 0.0, 0, 0.0) }, &[Instantiated]),
        ("fmi2EnterInitializationMode", |f| unsafe { fmi2EnterInitializationMode(f.c) }, &[Instantiated]),
        ("fmi2ExitInitializationMode", |f| unsafe { fmi2ExitInitializationMode(f.c) }, &[Init]),
        ("fmi2Terminate", |f| unsafe { fmi2Terminate(f.c) }, &[StepComplete, StepFailed]),
        ("fmi2Reset", |f| unsafe { fmi2Reset(f.c) }, ALL),
        (
            "fmi2GetReal",
            |f| {
                let vr = Real::CouplerLength.info().vr;
                let mut v = 0.0;
                unsafe { fmi2GetReal(f.c, &vr, 1, &mut v) }
            },
            READ,
        ),
        (
            "fmi2GetInteger",
            |f| {
                let vr = Integer::ASystem.info().vr;
                let mut v = 0;
                unsafe { fmi2GetInteger(f.c, &vr, 1, &mut v) }
            },
            READ,
        ),
        ("fmi2GetBoolean", |f| unsafe { fmi2GetBoolean(f.c, null(), 0, null_mut()) }, READ),
        (
            "fmi2GetString",
            |f| {
                let vr = Str::ASystemFile.info().vr;
                let mut v: Fmi2String = null();
                unsafe { fmi2GetString(f.c, &vr, 1, &mut v) }
            },
            READ,
        ),
        ("fmi2SetReal", |f| f.set_real(Real::AX, 0.0), SET),
        ("fmi2SetInteger", |f| unsafe { fmi2SetInteger(f.c, null(), 0, null()) }, SET),
        ("fmi2SetBoolean", |f| unsafe { fmi2SetBoolean(f.c, null(), 0, null()) }, SET),
        ("fmi2SetString", |f| unsafe { fmi2SetString(f.c, null(), 0, null()) }, SET),
        (
            "fmi2GetFMUstate",
            |f| {
                let mut s = null_mut();
                let status = unsafe { fmi2GetFMUstate(f.c, &mut s) };
                if !s.is_null() {
                    unsafe { fmi2FreeFMUstate(f.c, &mut s) };
                }
                status
            },
            ALL,
        ),
        (
            "fmi2SetFMUstate",
            |f| {
                let donor = Fmu::new("donor");
                let mut s = null_mut();
                assert_eq!(unsafe { fmi2GetFMUstate(donor.c, &mut s) }, Fmi2Status::Ok);
                let status = unsafe { fmi2SetFMUstate(f.c, s) };
                unsafe { fmi2FreeFMUstate(donor.c, &mut s) };
                status
            },
            ALL,
        ),
        ("fmi2FreeFMUstate", |f| unsafe { fmi2FreeFMUstate(f.c, null_mut()) }, ALL),
        (
            "fmi2SerializedFMUstateSize",
            |f| {
                let donor = Fmu::new("donor");
                let mut s = null_mut();
                unsafe { fmi2GetFMUstate(donor.c, &mut s) };
                let mut n = 0usize;
                let status = unsafe { fmi2SerializedFMUstateSize(f.c, s, &mut n) };
                unsafe { fmi2FreeFMUstate(donor.c, &mut s) };
                status
            },
            ALL,
        ),
        (
            "fmi2SerializeFMUstate",
            |f| {
                let donor = Fmu::new("donor");
                let mut s = null_mut();
                unsafe { fmi2GetFMUstate(donor.c, &mut s) };
                let mut buf = vec![0 as Fmi2Byte; 1 << 16];
                let status = unsafe { fmi2SerializeFMUstate(f.c, s, buf.as_mut_ptr(), buf.len()) };
                unsafe { fmi2FreeFMUstate(donor.c, &mut s) };
                status
            },
            ALL,
        ),
        (
            "fmi2DeSerializeFMUstate",
            |f| {
                let bytes = serialized(&Fmu::new("donor"));
                let mut s = null_mut();
                let status = unsafe { fmi2DeSerializeFMUstate(f.c, bytes.as_ptr().cast(), bytes.len(), &mut s) };
                if !s.is_null() {
                    unsafe { fmi2FreeFMUstate(f.c, &mut s) };
                }
                status
            },
            ALL,
        ),
        (
            "fmi2SetRealInputDerivatives",
            |f| {
                let (vr, order, v) = (Real::BVx.info().vr, 1, 0.0);
                unsafe { fmi2SetRealInputDerivatives(f.c, &vr, 1, &order, &v) }
            },
            SET,
        ),
        (
            "fmi2GetDirectionalDerivative",
            |f| {
                let (inp, seed) = (Real::BX.info().vr, 1.0);
                let unknown = Real::CouplerCompression.info().vr;
                let mut d = 0.0;
                unsafe { fmi2GetDirectionalDerivative(f.c, &unknown, 1, &inp, 1, &seed, &mut d) }
            },
            READ,
        ),
        (
            "fmi2GetRealOutputDerivatives",
            |f| {
                let (vr, order) = (Real::CouplerDissipatedEnergy.info().vr, 1);
                let mut d = 0.0;
                unsafe { fmi2GetRealOutputDerivatives(f.c, &vr, 1, &order, &mut d) }
            },
            &[StepComplete, StepFailed, Terminated],
        ),
        ("fmi2DoStep", |f| f.do_step(0.0, 0.001), &[StepComplete]),
        ("fmi2CancelStep", |f| unsafe { fmi2CancelStep(f.c) }, &[]),
        (
            "fmi2GetStatus",
            |f| {
                let mut s = Fmi2Status::Ok;
                unsafe { fmi2GetStatus(f.c, FMI2_DO_STEP_STATUS, &mut s) }
            },
            &[StepComplete, StepFailed, Terminated],
        ),
        (
            "fmi2GetRealStatus",
            |f| {
                let mut t = 0.0;
                unsafe { fmi2GetRealStatus(f.c, FMI2_LAST_SUCCESSFUL_TIME, &mut t) }
            },
            &[StepComplete, StepFailed, Terminated],
        ),
        (
            "fmi2GetBooleanStatus",
            |f| {
                let mut b = 1;
                unsafe { fmi2GetBooleanStatus(f.c, FMI2_TERMINATED, &mut b) }
            },
            &[StepComplete, StepFailed, Terminated],
        ),
    ]
}

#[test]
fn every_function_in_every_state() {
    let checked = check_call_order(&table(), &STATES, reach, standard_name, S::StepFailed);
    assert_eq!(checked, table().len() * STATES.len());
    // fmi2FreeInstance is safe in every state, and on NULL.
    for state in STATES {
        let fmu = reach(state);
        unsafe { fmi2FreeInstance(fmu.c) };
        std::mem::forget(fmu);
    }
    unsafe { fmi2FreeInstance(null_mut()) };
    // NULL instances get fmi2Error, never a crash.
    assert_eq!(unsafe { fmi2DoStep(null_mut(), 0.0, 0.1, 0) }, Fmi2Status::Error);
    assert_eq!(unsafe { fmi2Terminate(null_mut()) }, Fmi2Status::Error);
}

#[test]
fn instantiate_refuses_bad_requests_with_a_log_line() {
    let uri = resource_uri();
    let cases: Vec<(&str, &str, String, i32, &str)> = vec![
        ("", "empty name", uri.clone(), FMI2_COSIMULATION, "instanceName"),
        ("x", "{00000000-0000-0000-0000-000000000000}", uri.clone(), FMI2_COSIMULATION, "GUID"),
        ("x", GUID, uri.clone(), FMI2_MODEL_EXCHANGE, "co-simulation"),
        ("x", GUID, "http://example.org/resources".into(), FMI2_COSIMULATION, "not a file URI"),
        ("x", GUID, "file://server/share/resources".into(), FMI2_COSIMULATION, "remote host"),
        ("x", GUID, "file:///nonexistent/resources".into(), FMI2_COSIMULATION, "cannot load the presets"),
    ];
    for (name, guid, uri, kind, why) in cases {
        let guid = if guid == "empty name" { GUID } else { guid };
        let (fmu, log) = Fmu::try_new(name, guid, &uri, kind);
        assert!(fmu.is_none(), "{why}");
        assert!(log.iter().any(|l| l.0 == Fmi2Status::Error && l.2.contains(why)), "{why}: {log:?}");
    }
    // A resources folder with a broken preset file: the error names the file and the field.
    let dir = std::env::temp_dir().join(format!("cdg-bad-presets-{}", std::process::id()));
    let presets = dir.join("presets");
    std::fs::create_dir_all(&presets).unwrap();
    for name in ["DFC_E100", "QKX100_13A", "Rigid"] {
        let src =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("resources/presets").join(format!("{name}.json"));
        std::fs::copy(src, presets.join(format!("{name}.json"))).unwrap();
    }
    let text = std::fs::read_to_string(presets.join("QKX100_13A.json")).unwrap();
    std::fs::write(
        presets.join("QKX100_13A.json"),
        text.replace("\"shiftVelocity_mps\": 0.1", "\"shiftVelocity_mps\": -0.1"),
    )
    .unwrap();
    let (fmu, log) = Fmu::try_new("x", GUID, &format!("file://{}", dir.display()), FMI2_COSIMULATION);
    assert!(fmu.is_none());
    let msg = &log.last().unwrap().2;
    assert!(msg.contains("QKX100_13A.json") && msg.contains("shiftVelocity_mps"), "{msg}");
    std::fs::remove_dir_all(&dir).unwrap();
    // NULL pointers: callbacks, logger, name, GUID, resource location.
    unsafe {
        let g = CString::new(GUID).unwrap();
        let u = CString::new(resource_uri()).unwrap();
        let n = CString::new("x").unwrap();
        assert!(fmi2Instantiate(n.as_ptr(), 1, g.as_ptr(), u.as_ptr(), null(), 0, 0).is_null());
        let no_logger = Fmi2CallbackFunctions {
            logger: None,
            allocate_memory: None,
            free_memory: None,
            step_finished: None,
            component_environment: null_mut(),
        };
        assert!(fmi2Instantiate(n.as_ptr(), 1, g.as_ptr(), u.as_ptr(), &no_logger, 0, 0).is_null());
        let sink = LogSink { lines: Default::default() };
        let cb = Fmi2CallbackFunctions {
            logger: logger(),
            allocate_memory: None,
            free_memory: None,
            step_finished: None,
            component_environment: &sink as *const LogSink as *mut _,
        };
        assert!(fmi2Instantiate(null(), 1, g.as_ptr(), u.as_ptr(), &cb, 0, 0).is_null());
        assert!(fmi2Instantiate(n.as_ptr(), 1, null(), u.as_ptr(), &cb, 0, 0).is_null());
        assert!(fmi2Instantiate(n.as_ptr(), 1, g.as_ptr(), null(), &cb, 0, 0).is_null());
        let lines = sink.lines.lock().unwrap();
        assert_eq!(lines.len(), 3, "each NULL argument is logged: {lines:?}");
    }
}

#[test]
fn non_finite_inputs_and_impossible_geometry_are_refused_clearly() {
    // Pivots at the reference points, so that yawing b turns the coupler without moving it.
    let fmu = Fmu::initialized("bad-inputs", |f| {
        f.set_reals(&[Real::APivotX, Real::BPivotX, Real::BX], &[0.0, 0.0, -1.66]);
    });
    for (var, value) in [(Real::BX, f64::NAN), (Real::AYaw, f64::INFINITY), (Real::BWz, f64::NEG_INFINITY)] {
        assert_eq!(fmu.set_real(var, value), Fmi2Status::Error);
        let msg = fmu.last_message();
        assert!(msg.contains(var.info().name) && msg.contains("finite"), "{msg}");
    }
    // The refused values were not taken: the outputs are still those of the start values.
    assert_eq!(fmu.get_real(Real::CouplerForce), 0.0);
    // Rod far too long: in step mode the getter and the step are discarded (one typed error,
    // one status), nothing non-finite leaks.
    assert_eq!(fmu.set_real(Real::BX, -30.0), Fmi2Status::Ok);
    assert_eq!(fmu.get_reals(&[Real::CouplerLength]).0, Fmi2Status::Ok, "parameters stay readable");
    let (status, values) = fmu.get_reals(&outputs());
    assert_eq!(status, Fmi2Status::Discard);
    assert!(fmu.last_message().contains("impossible geometry"), "{}", fmu.last_message());
    assert!(values.iter().all(|v| v.is_nan()), "no output written when discarded (the buffer keeps its NaN fill)");
    // Coupler angle beyond 90 deg: body b turned around.
    assert_eq!(fmu.set_reals(&[Real::BX, Real::BYaw], &[-1.66, 2.0]), Fmi2Status::Ok);
    assert_eq!(fmu.get_reals(&[Real::AFx]).0, Fmi2Status::Discard);
    assert!(fmu.last_message().contains("beyond +/-90 deg"), "{}", fmu.last_message());
    assert_eq!(fmu.do_step(0.0, 0.01), Fmi2Status::Discard);
    let mut last = -1.0;
    assert_eq!(unsafe { fmi2GetRealStatus(fmu.c, FMI2_LAST_SUCCESSFUL_TIME, &mut last) }, Fmi2Status::Ok);
    assert_eq!(last, 0.0);
}

/// Finite inputs far beyond any vehicle's motions (1e306 m/s, a rate of 1e307 m/s^2) overflow
/// inside the model: every reader gets Discard with the output named, never an infinity, and
/// a discarded step commits nothing (found by fuzzing serialized states).
#[test]
fn finite_inputs_whose_loads_overflow_are_discarded_with_the_output_named() {
    let sane = [-17.312 + 0.02, 0.0];
    let fmu = Fmu::initialized("overflow", |f| {
        f.set_reals(&[Real::BX, Real::BVx], &sane);
    });
    let mut before: Fmi2FmuState = std::ptr::null_mut();
    assert_eq!(unsafe { fmi2GetFMUstate(fmu.c, &mut before) }, Fmi2Status::Ok);
    assert_eq!(fmu.set_real(Real::BVx, 1e306), Fmi2Status::Ok, "finite: accepted");
    let (status, values) = fmu.get_reals(&outputs());
    assert_eq!(status, Fmi2Status::Discard);
    let msg = fmu.last_message();
    assert!(msg.contains("would be") && msg.contains('`'), "{msg}");
    assert!(values.iter().all(|v| v.is_nan()), "nothing written when discarded");
    let (unk, known, seed) = (Real::CouplerForce.info().vr, Real::BX.info().vr, 1.0);
    let mut d = 0.0;
    let status = unsafe { fmi2GetDirectionalDerivative(fmu.c, &unk, 1, &known, 1, &seed, &mut d) };
    assert_eq!(status, Fmi2Status::Discard);
    assert_eq!(fmu.do_step(0.0, 1e-3), Fmi2Status::Discard);
    // Back to the sane state, then a ramp whose extrapolated state overflows within the step.
    assert_eq!(unsafe { fmi2SetFMUstate(fmu.c, before) }, Fmi2Status::Ok);
    let force = fmu.get_real(Real::CouplerForce);
    assert!(force.is_finite() && force > 0.0, "{force}");
    let (vr, order, rate) = (Real::BVx.info().vr, 1, 1e307);
    assert_eq!(unsafe { fmi2SetRealInputDerivatives(fmu.c, &vr, 1, &order, &rate) }, Fmi2Status::Ok);
    assert_eq!(fmu.do_step(0.0, 1e-3), Fmi2Status::Discard);
    assert!(fmu.last_message().contains("not be finite"), "{}", fmu.last_message());
    assert_eq!(fmu.get_real(Real::CouplerDissipatedEnergy), 0.0, "the discarded step committed nothing");
    assert_eq!(unsafe { fmi2FreeFMUstate(fmu.c, &mut before) }, Fmi2Status::Ok);
}

#[test]
fn do_step_checks_time_and_tolerates_rounding_over_hours() {
    let fmu = Fmu::new("time");
    unsafe {
        fmi2SetupExperiment(fmu.c, 0, 0.0, 0.0, 1, 3.0 * 3600.0);
        fmi2EnterInitializationMode(fmu.c);
        fmi2ExitInitializationMode(fmu.c);
    }
    assert_eq!(fmu.do_step(0.0, 0.0), Fmi2Status::Error);
    assert!(fmu.last_message().contains("must be > 0"));
    assert_eq!(fmu.do_step(0.0, -1.0), Fmi2Status::Error);
    assert_eq!(fmu.do_step(0.5, 0.1), Fmi2Status::Error);
    assert!(fmu.last_message().contains("does not match"));
    // A master accumulating t += 1/60 for three hours (648 000 steps) drifts by round-off.
    let h = 1.0 / 60.0;
    let mut t = 0.0f64;
    for _ in 0..648_000 {
        assert_eq!(fmu.do_step(t, h), Fmi2Status::Ok, "t = {t}");
        t += h;
    }
    assert!((t - 10800.0).abs() > 0.0, "the master's clock did drift: {t}");
    assert_eq!(fmu.do_step(t, 1.0), Fmi2Status::Error, "past the stop time");
    assert!(fmu.last_message().contains("stop time"));
}

/// fmi2SetRealInputDerivatives takes order 1 only (the other checks of input derivatives run
/// for both skins, in tests/common/skin.rs).
#[test]
fn set_real_input_derivatives_refuses_other_orders() {
    let fmu = Fmu::initialized("orders", |_| {});
    let (vr, two, rate) = (Real::BX.info().vr, 2, 0.5);
    assert_eq!(unsafe { fmi2SetRealInputDerivatives(fmu.c, &vr, 1, &two, &rate) }, Fmi2Status::Error);
    assert_eq!(fmu.set_input_derivative(Real::BX, rate), Fmi2Status::Ok);
}

/// Central differences with Richardson extrapolation of every output along input k.
fn fd_column(fmu: &Fmu, u: &[f64], k: usize, step: f64) -> Vec<f64> {
    let outs = outputs();
    let at = |dx: f64| {
        let mut v = u.to_vec();
        v[k] += dx;
        assert_eq!(fmu.set_reals(&INPUTS, &v), Fmi2Status::Ok);
        let (status, y) = fmu.get_reals(&outs);
        assert_eq!(status, Fmi2Status::Ok, "{:?}", fmu.log());
        y
    };
    let d = |t: f64| -> Vec<f64> { at(t).iter().zip(at(-t)).map(|(p, m)| (p - m) / (2.0 * t)).collect() };
    let (d1, d2) = (d(step), d(2.0 * step));
    fmu.set_reals(&INPUTS, u);
    d1.iter().zip(d2).map(|(a, b)| (4.0 * a - b) / 3.0).collect()
}

#[test]
fn directional_derivatives_match_finite_differences() {
    let mut rng = Rng::new(5);
    let outs = outputs();
    let out_vrs: Vec<u32> = outs.iter().map(|v| v.info().vr).collect();
    let in_vrs: Vec<u32> = INPUTS.iter().map(|v| v.info().vr).collect();
    let mut worst: f64 = 0.0;
    let mut checked = 0;
    for (systems, x0) in [
        ([SystemKind::DFC_E100, SystemKind::DFC_E100], 0.045),
        ([SystemKind::QKX100_13A, SystemKind::QKX100_13A], 0.035),
        ([SystemKind::DFC_E100, SystemKind::QKX100_13A], -0.03),
    ] {
        for _ in 0..12 {
            // Buff or draft well inside a table segment, rates inside the band, small angles,
            // a little roll and pitch: away from every kink.
            let mut u = vec![0.0; 24];
            u[12] = -17.312 + x0 + rng.uniform(-0.004, 0.004);
            u[13] = rng.uniform(-0.01, 0.01);
            u[14] = rng.uniform(-0.01, 0.01);
            for k in [3, 4, 5, 15, 16, 17] {
                u[k] = rng.uniform(-0.004, 0.004);
            }
            for k in [6, 7, 8, 18, 19, 20] {
                u[k] = rng.uniform(-0.03, 0.03);
            }
            for k in [9, 10, 11, 21, 22, 23] {
                u[k] = rng.uniform(-0.005, 0.005);
            }
            // A fresh instance per sample: initialized at u, the stick-slip pairs hold s = 0,
            // away from their limits.
            let fmu = Fmu::initialized("jacobian", |f| {
                f.set_integer(Integer::ASystem, systems[0].code());
                f.set_integer(Integer::BSystem, systems[1].code());
                assert_eq!(f.set_reals(&INPUTS, &u), Fmi2Status::Ok);
            });
            // Skip samples with a table breakpoint of the gear within the stencil: the
            // tangent along b.x must be the same 3e-4 m either side.
            let slope = |dx: f64| {
                let mut v = u.clone();
                v[12] += dx;
                fmu.set_reals(&INPUTS, &v);
                let (unk, known, seed) = (Real::CouplerForce.info().vr, Real::BX.info().vr, 1.0);
                let mut d = 0.0;
                unsafe { fmi2GetDirectionalDerivative(fmu.c, &unk, 1, &known, 1, &seed, &mut d) };
                d
            };
            let (lo, mid, hi) = (slope(-3e-4), slope(0.0), slope(3e-4));
            if (lo - mid).abs() > 1e-6 * mid.abs() || (hi - mid).abs() > 1e-6 * mid.abs() {
                continue;
            }
            assert_eq!(fmu.set_reals(&INPUTS, &u), Fmi2Status::Ok);
            // Commit so the stick-slip pairs hold a state; then read the tangent.
            assert_eq!(fmu.do_step(current_time(&fmu), 1e-3), Fmi2Status::Ok);
            checked += 1;
            for k in 0..24 {
                let mut seed = [0.0; 24];
                seed[k] = 1.0;
                let mut jac = vec![0.0; outs.len()];
                let status = unsafe {
                    fmi2GetDirectionalDerivative(
                        fmu.c,
                        out_vrs.as_ptr(),
                        out_vrs.len(),
                        in_vrs.as_ptr(),
                        24,
                        seed.as_ptr(),
                        jac.as_mut_ptr(),
                    )
                };
                assert_eq!(status, Fmi2Status::Ok, "{:?}", fmu.log());
                let step = if k % 6 < 3 && k % 12 < 6 { 1e-4 } else { 1e-5 };
                let fd = fd_column(&fmu, &u, k, step);
                for (i, var) in outs.iter().enumerate() {
                    let name = var.info().name;
                    let scale = if name.contains(".F")
                        || name.contains(".M")
                        || name.contains("force")
                        || name.contains("Torque")
                        || name.contains("Power")
                    {
                        1e3
                    } else {
                        1e-3
                    };
                    let err = (jac[i] - fd[i]).abs() / fd[i].abs().max(scale);
                    worst = worst.max(err);
                    assert!(
                        err < 1e-6,
                        "{systems:?}: d {name} / d {}: analytic {} vs FD {} (rel {err:e}) at {u:?}",
                        INPUTS[k].info().name,
                        jac[i],
                        fd[i]
                    );
                }
            }
        }
    }
    eprintln!("largest relative error of the C-API Jacobian against finite differences: {worst:e} ({checked} states)");
    assert!(checked >= 15, "too few samples away from kinks: {checked}");
}

fn current_time(fmu: &Fmu) -> f64 {
    let mut t = 0.0;
    unsafe { fmi2GetRealStatus(fmu.c, FMI2_LAST_SUCCESSFUL_TIME, &mut t) };
    t
}

#[test]
fn output_derivatives_are_the_tangent_along_the_input_derivatives() {
    let fmu = Fmu::initialized("outder", qkx);
    let u = [(Real::BX, -17.312 + 0.03), (Real::BVx, 0.02), (Real::BYaw, 0.002), (Real::BWz, 0.001)];
    for (v, x) in u {
        fmu.set_real(v, x);
    }
    fmu.do_step(0.0, 1e-3);
    let (order, rates) = (1, [0.02, 0.5, 0.001, -0.02]);
    for ((v, _), r) in u.iter().zip(rates) {
        let vr = v.info().vr;
        assert_eq!(unsafe { fmi2SetRealInputDerivatives(fmu.c, &vr, 1, &order, &r) }, Fmi2Status::Ok);
    }
    let outs = [Real::CouplerForce, Real::AMz, Real::BFrictionForce, Real::CouplerDissipatedEnergy];
    let vrs: Vec<u32> = outs.iter().map(|v| v.info().vr).collect();
    let orders = [1; 4];
    let mut der = [0.0; 4];
    assert_eq!(
        unsafe { fmi2GetRealOutputDerivatives(fmu.c, vrs.as_ptr(), 4, orders.as_ptr(), der.as_mut_ptr()) },
        Fmi2Status::Ok
    );
    // Against the directional derivative with the rates as seed, and the energy's rate = power.
    let known: Vec<u32> = u.iter().map(|(v, _)| v.info().vr).collect();
    let mut dd = [0.0; 3];
    unsafe { fmi2GetDirectionalDerivative(fmu.c, vrs.as_ptr(), 3, known.as_ptr(), 4, rates.as_ptr(), dd.as_mut_ptr()) };
    assert_eq!(&der[..3], &dd);
    assert!(der[0].abs() > 0.0);
    assert_eq!(der[3], fmu.get_real(Real::CouplerDissipatedPower));
    let two = [2];
    assert_eq!(
        unsafe { fmi2GetRealOutputDerivatives(fmu.c, vrs.as_ptr(), 1, two.as_ptr(), der.as_mut_ptr()) },
        Fmi2Status::Error
    );
}
