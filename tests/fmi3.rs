//! The FMI 3.0 co-simulation skin in-process, through its C signatures: the call-order matrix
//! against the FMI 3.0 state machine (written here from the standard, independently of the
//! skin's table), the refusals of what the FMU does not provide, instantiation, enumerations,
//! value references, and bit-identity with the FMI 2.0 skin on the same inputs; and the checks
//! shared with the FMI 2.0 skin (tests/common/skin.rs: FMU states and their serialization,
//! input derivatives, many instances, panics, logging, reset).

mod common;

use common::fmi3::{capture, der_vr, enum_vr, f64_vr, resource_path, Fmu3, Sink};
use common::skin::{check_call_order, run, serialized, Call};
use common::{outputs, Fmu, Skin, INPUTS};
use coupler_draft_gear::choices::SystemKind;
use coupler_draft_gear::fmi2::exports as fmi2;
use coupler_draft_gear::fmi2::types::Fmi2Status;
use coupler_draft_gear::fmi3::exports::*;
use coupler_draft_gear::fmi3::types::*;
use coupler_draft_gear::fmi3::{lookup, value_reference, Variable, INSTANTIATION_TOKEN, TIME_VR};
use coupler_draft_gear::physics::test_rng::Rng;
use coupler_draft_gear::variables::{Causality, Integer, Real, Str};
use std::ffi::{CStr, CString};
use std::os::raw::c_void;
use std::ptr::{null, null_mut};
use std::sync::Mutex;

skin_checks!(Fmu3);

// ---------------------------------------------------------------- the call-order matrix

/// The FMI 3.0 co-simulation states this FMU can reach (hasEventMode = false, no structural
/// parameters, no intermediate update: Event, Configuration, Reconfiguration and
/// Intermediate Update Mode are unreachable).
#[derive(Clone, Copy, Debug, PartialEq)]
enum S {
    Instantiated,
    Init,
    Step,
    /// Step Mode after a discarded step (impossible geometry): still Step Mode in FMI 3.0.
    StepDiscarded,
    Terminated,
}
const STATES: [S; 5] = [S::Instantiated, S::Init, S::Step, S::StepDiscarded, S::Terminated];

/// The name of each state in the FMI 3.0 standard (2.3 and 4.2).
fn standard_name(state: S) -> &'static str {
    match state {
        S::Instantiated => "Instantiated",
        S::Init => "Initialization Mode",
        S::Step | S::StepDiscarded => "Step Mode",
        S::Terminated => "Terminated",
    }
}

fn reach(state: S) -> Fmu3 {
    let fmu = Fmu3::new("matrix");
    if state == S::Instantiated {
        return fmu;
    }
    assert_eq!(fmu.enter_initialization(None), Fmi3Status::Ok);
    if state == S::Init {
        return fmu;
    }
    assert_eq!(unsafe { fmi3ExitInitializationMode(fmu.c) }, Fmi3Status::Ok);
    match state {
        S::StepDiscarded => {
            assert_eq!(fmu.set_reals(&[Real::BX], &[-100.0]), Fmi3Status::Ok);
            assert_eq!(fmu.do_step(0.0, 0.001), Fmi3Status::Discard);
        }
        S::Terminated => assert_eq!(unsafe { fmi3Terminate(fmu.c) }, Fmi3Status::Ok),
        _ => {}
    }
    fmu
}

type Invoke = fn(&Fmu3) -> Fmi3Status;

fn with_donor_state(f: &Fmu3, use_state: impl FnOnce(Fmi3FmuState) -> Fmi3Status) -> Fmi3Status {
    let donor = Fmu3::new("donor");
    let mut s = null_mut();
    assert_eq!(unsafe { fmi3GetFMUState(donor.c, &mut s) }, Fmi3Status::Ok);
    let status = use_state(s);
    unsafe { fmi3FreeFMUState(donor.c, &mut s) };
    let _ = f;
    status
}

