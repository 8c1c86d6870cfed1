//! Reference values from the physics core for the fmpy tests: reads one line per
//! communication step, "h b.x b.vx b.yaw b.wz" (body a at rest at the origin), steps the core
//! with the inputs held, and prints coupler.force, a.Fx, a.Mz and coupler.dissipatedEnergy
//! after each step.
//!
//! usage: cargo run --release --example core_trace -- SYSTEM_A SYSTEM_B < steps.txt

use coupler_draft_gear::physics::{BodyState, Connection, ConnectionParams, Preset};
use nalgebra::Vector3;
use std::io::{BufRead, Write};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let preset = |i: usize| Preset::builtin(args.get(i).map(String::as_str).unwrap_or("DFC_E100")).expect("preset");
    let connection = Connection::new(ConnectionParams::new(preset(0), preset(1))).expect("connection");
    let a = BodyState::default();
    let mut state = None;
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    for line in std::io::stdin().lock().lines() {
        let v: Vec<f64> = line.expect("stdin").split_whitespace().map(|x| x.parse().expect("number")).collect();
        let b = BodyState {
            position: Vector3::new(v[1], 0.0, 0.0),
            yaw: v[3],
            velocity: Vector3::new(v[2], 0.0, 0.0),
            angular_velocity: Vector3::new(0.0, 0.0, v[4]),
            ..Default::default()
        };
        let s = state.get_or_insert_with(|| connection.initial_state(&a, &b).expect("geometry"));
        let loads = connection.step_held(s, &a, &b, v[0]).expect("geometry");
        writeln!(
            out,
            "{:e} {:e} {:e} {:e}",
            loads.coupler_force_n, loads.force_n[0].x, loads.moment_nm[0].z, s.dissipated_energy_j
        )
        .unwrap();
    }
}
