//! What masters written elsewhere do (docs/model.md §6): write back every declared start
//! value, read outputs during initialization with all inputs 0 (libcosim), set choices as
//! Integers, run several instances; and what they must get back.

mod common;

use common::*;
use coupler_draft_gear::choices::{FrictionModel, Kinematics, SystemKind};
use coupler_draft_gear::fmi2::exports::*;
use coupler_draft_gear::fmi2::types::*;
use coupler_draft_gear::fmi2::MODEL_DESCRIPTION_XML;
use coupler_draft_gear::variables::{Causality, Integer, Real, Str, INTEGER_INFO, REAL_INFO, STR_INFO};
use std::ffi::CString;

/// Sets every variable that declares a start value to it, as some masters do.
fn write_back_every_start_value(fmu: &Fmu) {
    for v in REAL_INFO.iter().filter(|v| matches!(v.causality, Causality::Input | Causality::Parameter)) {
        assert_eq!(unsafe { fmi2SetReal(fmu.c, &v.vr, 1, &v.start) }, Fmi2Status::Ok, "{}", v.name);
    }
    for v in INTEGER_INFO.iter() {
        assert_eq!(unsafe { fmi2SetInteger(fmu.c, &v.vr, 1, &v.start) }, Fmi2Status::Ok, "{}", v.name);
    }
    for v in STR_INFO.iter() {
        let text = CString::new(v.start).unwrap();
        let p = text.as_ptr();
        assert_eq!(unsafe { fmi2SetString(fmu.c, &v.vr, 1, &p) }, Fmi2Status::Ok, "{}", v.name);
    }
}

#[test]
fn writing_back_every_start_value_changes_nothing() {
    let fmu = Fmu::new("writes-back");
    write_back_every_start_value(&fmu);
    assert_eq!(fmu.set_integer(Integer::ASystem, SystemKind::QKX100_13A.code()), Fmi2Status::Ok);
    assert_eq!(unsafe { fmi2EnterInitializationMode(fmu.c) }, Fmi2Status::Ok);
    // 13A on a: its free angle is the preset's 9 deg (resources/presets/QKX100_13A.json), not
    // the DFC-E100 3.5 deg a start value would carry; b stays DFC-E100.
    assert!((fmu.get_real(Real::AFreeAngle).to_degrees() - 9.0).abs() < 1e-12);
    assert!((fmu.get_real(Real::BFreeAngle).to_degrees() - 3.5).abs() < 1e-12);
    // 13A has a stop, no shoulder: no maximum angle; it has a friction pair, DFC-E100 none.
    assert_eq!(fmu.get_real(Real::AMaxAngle), 0.0);
    assert!((fmu.get_real(Real::BMaxAngle).to_degrees() - 19.0).abs() < 1e-12);
    assert!(fmu.get_real(Real::AFrictionCoefficient) > 0.0);
    assert_eq!(fmu.get_real(Real::BFrictionCoefficient), 0.0);
}

#[test]
fn the_xml_declares_choices_as_integers_and_values_in_effect_as_calculated_parameters() {
    let xml = MODEL_DESCRIPTION_XML;
    assert!(!xml.contains("<Enumeration") && !xml.contains("declaredType"), "libcosim ignores Enumerations");
    let variable = |name: &str| {
        let at = xml.find(&format!("name=\"{name}\"")).unwrap_or_else(|| panic!("{name} missing"));
        &xml[at..at + xml[at..].find("</ScalarVariable>").unwrap()]
    };
    let system = variable("a.system");
    let range = |n: usize, start: i32| format!("<Integer min=\"1\" max=\"{n}\" start=\"{start}\"/>");
    assert!(system.contains(&range(SystemKind::ALL.len(), SystemKind::default().code())), "{system}");
    for kind in SystemKind::ALL {
        assert!(system.contains(&format!("{} = {} (", kind.code(), kind.name())), "{system}");
    }
    assert!(variable("b.frictionModel").contains(&range(FrictionModel::ALL.len(), FrictionModel::default().code())));
    assert!(variable("coupler.kinematics").contains(&range(Kinematics::ALL.len(), Kinematics::default().code())));
    let free = variable("a.freeAngle");
    assert!(free.contains("causality=\"calculatedParameter\" variability=\"fixed\" initial=\"calculated\""), "{free}");
    assert!(!free.contains("start="), "{free}");
    let over = variable("a.override.freeAngle");
    assert!(over.contains("causality=\"parameter\"") && over.contains("start=\"-1.0\""), "{over}");
    // FMI 2.0: every calculatedParameter is an InitialUnknown.
    let initial = &xml[xml.find("<InitialUnknowns>").unwrap()..xml.find("</InitialUnknowns>").unwrap()];
    let index = |name: &str| xml[..xml.find(&format!("name=\"{name}\"")).unwrap()].matches("<ScalarVariable").count();
    for v in REAL_INFO.iter().filter(|v| v.causality == Causality::CalculatedParameter) {
        assert!(
            initial.contains(&format!("<Unknown index=\"{}\"/>", index(v.name))),
            "{} not an InitialUnknown",
            v.name
        );
    }
}