/// Every function of the FMU's interface with valid arguments, and the states the FMI 3.0
/// standard permits it in (section 4.2, the co-simulation state machine, restricted to the
/// reachable states).
fn table() -> Vec<Call<Fmu3, S>> {
    use S::*;
    const ANY: &[S] = &[Instantiated, Init, Step, StepDiscarded, Terminated];
    const GET: &[S] = &[Init, Step, StepDiscarded, Terminated];
    const SET: &[S] = &[Instantiated, Init, Step, StepDiscarded];
    vec![
        ("fmi3SetDebugLogging", |f| unsafe { fmi3SetDebugLogging(f.c, FMI3_FALSE, 0, null()) }, ANY),
        ("fmi3EnterInitializationMode", |f| f.enter_initialization(None), &[Instantiated]),
        ("fmi3ExitInitializationMode", |f| unsafe { fmi3ExitInitializationMode(f.c) }, &[Init]),
        ("fmi3Terminate", |f| unsafe { fmi3Terminate(f.c) }, &[Step, StepDiscarded]),
        ("fmi3Reset", |f| unsafe { fmi3Reset(f.c) }, ANY),
        ("fmi3GetFloat64", |f| f.get_f64(&[f64_vr(Real::CouplerLength)]).0, GET),
        (
            "fmi3GetInt64",
            |f| {
                let (vr, mut v) = (enum_vr(Integer::ASystem), 0i64);
                unsafe { fmi3GetInt64(f.c, &vr, 1, &mut v, 1) }
            },
            GET,
        ),
        (
            "fmi3GetString",
            |f| {
                let (vr, mut v) = (value_reference(Variable::String(Str::ASystemFile)), null());
                unsafe { fmi3GetString(f.c, &vr, 1, &mut v, 1) }
            },
            GET,
        ),
        ("fmi3GetFloat32", |f| unsafe { fmi3GetFloat32(f.c, null(), 0, null_mut(), 0) }, GET),
        ("fmi3GetInt8", |f| unsafe { fmi3GetInt8(f.c, null(), 0, null_mut(), 0) }, GET),
        ("fmi3GetUInt8", |f| unsafe { fmi3GetUInt8(f.c, null(), 0, null_mut(), 0) }, GET),
        ("fmi3GetInt16", |f| unsafe { fmi3GetInt16(f.c, null(), 0, null_mut(), 0) }, GET),
        ("fmi3GetUInt16", |f| unsafe { fmi3GetUInt16(f.c, null(), 0, null_mut(), 0) }, GET),
        ("fmi3GetInt32", |f| unsafe { fmi3GetInt32(f.c, null(), 0, null_mut(), 0) }, GET),
        ("fmi3GetUInt32", |f| unsafe { fmi3GetUInt32(f.c, null(), 0, null_mut(), 0) }, GET),
        ("fmi3GetUInt64", |f| unsafe { fmi3GetUInt64(f.c, null(), 0, null_mut(), 0) }, GET),
        ("fmi3GetBoolean", |f| unsafe { fmi3GetBoolean(f.c, null(), 0, null_mut(), 0) }, GET),
        ("fmi3GetBinary", |f| unsafe { fmi3GetBinary(f.c, null(), 0, null_mut(), null_mut(), 0) }, GET),
        ("fmi3SetFloat64", |f| f.set_reals(&[Real::AX], &[0.0]), SET),
        ("fmi3SetInt64", |f| unsafe { fmi3SetInt64(f.c, null(), 0, null(), 0) }, SET),
        ("fmi3SetString", |f| unsafe { fmi3SetString(f.c, null(), 0, null(), 0) }, SET),
        ("fmi3SetFloat32", |f| unsafe { fmi3SetFloat32(f.c, null(), 0, null(), 0) }, SET),
        ("fmi3SetInt8", |f| unsafe { fmi3SetInt8(f.c, null(), 0, null(), 0) }, SET),
        ("fmi3SetUInt8", |f| unsafe { fmi3SetUInt8(f.c, null(), 0, null(), 0) }, SET),
        ("fmi3SetInt16", |f| unsafe { fmi3SetInt16(f.c, null(), 0, null(), 0) }, SET),
        ("fmi3SetUInt16", |f| unsafe { fmi3SetUInt16(f.c, null(), 0, null(), 0) }, SET),
        ("fmi3SetInt32", |f| unsafe { fmi3SetInt32(f.c, null(), 0, null(), 0) }, SET),
        ("fmi3SetUInt32", |f| unsafe { fmi3SetUInt32(f.c, null(), 0, null(), 0) }, SET),
        ("fmi3SetUInt64", |f| unsafe { fmi3SetUInt64(f.c, null(), 0, null(), 0) }, SET),
        ("fmi3SetBoolean", |f| unsafe { fmi3SetBoolean(f.c, null(), 0, null(), 0) }, SET),
        ("fmi3SetBinary", |f| unsafe { fmi3SetBinary(f.c, null(), 0, null(), null(), 0) }, SET),
        (
            "fmi3GetFMUState",
            |f| {
                let mut s = null_mut();
                let status = unsafe { fmi3GetFMUState(f.c, &mut s) };
                if !s.is_null() {
                    unsafe { fmi3FreeFMUState(f.c, &mut s) };
                }
                status
            },
            ANY,
        ),
        ("fmi3SetFMUState", |f| with_donor_state(f, |s| unsafe { fmi3SetFMUState(f.c, s) }), ANY),
        ("fmi3FreeFMUState", |f| unsafe { fmi3FreeFMUState(f.c, null_mut()) }, ANY),
        (
            "fmi3SerializedFMUStateSize",
            |f| {
                with_donor_state(f, |s| {
                    let mut n = 0usize;
                    unsafe { fmi3SerializedFMUStateSize(f.c, s, &mut n) }
                })
            },
            ANY,
        ),
        (
            "fmi3SerializeFMUState",
            |f| {
                with_donor_state(f, |s| {
                    let mut buf = vec![0u8; 1 << 16];
                    unsafe { fmi3SerializeFMUState(f.c, s, buf.as_mut_ptr(), buf.len()) }
                })
            },
            ANY,
        ),
        (
            "fmi3DeserializeFMUState",
            |f| {
                let bytes = serialized(&Fmu3::new("donor"));
                let mut s = null_mut();
                let status = unsafe { fmi3DeserializeFMUState(f.c, bytes.as_ptr(), bytes.len(), &mut s) };
                if !s.is_null() {
                    unsafe { fmi3FreeFMUState(f.c, &mut s) };
                }
                status
            },
            ANY,
        ),
        (
            "fmi3GetDirectionalDerivative",
            |f| {
                let (unknown, known, seed) = (f64_vr(Real::CouplerCompression), f64_vr(Real::BX), 1.0);
                let mut d = 0.0;
                unsafe { fmi3GetDirectionalDerivative(f.c, &unknown, 1, &known, 1, &seed, 1, &mut d, 1) }
            },
            GET,
        ),
        (
            "fmi3GetOutputDerivatives",
            |f| {
                let (vr, order, mut d) = (f64_vr(Real::CouplerDissipatedEnergy), 1, 0.0);
                unsafe { fmi3GetOutputDerivatives(f.c, &vr, 1, &order, &mut d, 1) }
            },
            &[Step, StepDiscarded, Terminated],
        ),
        ("fmi3DoStep", |f| f.do_step(0.0, 0.001), &[Step, StepDiscarded]),
    ]
}

