//! The Friction draft-gear law through the exported C functions: the outputs equal the core's,
//! an FMU state taken mid-cycle replays bit-identically (restored and deserialized), the
//! parameters are checked, and a step with extrapolated inputs follows the path.

mod common;

use common::*;
use coupler_draft_gear::choices::SystemKind;
use coupler_draft_gear::fmi2::exports::*;
use coupler_draft_gear::fmi2::types::*;
use coupler_draft_gear::physics::*;
use coupler_draft_gear::variables::{Integer, Real};
use std::ptr::null_mut;

const B_X0_M: f64 = -17.312;

/// A load, partial unload, reload cycle through the slack into draft: b's x offset at t.
fn offset_m(t: f64) -> f64 {
    0.07 * (1.5 * t).sin() + 0.012 * (7.0 * t).sin()
}

fn friction_setup(f: &Fmu) {
    assert_eq!(f.set_integer(Integer::CouplerDraftGearModel, DraftGearModel::Friction.code()), Fmi2Status::Ok);
    assert_eq!(f.set_integer(Integer::BSystem, SystemKind::QKX100_13A.code()), Fmi2Status::Ok);
    assert_eq!(f.set_real(Real::AGearStickStiffness, 2e9), Fmi2Status::Ok);
    assert_eq!(f.set_real(Real::BGearStickStiffness, 1.5e9), Fmi2Status::Ok);
}

/// n held steps of 1 ms from t0; the outputs read before each step.
fn run(fmu: &Fmu, t0: f64, n: usize) -> Vec<Vec<f64>> {
    let outs = outputs();
    (0..n)
        .map(|k| {
            let t = t0 + k as f64 * 1e-3;
            assert_eq!(fmu.set_real(Real::BX, B_X0_M + offset_m(t)), Fmi2Status::Ok);
            let (status, v) = fmu.get_reals(&outs);
            assert_eq!(status, Fmi2Status::Ok, "{:?}", fmu.log());
            assert_eq!(fmu.do_step(t, 1e-3), Fmi2Status::Ok, "{:?}", fmu.log());
            v
        })
        .collect()
}

fn core_connection() -> Connection {
    let mut params =
        ConnectionParams::new(Preset::builtin("DFC_E100").unwrap(), Preset::builtin("QKX100_13A").unwrap());
    params.draft_gear_model = DraftGearModel::Friction;
    for (side, k) in params.sides.iter_mut().zip([2e9, 1.5e9]) {
        side.system.draft_gear.as_mut().unwrap().gear_stick_stiffness_n_per_m = k;
    }
    Connection::new(params).unwrap()
}

#[test]
fn outputs_equal_the_core_and_the_energy_never_decreases() {
    let fmu = Fmu::initialized("friction-core", friction_setup);
    let connection = core_connection();
    let body = |t: f64| {
        let mut b = BodyState::default();
        b.position.x = B_X0_M + offset_m(t);
        b
    };
    let a = BodyState::default();
    let mut state = connection.initial_state(&a, &body(0.0)).unwrap();
    let rows = run(&fmu, 0.0, 5000);
    let outs = outputs();
    let force = outs.iter().position(|&v| v == Real::CouplerForce).unwrap();
    let energy = outs.iter().position(|&v| v == Real::CouplerDissipatedEnergy).unwrap();
    let (mut buff, mut draft, mut last_energy) = (false, false, 0.0);
    for (k, row) in rows.iter().enumerate() {
        let b = body(k as f64 * 1e-3);
        let loads = connection.loads(&state, &a, &b).unwrap();
        assert_eq!(row[force], loads.coupler_force_n, "step {k}");
        assert_eq!(row[energy], state.dissipated_energy_j, "step {k}");
        assert!(row[energy] >= last_energy);
        last_energy = row[energy];
        buff |= loads.coupler_force_n > 500e3;
        draft |= loads.coupler_force_n < -500e3;
        connection.step_held(&mut state, &a, &b, 1e-3).unwrap();
    }
    assert!(buff && draft && last_energy > 1e3, "the cycle should load both ways: {last_energy} J");
}

