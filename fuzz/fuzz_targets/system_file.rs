//! The system-file (preset) parser: any text is accepted or refused with an error naming the
//! file, the field and the reason, never a panic; a system it accepts builds a connection whose loads are
//! finite in ordinary states (docs/model.md §6: bad input gets a clear error, never a silent
//! wrong number), or, in draft with the rod turned past the default ThroughGear shoulder's
//! reach, refused as ShoulderInDraft (docs/model.md §3.4) with its message.
#![no_main]

use coupler_draft_gear::physics::{BodyState, Connection, ConnectionParams, ConnectionState, GeometryError, Preset};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|text: &str| {
    match Preset::from_json("fuzz.json", text) {
        // The field may be the empty string: a JSON key "" is an unknown field named "".
        Err(e) => assert!(e.file == "fuzz.json" && !e.reason.is_empty(), "{e:?}"),
        Ok(preset) => {
            let rigid = Preset::builtin("Rigid").expect("built-in preset");
            for params in [ConnectionParams::symmetric(&preset), ConnectionParams::new(preset.clone(), rigid)] {
                let connection = Connection::new(params).expect("default geometry is valid");
                let a = BodyState::default();
                // b behind a at the slack centre, then in buff and in draft, moving and angled.
                for (dx, vx, yaw) in [(0.0, 0.0, 0.0), (0.05, 0.3, 0.02), (-0.04, -0.2, -0.05), (0.3, 1.0, 0.03)] {
                    let mut b = BodyState::default();
                    b.position.x = -17.312 + dx;
                    b.velocity.x = vx;
                    b.yaw = yaw;
                    let loads = match connection.loads(&ConnectionState::default(), &a, &b) {
                        Ok(loads) => loads,
                        // A fuzzed arm or free angle can put a draft state past the shoulder's
                        // reach: the documented refusal, with a message.
                        Err(e @ GeometryError::ShoulderInDraft { .. }) if dx < 0.0 => {
                            assert!(!e.to_string().is_empty());
                            continue;
                        }
                        Err(e) => panic!("possible geometry refused: {e:?}"),
                    };
                    let finite =
                        loads.force_n.iter().chain(loads.moment_nm.iter()).all(|v| v.iter().all(|c| c.is_finite()));
                    assert!(
                        finite && loads.dissipated_power_w.is_finite(),
                        "non-finite loads for an accepted file: {loads:?}"
                    );
                }
            }
        }
    }
});