/// The functions of what this FMU does not provide: refused in every state, with the reason.
fn unsupported() -> Vec<(&'static str, Invoke)> {
    vec![
        ("fmi3EnterEventMode", |f| unsafe { fmi3EnterEventMode(f.c) }),
        ("fmi3EnterStepMode", |f| unsafe { fmi3EnterStepMode(f.c) }),
        ("fmi3EnterConfigurationMode", |f| unsafe { fmi3EnterConfigurationMode(f.c) }),
        ("fmi3ExitConfigurationMode", |f| unsafe { fmi3ExitConfigurationMode(f.c) }),
        ("fmi3GetClock", |f| unsafe { fmi3GetClock(f.c, null(), 0, null_mut()) }),
        ("fmi3SetClock", |f| unsafe { fmi3SetClock(f.c, null(), 0, null()) }),
        ("fmi3GetIntervalDecimal", |f| unsafe { fmi3GetIntervalDecimal(f.c, null(), 0, null_mut(), null_mut()) }),
        ("fmi3GetIntervalFraction", |f| unsafe {
            fmi3GetIntervalFraction(f.c, null(), 0, null_mut(), null_mut(), null_mut())
        }),
        ("fmi3GetShiftDecimal", |f| unsafe { fmi3GetShiftDecimal(f.c, null(), 0, null_mut()) }),
        ("fmi3GetShiftFraction", |f| unsafe { fmi3GetShiftFraction(f.c, null(), 0, null_mut(), null_mut()) }),
        ("fmi3SetIntervalDecimal", |f| unsafe { fmi3SetIntervalDecimal(f.c, null(), 0, null()) }),
        ("fmi3SetIntervalFraction", |f| unsafe { fmi3SetIntervalFraction(f.c, null(), 0, null(), null()) }),
        ("fmi3SetShiftDecimal", |f| unsafe { fmi3SetShiftDecimal(f.c, null(), 0, null()) }),
        ("fmi3SetShiftFraction", |f| unsafe { fmi3SetShiftFraction(f.c, null(), 0, null(), null()) }),
        ("fmi3EvaluateDiscreteStates", |f| unsafe { fmi3EvaluateDiscreteStates(f.c) }),
        ("fmi3UpdateDiscreteStates", |f| unsafe {
            let (mut a, mut b, mut c, mut d, mut e, mut t) = (0, 0, 0, 0, 0, 0.0);
            fmi3UpdateDiscreteStates(f.c, &mut a, &mut b, &mut c, &mut d, &mut e, &mut t)
        }),
        ("fmi3GetNumberOfVariableDependencies", |f| unsafe {
            let mut n = 0;
            fmi3GetNumberOfVariableDependencies(f.c, f64_vr(Real::AFx), &mut n)
        }),
        ("fmi3GetVariableDependencies", |f| unsafe {
            fmi3GetVariableDependencies(f.c, f64_vr(Real::AFx), null_mut(), null_mut(), null_mut(), null_mut(), 0)
        }),
        ("fmi3GetAdjointDerivative", |f| unsafe {
            let (unknown, known, seed, mut d) = (f64_vr(Real::AFx), f64_vr(Real::BX), 1.0, 0.0);
            fmi3GetAdjointDerivative(f.c, &unknown, 1, &known, 1, &seed, 1, &mut d, 1)
        }),
        ("fmi3EnterContinuousTimeMode", |f| unsafe { fmi3EnterContinuousTimeMode(f.c) }),
        ("fmi3CompletedIntegratorStep", |f| unsafe {
            let (mut a, mut b) = (0, 0);
            fmi3CompletedIntegratorStep(f.c, FMI3_TRUE, &mut a, &mut b)
        }),
        ("fmi3SetTime", |f| unsafe { fmi3SetTime(f.c, 0.0) }),
        ("fmi3SetContinuousStates", |f| unsafe { fmi3SetContinuousStates(f.c, null(), 0) }),
        ("fmi3GetContinuousStateDerivatives", |f| unsafe { fmi3GetContinuousStateDerivatives(f.c, null_mut(), 0) }),
        ("fmi3GetEventIndicators", |f| unsafe { fmi3GetEventIndicators(f.c, null_mut(), 0) }),
        ("fmi3GetContinuousStates", |f| unsafe { fmi3GetContinuousStates(f.c, null_mut(), 0) }),
        ("fmi3GetNominalsOfContinuousStates", |f| unsafe { fmi3GetNominalsOfContinuousStates(f.c, null_mut(), 0) }),
        ("fmi3GetNumberOfEventIndicators", |f| unsafe {
            let mut n = 0;
            fmi3GetNumberOfEventIndicators(f.c, &mut n)
        }),
        ("fmi3GetNumberOfContinuousStates", |f| unsafe {
            let mut n = 0;
            fmi3GetNumberOfContinuousStates(f.c, &mut n)
        }),
        ("fmi3ActivateModelPartition", |f| unsafe { fmi3ActivateModelPartition(f.c, 0, 0.0) }),
    ]
}