#[test]
fn a_state_taken_mid_cycle_replays_bit_identically() {
    let fmu = Fmu::initialized("friction-state", friction_setup);
    run(&fmu, 0.0, 1300);
    let mut s = null_mut();
    assert_eq!(unsafe { fmi2GetFMUstate(fmu.c, &mut s) }, Fmi2Status::Ok);
    let mut n = 0usize;
    assert_eq!(unsafe { fmi2SerializedFMUstateSize(fmu.c, s, &mut n) }, Fmi2Status::Ok);
    let mut bytes = vec![0 as Fmi2Byte; n];
    assert_eq!(unsafe { fmi2SerializeFMUstate(fmu.c, s, bytes.as_mut_ptr(), n) }, Fmi2Status::Ok);
    let first = run(&fmu, 1.3, 2000);
    assert_eq!(unsafe { fmi2SetFMUstate(fmu.c, s) }, Fmi2Status::Ok);
    let again = run(&fmu, 1.3, 2000);
    unsafe { fmi2FreeFMUstate(fmu.c, &mut s) };
    let bits = |rows: &[Vec<f64>]| rows.iter().flatten().map(|v| v.to_bits()).collect::<Vec<u64>>();
    assert_eq!(bits(&first), bits(&again));
    // A fresh instance from the serialized bytes continues identically too.
    let other = Fmu::new("friction-deserialized");
    let mut d = null_mut();
    assert_eq!(unsafe { fmi2DeSerializeFMUstate(other.c, bytes.as_ptr(), n, &mut d) }, Fmi2Status::Ok);
    assert_eq!(unsafe { fmi2SetFMUstate(other.c, d) }, Fmi2Status::Ok);
    unsafe { fmi2FreeFMUstate(other.c, &mut d) };
    assert_eq!(bits(&first), bits(&run(&other, 1.3, 2000)));
    // Taken mid-cycle: the gear was loaded when the state was taken.
    let force = outputs().iter().position(|&v| v == Real::CouplerForce).unwrap();
    assert!(first[0][force].abs() > 100e3, "{}", first[0][force]);
}

#[test]
fn bad_friction_parameters_are_refused_with_a_reason() {
    let fmu = Fmu::new("friction-params");
    assert_eq!(fmu.set_real(Real::AGearStickStiffness, 0.0), Fmi2Status::Error);
    assert!(fmu.last_message().contains("a.gearStickStiffness"), "{}", fmu.last_message());
    assert_eq!(
        fmu.set_integer(Integer::CouplerDraftGearModel, DraftGearModel::ALL.len() as i32 + 1),
        Fmi2Status::Error
    );
    assert!(fmu.last_message().contains("VelocityBand"), "{}", fmu.last_message());
    // A stick line flatter than the preload ramps: refused when the connection is built.
    assert_eq!(unsafe { fmi2SetupExperiment(fmu.c, 0, 0.0, 0.0, 0, 0.0) }, Fmi2Status::Ok);
    assert_eq!(fmu.set_integer(Integer::CouplerDraftGearModel, DraftGearModel::Friction.code()), Fmi2Status::Ok);
    assert_eq!(fmu.set_real(Real::AGearStickStiffness, 1e8), Fmi2Status::Ok);
    assert_eq!(unsafe { fmi2EnterInitializationMode(fmu.c) }, Fmi2Status::Error);
    assert!(fmu.last_message().contains("preloadRampStiffness"), "{}", fmu.last_message());
}

#[test]
fn an_interpolating_step_follows_the_path_like_small_held_steps() {
    // b approaches at 0.1 m/s for 0.6 s (into buff beyond the slack), then recedes for 0.3 s:
    // once in 100 ms steps with the input derivative set, once in 1 ms held steps.
    let speed = |t: f64| if t < 0.6 { 0.1 } else { -0.1 };
    let interpolating = Fmu::initialized("friction-interpolating", friction_setup);
    let held = Fmu::initialized("friction-held", friction_setup);
    let order = 1;
    let vr = Real::BX.info().vr;
    let mut x = B_X0_M;
    for k in 0..9 {
        let t = k as f64 * 0.1;
        let v = speed(t + 1e-9);
        assert_eq!(interpolating.set_real(Real::BX, x), Fmi2Status::Ok);
        assert_eq!(unsafe { fmi2SetRealInputDerivatives(interpolating.c, &vr, 1, &order, &v) }, Fmi2Status::Ok);
        assert_eq!(interpolating.do_step(t, 0.1), Fmi2Status::Ok, "{:?}", interpolating.log());
        for j in 0..100 {
            assert_eq!(held.set_real(Real::BX, x + v * (j + 1) as f64 * 1e-3), Fmi2Status::Ok);
            assert_eq!(held.do_step(t + j as f64 * 1e-3, 1e-3), Fmi2Status::Ok);
        }
        x += v * 0.1;
        assert_eq!(interpolating.set_real(Real::BX, x), Fmi2Status::Ok);
        let [fi, fh] = [&interpolating, &held].map(|f| f.get_real(Real::CouplerForce));
        assert!((fi - fh).abs() <= 1e-6 * fh.abs().max(1.0), "t={t}: {fi} vs {fh}");
        let [ei, eh] = [&interpolating, &held].map(|f| f.get_real(Real::CouplerDissipatedEnergy));
        assert!((ei - eh).abs() <= 1e-6 * eh.abs().max(1.0), "t={t}: {ei} vs {eh}");
    }
    assert!(held.get_real(Real::CouplerDissipatedEnergy) > 1e3);
}