#[test]
fn outputs_are_readable_with_a_warning_in_initialization_with_all_inputs_zero() {
    // libcosim: the connected inputs are 0 when it reads the outputs right after
    // fmi2EnterInitializationMode: both pivots then nearly coincide.
    let fmu = Fmu::new("libcosim");
    assert_eq!(unsafe { fmi2SetupExperiment(fmu.c, 0, 0.0, 0.0, 0, 0.0) }, Fmi2Status::Ok);
    assert_eq!(fmu.set_reals(&INPUTS, &[0.0; 24]), Fmi2Status::Ok);
    assert_eq!(unsafe { fmi2EnterInitializationMode(fmu.c) }, Fmi2Status::Ok);
    let (status, values) = fmu.get_reals(&outputs());
    assert_eq!(status, Fmi2Status::Warning);
    assert!(values.iter().all(|&v| v == 0.0), "{values:?}");
    let last = fmu.log().last().cloned().unwrap();
    assert_eq!((last.0, last.1.as_str()), (Fmi2Status::Warning, "logStatusWarning"));
    assert!(last.2.contains("impossible geometry") && last.2.contains("pivot distance"), "{}", last.2);
    // The directional derivative likewise.
    let (unknown, known, seed) = (Real::CouplerForce.info().vr, Real::BX.info().vr, 1.0);
    let mut d = f64::NAN;
    assert_eq!(
        unsafe { fmi2GetDirectionalDerivative(fmu.c, &unknown, 1, &known, 1, &seed, &mut d) },
        Fmi2Status::Warning
    );
    assert_eq!(d, 0.0);
    // Once the inputs describe the coupled pair, the outputs are Ok again, and initialization
    // completes.
    assert_eq!(fmu.set_real(Real::BX, -17.312), Fmi2Status::Ok);
    assert_eq!(fmu.get_reals(&outputs()).0, Fmi2Status::Ok);
    assert_eq!(unsafe { fmi2ExitInitializationMode(fmu.c) }, Fmi2Status::Ok);
}

#[test]
fn inputs_impossible_when_initialization_ends_are_provisional_until_the_first_step() {
    // Upstream FMUs that report their states only after their own initialization: the master
    // ends the coupler's initialization with both bodies at the origin.
    let starts: Vec<f64> = INPUTS.iter().map(|v| v.info().start).collect();
    let late = Fmu::new("late");
    assert_eq!(late.enter_initialization(None), Fmi2Status::Ok);
    assert_eq!(late.set_reals(&INPUTS, &[0.0; 24]), Fmi2Status::Ok);
    assert_eq!(late.exit_initialization(), Fmi2Status::Warning);
    let last = late.log().last().cloned().unwrap();
    assert_eq!((last.0, last.1.as_str()), (Fmi2Status::Warning, "logStatusWarning"));
    assert!(last.2.starts_with("[late] fmi2ExitInitializationMode: impossible geometry"), "{}", last.2);
    assert!(last.2.contains("provisional"), "{}", last.2);
    // Before the first step the outputs stay finite (zero), with the warning.
    let (status, values) = late.get_reals(&outputs());
    assert_eq!(status, Fmi2Status::Warning);
    assert!(values.iter().all(|&v| v == 0.0), "{values:?}");
    // The first step judges the inputs it then has: still impossible, it is discarded.
    let stuck = Fmu::new("stuck");
    assert_eq!(stuck.enter_initialization(None), Fmi2Status::Ok);
    assert_eq!(stuck.set_reals(&INPUTS, &[0.0; 24]), Fmi2Status::Ok);
    assert_eq!(stuck.exit_initialization(), Fmi2Status::Warning);
    assert_eq!(stuck.do_step(0.0, 1e-3), Fmi2Status::Discard);
    // Once the master has set them, the state is committed at these inputs, as if
    // initialization had ended there: the same numbers as an instance initialized normally.
    assert_eq!(late.set_reals(&INPUTS, &starts), Fmi2Status::Ok);
    let normal = Fmu::initialized("normal", |_| {});
    let bx = starts[INPUTS.iter().position(|&v| v == Real::BX).unwrap()];
    for k in 0..3 {
        let (late_out, normal_out) = (late.get_reals(&outputs()), normal.get_reals(&outputs()));
        assert_eq!(late_out.0, Fmi2Status::Ok);
        assert_eq!(late_out, normal_out);
        let t = k as f64 * 1e-3;
        for fmu in [&late, &normal] {
            // The first step at the inputs of the end of initialization, then into buff.
            assert_eq!(fmu.set_real(Real::BX, bx + 0.02 * k as f64), Fmi2Status::Ok);
            assert_eq!(fmu.do_step(t, 1e-3), Fmi2Status::Ok);
        }
    }
    assert_eq!(late.get_reals(&outputs()), normal.get_reals(&outputs()));
}