#[test]
fn every_function_in_every_state() {
    let mut checked = check_call_order(&table(), &STATES, reach, standard_name, S::StepDiscarded);
    for (name, invoke) in unsupported() {
        for state in STATES {
            let fmu = reach(state);
            let before = fmu.log().len();
            assert_eq!(invoke(&fmu), Fmi3Status::Error, "{name} in {state:?}");
            let log = fmu.log();
            assert_eq!(log.len(), before + 1, "{name}: one log line");
            let (status, category, msg) = &log[before];
            assert_eq!((*status, category.as_str()), (Fmi3Status::Error, "logStatusError"));
            assert!(msg.contains(name) && msg.contains("refused: "), "{name}: {msg}");
            Fmu3::assert_vocabulary(&log);
            checked += 1;
        }
        // And on a NULL instance: fmi3Error, no crash.
        assert_eq!(
            invoke(&Fmu3 { c: null_mut(), sink: Box::new(Sink { lines: Mutex::new(Vec::new()) }) }),
            Fmi3Status::Error
        );
    }
    assert_eq!(checked, (table().len() + unsupported().len()) * STATES.len());
    // Together with GetVersion, FreeInstance and the three Instantiate functions, every
    // function of fmi3Functions.h (75) was called.
    assert_eq!(table().len() + unsupported().len() + 5, 75);
    for state in STATES {
        let fmu = reach(state);
        unsafe { fmi3FreeInstance(fmu.c) };
        std::mem::forget(fmu);
    }
    unsafe { fmi3FreeInstance(null_mut()) };
    assert_eq!(unsafe { fmi3Terminate(null_mut()) }, Fmi3Status::Error);
    assert_eq!(unsafe { CStr::from_ptr(fmi3GetVersion()) }.to_str().unwrap(), "3.0");
}