/// A held step commits the gear from the response the outputs were computed from (not
/// evaluating the law again). Bit for bit the same as the law advanced from its state at every
/// step (the core reference below): every output read before each step and the committed
/// state, whether the master reads the outputs before the step, not at all, or reads them and
/// then sets another input value (the cached response must then be dropped), and while an
/// input stays the same for several steps.
#[test]
fn held_steps_commit_bit_identically_however_the_outputs_are_read() {
    use coupler_draft_gear::coupler::bindings::{loads_output, state_output, RealBinding, REAL_BINDINGS};
    let [reader, blind, changer] =
        ["friction-reader", "friction-blind", "friction-changer"].map(|n| Fmu::initialized(n, friction_setup));
    let connection = core_connection();
    let a = BodyState::default();
    let body = |x: f64| {
        let mut b = BodyState::default();
        b.position.x = x;
        b
    };
    let outs = outputs();
    let force = outs.iter().position(|&v| v == Real::CouplerForce).unwrap();
    let mut reference = connection.initial_state(&a, &body(B_X0_M + offset_m(0.0))).unwrap();
    let (mut loading_steps, mut changed) = (0, 0);
    for k in 0..4000 {
        let t = k as f64 * 1e-3;
        // Each value held for three steps.
        let x = B_X0_M + offset_m((k / 3) as f64 * 3e-3);
        // The reference: the outputs from the committed state, then the gear advanced from it
        // (its law evaluated again) and the friction pairs committed.
        let loads = connection.loads(&reference, &a, &body(x)).unwrap();
        let want: Vec<u64> = outs
            .iter()
            .map(|&v| match REAL_BINDINGS[v as usize] {
                RealBinding::Loads(i) => loads_output(i, &loads),
                RealBinding::State(i) => state_output(i, &reference),
                other => panic!("{other:?} is not an output"),
            })
            .map(f64::to_bits)
            .collect();
        let energy = reference.dissipated_energy_j;
        connection.advance_gear(&mut reference, loads.gear_compression_m);
        connection.commit_friction_pairs(&mut reference, &loads, connection.integrated_power_w(&loads) * 1e-3);
        loading_steps += usize::from(reference.dissipated_energy_j > energy);

        assert_eq!(reader.set_real(Real::BX, x), Fmi2Status::Ok);
        let (status, read) = reader.get_reals(&outs);
        assert_eq!(status, Fmi2Status::Ok);
        assert_eq!(blind.set_real(Real::BX, x), Fmi2Status::Ok);
        assert_eq!(changer.set_real(Real::BX, x - 0.01), Fmi2Status::Ok);
        let (status, other) = changer.get_reals(&outs);
        assert_eq!(status, Fmi2Status::Ok);
        assert_eq!(changer.set_real(Real::BX, x), Fmi2Status::Ok);
        for f in [&reader, &blind, &changer] {
            assert_eq!(f.do_step(t, 1e-3), Fmi2Status::Ok, "{:?}", f.log());
        }
        assert_eq!(read.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), want, "step {k}");
        changed += usize::from(other[force] != read[force]);
        for f in [&reader, &blind, &changer] {
            let e = f.get_real(Real::CouplerDissipatedEnergy);
            assert_eq!(e.to_bits(), reference.dissipated_energy_j.to_bits(), "step {k}");
        }
        if k % 500 == 499 {
            let bytes = serialized(&reader);
            assert!(bytes == serialized(&blind) && bytes == serialized(&changer), "step {k}");
        }
    }
    assert!(loading_steps > 500 && reference.dissipated_energy_j > 1e3, "{loading_steps} loading steps, {reference:?}");
    assert!(changed > 3000, "the other input value loads differently: {changed} steps");
}