#[test]
fn impossible_geometry_in_step_mode_is_discard_everywhere_and_always_logged() {
    let fmu = Fmu::initialized("stepping", |_| {});
    // Every category off: the reason must reach the logger anyway.
    assert_eq!(unsafe { fmi2SetDebugLogging(fmu.c, 0, 0, std::ptr::null()) }, Fmi2Status::Ok);
    assert_eq!(fmu.set_real(Real::BX, -100.0), Fmi2Status::Ok);
    let n0 = fmu.log().len();
    assert_eq!(fmu.get_reals(&[Real::CouplerForce]).0, Fmi2Status::Discard);
    let (unknown, known, seed) = (Real::CouplerForce.info().vr, Real::BX.info().vr, 1.0);
    let mut d = 0.0;
    assert_eq!(
        unsafe { fmi2GetDirectionalDerivative(fmu.c, &unknown, 1, &known, 1, &seed, &mut d) },
        Fmi2Status::Discard
    );
    assert_eq!(fmu.do_step(0.0, 1e-3), Fmi2Status::Discard);
    let log = fmu.log();
    assert_eq!(log.len(), n0 + 3, "one line per refused call: {log:?}");
    for (line, call) in log[n0..].iter().zip(["fmi2GetReal", "fmi2GetDirectionalDerivative", "fmi2DoStep"]) {
        // Logged as a Warning (shown by libcosim by default), in the Discard category.
        assert_eq!((line.0, line.1.as_str()), (Fmi2Status::Warning, "logStatusDiscard"));
        assert!(line.2.contains(call) && line.2.contains("impossible geometry"), "{line:?}");
    }
    let mut status = Fmi2Status::Ok;
    assert_eq!(unsafe { fmi2GetStatus(fmu.c, FMI2_DO_STEP_STATUS, &mut status) }, Fmi2Status::Ok);
    assert_eq!(status, Fmi2Status::Discard);
    // Parameters and inputs stay readable.
    assert_eq!(fmu.get_reals(&[Real::BX, Real::CouplerLength]).1, vec![-100.0, 1.66]);
}

#[test]
fn every_log_line_names_the_instance() {
    let fmu = Fmu::initialized("car 7 front", |_| {});
    let cat = CString::new("logCalls").unwrap();
    assert_eq!(unsafe { fmi2SetDebugLogging(fmu.c, 1, 1, &cat.as_ptr()) }, Fmi2Status::Ok);
    fmu.do_step(0.0, 1e-3);
    fmu.set_integer(Integer::ASystem, 9);
    fmu.set_real(Real::BX, -100.0);
    fmu.get_reals(&[Real::AFx]);
    unsafe { fmi2ExitInitializationMode(fmu.c) };
    let vr = Str::ASystemFile.info().vr;
    let mut s: Fmi2String = std::ptr::null();
    unsafe { fmi2GetString(fmu.c, &vr, 1, &mut s) };
    let log = fmu.log();
    assert!(log.len() >= 8, "{log:?}");
    for (status, _, message) in &log {
        assert!(message.starts_with("[car 7 front] "), "{status:?} {message}");
    }
    // Also the lines of a failed instantiation.
    let (none, log) = Fmu::try_new("lost", "{bad guid}", &resource_uri(), FMI2_COSIMULATION);
    assert!(none.is_none());
    assert!(log[0].2.starts_with("[lost] fmi2Instantiate: GUID"), "{log:?}");
}