// ---------------------------------------------------------------- instantiation

#[test]
fn instantiation_refuses_what_the_fmu_does_not_provide_with_a_log_line() {
    let res = resource_path();
    for (name, token, resources, event_mode, why) in [
        ("", INSTANTIATION_TOKEN, res.as_str(), false, "instanceName"),
        ("x", "{00000000-0000-0000-0000-000000000000}", res.as_str(), false, "instantiationToken"),
        ("x", INSTANTIATION_TOKEN, res.as_str(), true, "eventModeUsed"),
        ("x", INSTANTIATION_TOKEN, "", false, "resourcePath"),
        ("x", INSTANTIATION_TOKEN, "/nonexistent/resources/", false, "cannot load the presets"),
    ] {
        let (fmu, log) = Fmu3::try_new(name, token, resources, event_mode);
        assert!(fmu.is_none(), "{why}");
        assert!(log.iter().any(|l| l.0 == Fmi3Status::Error && l.2.contains(why)), "{why}: {log:?}");
        Fmu3::assert_vocabulary(&log);
    }
    // The FMI 2.0 GUID is not the FMI 3.0 instantiation token.
    let (fmu, _) = Fmu3::try_new("x", coupler_draft_gear::variables::GUID, &res, false);
    assert!(fmu.is_none());
    // Model Exchange and Scheduled Execution: NULL and the reason.
    let sink = Sink { lines: Mutex::new(Vec::new()) };
    let env = &sink as *const Sink as *mut c_void;
    let (n, t, r) =
        (CString::new("me").unwrap(), CString::new(INSTANTIATION_TOKEN).unwrap(), CString::new(res).unwrap());
    unsafe {
        let me = fmi3InstantiateModelExchange(n.as_ptr(), t.as_ptr(), r.as_ptr(), 0, 0, env, Some(capture));
        assert!(me.is_null());
        let se = fmi3InstantiateScheduledExecution(
            n.as_ptr(),
            t.as_ptr(),
            r.as_ptr(),
            0,
            0,
            env,
            Some(capture),
            None,
            None,
            None,
        );
        assert!(se.is_null());
        let cs =
            fmi3InstantiateCoSimulation(n.as_ptr(), t.as_ptr(), r.as_ptr(), 0, 0, 0, 0, null(), 0, env, None, None);
        assert!(cs.is_null(), "no logger: refused (silently, there is nobody to tell)");
    }
    let lines = sink.lines.lock().unwrap();
    assert_eq!(lines.len(), 2, "{lines:?}");
    assert!(
        lines[0].2.starts_with("[me] fmi3InstantiateModelExchange refused")
            && lines[0].2.contains("co-simulation only")
    );
    assert!(lines[1].2.contains("Scheduled Execution"));
}

// ---------------------------------------------------------------- values

