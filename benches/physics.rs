//! Benchmark 1 (docs/benchmarks.md): the physics core alone. One connection's loads from planar
//! (`Connection::loads_planar`, the paper's model) and from 6-DOF (`Connection::loads`, the
//! FMU's path, including the geometry check) body states, for DFC_E100 and QKX100_13A.
//!
//! Each iteration evaluates a fixed set of 64 states spread evenly over slack, buff, draft and
//! rigid impact (16 each; both signs of velocity, below and above the shift velocity, small
//! yaw angles so the shoulders / stops and the friction pairs are engaged in some), so the
//! figure per evaluation is the iteration time / 64 (criterion's throughput shows it as
//! elements/s). `cargo bench --bench physics`; scripts/bench.sh summarises min/median/max.
#![allow(clippy::incompatible_msrv)] // benches need not build with rustc 1.63

#[macro_use]
mod common;

use coupler_draft_gear::physics::{BodyState, Connection, ConnectionParams, ConnectionState, PlanarBody, Preset};
use criterion::measurement::Measurement;
use criterion::{Criterion, Throughput};
use std::hint::black_box;

const C: f64 = 15.652;
const L0: f64 = 1.66;
const N_PER_REGIME: usize = 16;

/// Compressions [m] for each regime; `travel` is one gear's max travel (series of two).
fn compressions(travel: f64) -> Vec<f64> {
    let g = 0.005;
    let full = g + 2.0 * travel;
    let mut xs = Vec::new();
    for k in 0..N_PER_REGIME {
        let f = (k as f64 + 0.5) / N_PER_REGIME as f64;
        xs.push(-g + 2.0 * g * f); // slack
        xs.push(g + (full - g) * f); // buff, inside the gears' travel
        xs.push(-(g + (full - g) * f)); // draft
        let impact = full + 0.004 * f; // rigid impact, up to 4 mm beyond full travel
        xs.push(if k % 2 == 0 { impact } else { -impact });
    }
    xs
}

/// Planar states: a at rest at the origin, b moved by the compression x, with a spread of
/// velocities (|w| below and above the shift velocity) and small yaws.
fn planar_states(travel: f64) -> Vec<(PlanarBody, PlanarBody)> {
    compressions(travel)
        .into_iter()
        .enumerate()
        .map(|(i, x)| {
            let s = (i as f64 * 0.7).sin();
            let c = (i as f64 * 1.3).cos();
            // Out of buff a fifth of the lateral offsets: the ThroughGear shoulder (the default)
            // refuses rod angles beyond about 6 deg in draft (docs/model.md §3.4), and a slack
            // state with the full offsets lengthens the rod into draft.
            let lateral = if x < 0.005 { 0.2 } else { 1.0 };
            let a = PlanarBody { yaw: 0.01 * c * lateral, yaw_rate: 0.02 * s, vx: 1.0, ..Default::default() };
            let b = PlanarBody {
                x: -(C + L0) + x,
                y: 0.05 * s * lateral,
                yaw: 0.03 * s * lateral,
                vx: 1.0 + 0.3 * c,
                vy: 0.01 * s,
                yaw_rate: -0.05 * c,
            };
            (a, b)
        })
        .collect()
}

/// 6-DOF states: the planar ones with heave, roll and pitch added.
fn spatial_states(travel: f64) -> Vec<(BodyState, BodyState)> {
    planar_states(travel)
        .into_iter()
        .enumerate()
        .map(|(i, (a, b))| {
            let s = (i as f64 * 0.9).sin();
            let mut a = a.to_body_state();
            let mut b = b.to_body_state();
            a.position.z = 0.01 * s;
            a.roll = 0.01 * s;
            a.pitch = -0.005 * s;
            a.angular_velocity.x = 0.01;
            b.position.z = -0.01 * s;
            b.roll = -0.008 * s;
            b.pitch = 0.004 * s;
            b.velocity.z = 0.002 * s;
            b.angular_velocity.y = 0.003;
            (a, b)
        })
        .collect()
}

fn bench<M: Measurement>(c: &mut Criterion<M>) {
    for (system, travel) in [("DFC_E100", 0.110), ("QKX100_13A", 0.083)] {
        let conn = Connection::new(ConnectionParams::symmetric(&Preset::builtin(system).expect("preset")))
            .expect("connection");
        let planar = planar_states(travel);
        let spatial = spatial_states(travel);
        // Friction states referenced to each state's angles (as at initialization), half-way
        // into the stick band, so the friction law does real work.
        let states: Vec<ConnectionState> = spatial
            .iter()
            .map(|(a, b)| {
                let mut s = conn.initial_state(a, b).expect("valid geometry");
                for f in &mut s.friction {
                    f.s = 0.5;
                }
                s
            })
            .collect();
        // Every state must be valid geometry and the set must cover all four regimes.
        let forces: Vec<f64> = spatial
            .iter()
            .zip(&states)
            .map(|((a, b), s)| conn.loads(s, a, b).expect("valid").coupler_force_n)
            .collect();
        assert!(forces.contains(&0.0) && forces.iter().any(|&f| f > 0.0));
        assert!(forces.iter().any(|&f| f < 0.0));

        let mut group = c.benchmark_group(format!("physics/{system}"));
        group.throughput(Throughput::Elements(planar.len() as u64));
        group.bench_function("planar", |bn| {
            bn.iter(|| {
                for ((a, b), s) in planar.iter().zip(&states) {
                    black_box(conn.loads_planar(black_box(s), black_box(a), black_box(b)));
                }
            })
        });
        group.bench_function("6dof", |bn| {
            bn.iter(|| {
                for ((a, b), s) in spatial.iter().zip(&states) {
                    let _ = black_box(conn.loads(black_box(s), black_box(a), black_box(b)));
                }
            })
        });
        group.finish();
    }
}

bench_main!(bench);