#[test]
fn value_references_follow_the_fmi3_layout_and_unknown_ones_are_refused() {
    for var in Real::ALL {
        assert_eq!(lookup(f64_vr(var)), Some(Variable::Float64(var)));
        let der = lookup(der_vr(var));
        assert_eq!(der.is_some(), var.info().causality == Causality::Input, "{}", var.info().name);
    }
    for var in Integer::ALL {
        assert_eq!(lookup(value_reference(Variable::Enumeration(var))), Some(Variable::Enumeration(var)));
    }
    assert_eq!(lookup(TIME_VR), Some(Variable::Time));
    let fmu = Fmu3::initialized("vrs", |_| {});
    for vr in [999, 1999, 2999, 3000 + f64_vr(Real::AFx), 4001, u32::MAX] {
        let (status, _) = fmu.get_f64(&[vr]);
        assert_eq!(status, Fmi3Status::Error, "vr {vr}");
        assert!(fmu.last_message().contains(&format!("value reference {vr}")), "{}", fmu.last_message());
    }
    // An enumeration's value reference is not a Float64's, and the other way round.
    let (status, _) = fmu.get_f64(&[enum_vr(Integer::ASystem)]);
    assert_eq!(status, Fmi3Status::Error);
    let mut v = 0i64;
    assert_eq!(unsafe { fmi3GetInt64(fmu.c, &f64_vr(Real::AX), 1, &mut v, 1) }, Fmi3Status::Error);
    // nValues must equal nValueReferences (scalars only).
    let vr = f64_vr(Real::AX);
    let mut two = [0.0; 2];
    assert_eq!(unsafe { fmi3GetFloat64(fmu.c, &vr, 1, two.as_mut_ptr(), 2) }, Fmi3Status::Error);
    assert!(fmu.last_message().contains("nValues"));
    // time is the communication time, and read-only.
    assert_eq!(fmu.do_step(0.0, 0.25), Fmi3Status::Ok);
    assert_eq!(fmu.get_f64(&[TIME_VR]).1[0], 0.25);
    assert_eq!(fmu.set_f64(&[TIME_VR], &[1.0]), Fmi3Status::Error);
}

#[test]
fn enumerations_are_int64_with_their_range_checked() {
    let fmu = Fmu3::new("enums");
    assert_eq!(fmu.set_enum(Integer::BSystem, SystemKind::QKX100_13A.code().into()), Fmi3Status::Ok);
    for bad in [0, SystemKind::ALL.len() as i64 + 1, -1, i64::from(i32::MAX) + 1, i64::MIN] {
        assert_eq!(fmu.set_enum(Integer::ASystem, bad), Fmi3Status::Error, "{bad}");
        assert!(
            fmu.last_message().contains("a.system") && fmu.last_message().contains("QKX100_13A"),
            "{}",
            fmu.last_message()
        );
    }
    assert_eq!(fmu.enter_initialization(None), Fmi3Status::Ok);
    let vrs = [Integer::ASystem, Integer::BSystem].map(enum_vr);
    let mut got = [0i64; 2];
    assert_eq!(unsafe { fmi3GetInt64(fmu.c, vrs.as_ptr(), 2, got.as_mut_ptr(), 2) }, Fmi3Status::Ok);
    assert_eq!(got, [1, 2]);
    // The 13A preset's free angle (9 deg) shows on side b.
    assert!((fmu.get_real(Real::BFreeAngle).to_degrees() - 9.0).abs() < 1e-12);
}

#[test]
fn a_system_file_uri_refused_names_no_fmi2_argument() {
    let fmu = Fmu3::new("uri");
    let vr = value_reference(Variable::String(Str::ASystemFile));
    let uri = CString::new("file://server/share/system.json").unwrap();
    assert_eq!(unsafe { fmi3SetString(fmu.c, &vr, 1, &uri.as_ptr(), 1) }, Fmi3Status::Ok);
    assert_eq!(fmu.enter_initialization(None), Fmi3Status::Error);
    let msg = fmu.last_message();
    assert!(msg.contains("a.systemFile: `file://server/share/system.json`"), "{msg}");
    Fmu3::assert_vocabulary(&fmu.log());
}

// ---------------------------------------------------------------- FMI 2.0 and FMI 3.0 agree

#[test]
fn outputs_equal_the_fmi2_skin_bit_for_bit() {
    for systems in [
        [SystemKind::DFC_E100, SystemKind::DFC_E100],
        [SystemKind::QKX100_13A, SystemKind::QKX100_13A],
        [SystemKind::DFC_E100, SystemKind::QKX100_13A],
        [SystemKind::QKX100_13A, SystemKind::Rigid],
    ] {
        let fmu3 = Fmu3::initialized("three", |f| {
            assert_eq!(f.set_enum(Integer::ASystem, systems[0].code().into()), Fmi3Status::Ok);
            assert_eq!(f.set_enum(Integer::BSystem, systems[1].code().into()), Fmi3Status::Ok);
        });
        let fmu2 = Fmu::initialized("two", |f| {
            f.set_integer(Integer::ASystem, systems[0].code());
            f.set_integer(Integer::BSystem, systems[1].code());
        });
        let (three, two) = (run(&fmu3, 0.0, 2000), run(&fmu2, 0.0, 2000));
        assert_eq!(three.len(), two.len());
        assert!(three == two, "{systems:?}: the FMI 3.0 outputs differ from the FMI 2.0 ones");
        assert!(three.iter().any(|&b| f64::from_bits(b).abs() > 1e5), "{systems:?}: real loads");
    }
}

#[test]
fn input_derivatives_extrapolate_like_fmi2_set_real_input_derivatives() {
    // b closes in at 0.5 m/s over ONE step of 0.13 s: the energy integrated along the ramp.
    let (x0, speed, h) = (-17.312 + 0.005, 0.5, 0.13);
    let fmu3 = Fmu3::initialized("der", |f| {
        f.set_reals(&[Real::BX, Real::BVx], &[x0, speed]);
    });
    assert_eq!(fmu3.set_f64(&[der_vr(Real::BX)], &[speed]), Fmi3Status::Ok);
    // Setting the input again keeps its derivative (a variable of its own in FMI 3.0).
    assert_eq!(fmu3.set_reals(&[Real::BX], &[x0]), Fmi3Status::Ok);
    assert_eq!(fmu3.get_f64(&[der_vr(Real::BX)]).1[0], speed);
    assert_eq!(fmu3.do_step(0.0, h), Fmi3Status::Ok);
    let fmu2 = Fmu::initialized("der2", |f| {
        f.set_reals(&[Real::BX, Real::BVx], &[x0, speed]);
    });
    assert_eq!(fmu2.set_input_derivative(Real::BX, speed), Fmi2Status::Ok);
    assert_eq!(fmu2.do_step(0.0, h), Fmi2Status::Ok);
    let energy = fmu3.get_real(Real::CouplerDissipatedEnergy);
    assert_eq!(energy.to_bits(), fmu2.get_real(Real::CouplerDissipatedEnergy).to_bits());
    assert!(energy > 100.0, "{energy} J");
    // The input moved along its derivative to the end of the step.
    assert_eq!(fmu3.get_real(Real::BX).to_bits(), fmu2.get_real(Real::BX).to_bits());
}

#[test]
fn directional_and_output_derivatives_equal_the_fmi2_skin() {
    let setup_inputs = [(Real::BX, -17.312 + 0.03), (Real::BVx, 0.02), (Real::BYaw, 0.002), (Real::BWz, 0.001)];
    let fmu3 = Fmu3::initialized("jac3", |f| {
        f.set_enum(Integer::ASystem, SystemKind::QKX100_13A.code().into());
        f.set_enum(Integer::BSystem, SystemKind::QKX100_13A.code().into());
    });
    let fmu2 = Fmu::initialized("jac2", |f| {
        f.set_integer(Integer::ASystem, SystemKind::QKX100_13A.code());
        f.set_integer(Integer::BSystem, SystemKind::QKX100_13A.code());
    });
    for (v, x) in setup_inputs {
        fmu3.set_reals(&[v], &[x]);
        fmu2.set_real(v, x);
    }
    fmu3.do_step(0.0, 1e-3);
    fmu2.do_step(0.0, 1e-3);
    let outs = outputs();
    let (out3, out2): (Vec<u32>, Vec<u32>) = outs.iter().map(|&v| (f64_vr(v), v.info().vr)).unzip();
    let known3: Vec<u32> = INPUTS.iter().map(|&v| f64_vr(v)).collect();
    let known2: Vec<u32> = INPUTS.iter().map(|v| v.info().vr).collect();
    let mut rng = Rng::new(3);
    for _ in 0..6 {
        let seed: Vec<f64> = (0..24).map(|_| rng.uniform(-1.0, 1.0)).collect();
        let (mut d3, mut d2) = (vec![0.0; outs.len()], vec![0.0; outs.len()]);
        let s3 = unsafe {
            fmi3GetDirectionalDerivative(
                fmu3.c,
                out3.as_ptr(),
                out3.len(),
                known3.as_ptr(),
                24,
                seed.as_ptr(),
                24,
                d3.as_mut_ptr(),
                d3.len(),
            )
        };
        let s2 = unsafe {
            fmi2::fmi2GetDirectionalDerivative(
                fmu2.c,
                out2.as_ptr(),
                out2.len(),
                known2.as_ptr(),
                24,
                seed.as_ptr(),
                d2.as_mut_ptr(),
            )
        };
        assert_eq!((s3, s2), (Fmi3Status::Ok, Fmi2Status::Ok), "{:?}", fmu3.log());
        assert_eq!(d3, d2);
        assert!(d3.iter().any(|d| d.abs() > 1.0));
    }
    // Output derivatives along the input derivatives (der(u) in FMI 3.0).
    let rates = [0.02, 0.5, 0.001, -0.02];
    for ((v, _), r) in setup_inputs.iter().zip(rates) {
        assert_eq!(fmu3.set_input_derivative(*v, r), Fmi3Status::Ok);
        assert_eq!(fmu2.set_input_derivative(*v, r), Fmi2Status::Ok);
    }
    let orders = vec![1; outs.len()];
    let (mut y3, mut y2) = (vec![0.0; outs.len()], vec![0.0; outs.len()]);
    let s3 = unsafe {
        fmi3GetOutputDerivatives(fmu3.c, out3.as_ptr(), out3.len(), orders.as_ptr(), y3.as_mut_ptr(), y3.len())
    };
    let s2 = unsafe {
        fmi2::fmi2GetRealOutputDerivatives(fmu2.c, out2.as_ptr(), out2.len(), orders.as_ptr(), y2.as_mut_ptr())
    };
    assert_eq!((s3, s2), (Fmi3Status::Ok, Fmi2Status::Ok));
    assert_eq!(y3, y2);
    assert!(y3.iter().any(|d| d.abs() > 1.0));
    // Order 2 is refused (maxOutputDerivativeOrder = 1); a known that is not an input too.
    let two = [2];
    assert_eq!(
        unsafe { fmi3GetOutputDerivatives(fmu3.c, out3.as_ptr(), 1, two.as_ptr(), y3.as_mut_ptr(), 1) },
        Fmi3Status::Error
    );
    let (unknown, known, seed, mut d) = (f64_vr(Real::AFx), f64_vr(Real::CouplerLength), 1.0, 0.0);
    assert_eq!(
        unsafe { fmi3GetDirectionalDerivative(fmu3.c, &unknown, 1, &known, 1, &seed, 1, &mut d, 1) },
        Fmi3Status::Error
    );
}

// ---------------------------------------------------------------- steps, errors, panics

#[test]
fn a_discarded_step_stays_in_step_mode_and_reports_the_time_reached() {
    let fmu = Fmu3::initialized("discard", |_| {});
    assert_eq!(fmu.do_step(0.0, 0.01), Fmi3Status::Ok);
    assert_eq!(fmu.set_reals(&[Real::BX], &[-30.0]), Fmi3Status::Ok);
    let (mut e, mut t, mut r, mut last) = (0, 0, 0, f64::NAN);
    let status = unsafe { fmi3DoStep(fmu.c, 0.01, 0.01, FMI3_FALSE, &mut e, &mut t, &mut r, &mut last) };
    assert_eq!(status, Fmi3Status::Discard);
    assert_eq!(last, 0.01, "lastSuccessfulTime: the step did not advance");
    let log = fmu.log();
    let line = log.last().unwrap();
    // Logged as a Warning (shown by libcosim by default), in the Discard category.
    assert_eq!((line.0, line.1.as_str()), (Fmi3Status::Warning, "logStatusDiscard"));
    assert!(line.2.contains("impossible geometry"), "{line:?}");
    // Other inputs, the same communication point: the step goes through.
    assert_eq!(fmu.set_reals(&[Real::BX], &[-17.3]), Fmi3Status::Ok);
    assert_eq!(fmu.do_step(0.01, 0.01), Fmi3Status::Ok);
    // NULL output arguments of fmi3DoStep are refused before the step.
    let status = unsafe { fmi3DoStep(fmu.c, 0.02, 0.01, FMI3_FALSE, null_mut(), &mut t, &mut r, &mut last) };
    assert_eq!(status, Fmi3Status::Error);
    assert!(fmu.last_message().contains("eventHandlingNeeded"));
}
