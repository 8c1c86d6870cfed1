//! Steps and energy through a connection (docs/model.md §2, §3, §6): the paper's Fig. 4
//! impact, the loads doing the work of the gears and angling elements, closed cycles that
//! never create energy, and the band beyond full travel.

// The tests sample angles in (-3.14, 3.14): a range, not an approximation of pi.
#![allow(clippy::approx_constant)]

use crate::physics::connection::DEFAULT_GAP_M;
use crate::physics::test_rng::Rng;
use crate::physics::test_support::*;
use crate::physics::*;
use nalgebra::{Rotation3, Vector3};

// ---------------------------------------------------------------------------------------
// Impact (paper Fig. 4)
// ---------------------------------------------------------------------------------------

/// What an impact run measures.
#[derive(Clone, Debug)]
pub(crate) struct Impact {
    /// Largest gear force \[N\].
    pub peak_force_n: f64,
    /// Largest compression beyond the slack edge, max x - g \[m\].
    pub max_travel_beyond_slack_m: f64,
    /// Initial minus final kinetic energy \[J\].
    pub absorbed_energy_j: f64,
    /// Integral of the gears' dissipated power over the run \[J\].
    pub dissipated_energy_j: f64,
    /// The part of it dissipated beyond the gear's full travel \[J\] (rectangle rule per step).
    pub dissipated_beyond_travel_j: f64,
    /// Speed when the mass leaves contact \[m/s\].
    pub rebound_speed_mps: f64,
    /// (x, F) at every step.
    pub trace: Vec<(f64, f64)>,
}

/// A mass running into a rigid stop through `gear`: m x'' = -F(x, x'), x(0) = 0 (slack
/// centre), x'(0) = speed. Classical RK4 with step `dt`, the dissipated energy integrated
/// as a third state, until the mass is back at the slack edge moving away (x <= g, v < 0).
pub(crate) fn impact(gear: &SeriesGear, mass_kg: f64, speed_mps: f64, dt: f64) -> Impact {
    let g = gear.half_gap_m();
    let rhs = |x: f64, v: f64| {
        let r = gear.response(x, v);
        (v, -r.force_n / mass_kg, r.dissipated_power_w)
    };
    let (mut x, mut v, mut e) = (0.0f64, speed_mps, 0.0f64);
    let mut peak_force: f64 = 0.0;
    let mut max_x: f64 = 0.0;
    let mut trace = Vec::new();
    let mut contact = false;
    let mut beyond = 0.0;
    let full_travel = g + gear.max_travel_m();
    let max_steps = (20.0 / dt) as usize;
    for _ in 0..max_steps {
        let k1 = rhs(x, v);
        let k2 = rhs(x + 0.5 * dt * k1.0, v + 0.5 * dt * k1.1);
        let k3 = rhs(x + 0.5 * dt * k2.0, v + 0.5 * dt * k2.1);
        let k4 = rhs(x + dt * k3.0, v + dt * k3.1);
        x += dt / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0);
        v += dt / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1);
        e += dt / 6.0 * (k1.2 + 2.0 * k2.2 + 2.0 * k3.2 + k4.2);
        let response = gear.response(x, v);
        let f = response.force_n;
        if x > full_travel {
            beyond += response.dissipated_power_w * dt;
        }
        peak_force = peak_force.max(f);
        max_x = max_x.max(x);
        trace.push((x, f));
        contact |= x > g;
        if contact && x <= g && v < 0.0 {
            break;
        }
    }
    assert!(contact && x <= g && v < 0.0, "the mass did not rebound");
    Impact {
        peak_force_n: peak_force,
        max_travel_beyond_slack_m: max_x - g,
        absorbed_energy_j: 0.5 * mass_kg * (speed_mps * speed_mps - v * v),
        dissipated_energy_j: e,
        dissipated_beyond_travel_j: beyond,
        rebound_speed_mps: -v,
        trace,
    }
}

/// The paper's Fig. 4 set-up at 4 km/h: the figures of the issue, within 1 %.
#[test]
fn impact_at_4_kmh_reproduces_the_expected_figures() {
    // (system, peak force N, max travel beyond slack m, absorbed J, rebound m/s)
    let expected = [("QKX100_13A", 1901e3, 65.7e-3, 43.06e3, 0.611), ("DFC_E100", 1763e3, 92.05e-3, 49.19e3, 0.501)];
    let (mass, speed, dt) = (100e3, 4.0 / 3.6, 1e-6);
    for (name, peak, travel, absorbed, rebound) in expected {
        let conn = connection(name, "Rigid");
        let r = impact(conn.gear(), mass, speed, dt);
        let within = |got: f64, want: f64| (got - want).abs() <= 0.01 * want;
        assert!(within(r.peak_force_n, peak), "{name}: peak {}", r.peak_force_n);
        assert!(within(r.max_travel_beyond_slack_m, travel), "{name}: travel {}", r.max_travel_beyond_slack_m);
        assert!(within(r.absorbed_energy_j, absorbed), "{name}: {}", r.absorbed_energy_j);
        assert!(within(r.rebound_speed_mps, rebound), "{name}: {}", r.rebound_speed_mps);
        // Energy balance: what the mass lost is what the gear dissipated.
        assert!(
            (r.absorbed_energy_j - r.dissipated_energy_j).abs() <= 1e-6 * r.absorbed_energy_j,
            "{name}: absorbed {} vs dissipated {}",
            r.absorbed_energy_j,
            r.dissipated_energy_j
        );
        // Converged: halving the step changes nothing that matters.
        let half = impact(conn.gear(), mass, speed, dt / 2.0);
        for (p, q) in [
            (r.peak_force_n, half.peak_force_n),
            (r.max_travel_beyond_slack_m, half.max_travel_beyond_slack_m),
            (r.absorbed_energy_j, half.absorbed_energy_j),
            (r.rebound_speed_mps, half.rebound_speed_mps),
        ] {
            assert!((p - q).abs() <= 1e-5 * q.abs(), "{name}: not converged {p} vs {q}");
        }
        // The trace: starts in the slack (no force), the force never pulls (a stop cannot),
        // and the peak force is reached inside the gear's table travel.
        let g = conn.gear().half_gap_m();
        assert_eq!(g, DEFAULT_GAP_M / 2.0);
        assert!(r.trace.iter().all(|&(x, f)| f >= 0.0 && (x > g || f == 0.0)));
        let &(x_peak, _) = r.trace.iter().max_by(|p, q| p.1.total_cmp(&q.1)).unwrap();
        assert!(x_peak - g < conn.gear().max_travel_m());
    }
}

/// At 9 km/h (the paper's Fig. 4 speed) the kinetic energy (312.5 kJ) exceeds the gears'
/// capacity (100 kJ): both run through their table into the rigid-impact zone.
#[test]
fn impact_at_9_kmh_reaches_the_rigid_impact_zone() {
    for name in ["QKX100_13A", "DFC_E100"] {
        let conn = connection(name, "Rigid");
        let gear = conn.gear();
        let r = impact(gear, 100e3, 9.0 / 3.6, 1e-6);
        assert!(
            r.max_travel_beyond_slack_m > gear.max_travel_m(),
            "{name}: travel {} within the table ({})",
            r.max_travel_beyond_slack_m,
            gear.max_travel_m()
        );
        // Beyond the table the force exceeds the table's 2500 kN.
        assert!(r.peak_force_n > 2500e3, "{name}: peak {}", r.peak_force_n);
        assert!((r.absorbed_energy_j - r.dissipated_energy_j).abs() <= 1e-6 * r.absorbed_energy_j);
        assert!(r.absorbed_energy_j < 0.5 * 100e3 * (9.0f64 / 3.6).powi(2));
    }
}

/// The loads are the virtual work of the connection's internal work: at planar states
/// (where the angles' rates are exact), the power of the loads on the two bodies is minus the
/// gears' power F v minus the angling elements' power (T + R_f f) dtheta/dt, for every law and
/// both kinematics (with followers v is the rate of the travel X, whose motion of the pivots
/// the loads include). With ThroughGear the shoulder's T dtheta/dt between alpha and beta is
/// the gear's: F times the bumps' compression rate, which the gear sees.
#[test]
fn the_loads_do_the_work_of_the_gears_and_angling_elements() {
    let mut rng = Rng::new(102);
    let draw = Draw { planar: true, ..WIDE };
    let mut through_gear_states = 0;
    for (label, conn) in connections_with_all_laws(KINDS, &Kinematics::ALL) {
        for _ in 0..2_000 {
            let (a, b) = random_pair(&mut rng, &conn, draw);
            let rod = conn.rod(&a, &b).unwrap();
            let state = random_friction(&mut rng, &conn, &rod);
            let l = conn.loads(&state, &a, &b).unwrap();
            let bodies = [a, b];
            let body_power: f64 = (0..2)
                .map(|i| l.force_n[i].dot(&bodies[i].velocity) + l.moment_nm[i].dot(&bodies[i].angular_velocity))
                .sum();
            let gear_power = l.coupler_force_n * l.compression_rate_mps;
            let mut internal = gear_power;
            let mut scale = gear_power.abs();
            let (_, gear_rate) = conn.gear_compression(&rod);
            let mut bump_power = 0.0;
            for i in 0..2 {
                let system = &conn.params().sides[i].system;
                let radius = system.friction.as_ref().map_or(0.0, |p| p.radius_m);
                let angling = (l.align_torque_nm[i] + radius * l.friction_force_n[i]) * rod.angle_rate_radps[i];
                internal += angling;
                scale += angling.abs();
                if let AnglingMechanism::AligningShoulder { max_angle_rad, arm_m, stiffness_n_per_rad, .. } =
                    system.angling
                {
                    // The shoulder's torque less the structural stop's beyond beta.
                    let theta = rod.angle_rad[i];
                    let stop = (theta.abs() - max_angle_rad).max(0.0) * stiffness_n_per_rad * arm_m * theta.signum();
                    bump_power += (l.align_torque_nm[i] - stop) * rod.angle_rate_radps[i];
                }
            }
            let tol = 1e-9 * scale.max(1.0);
            assert!((body_power + internal).abs() <= tol, "{label}: loads' power {body_power} vs internal {internal}");
            if label.contains("ThroughGear") && l.coupler_force_n > 0.0 && bump_power != 0.0 {
                through_gear_states += 1;
                let gear_share = l.coupler_force_n * (gear_rate - l.compression_rate_mps);
                assert!((bump_power - gear_share).abs() <= 1e-9 * scale, "{label}: {bump_power} vs {gear_share}");
            }
        }
    }
    assert!(through_gear_states > 1000, "{through_gear_states} ThroughGear states beyond the free angle in buff");
}

/// The work done on the connection by the bodies over a prescribed motion of body b (body a
/// held at the origin), integrated by the midpoint rule with the state committed every step:
/// (work \[J\], the connection's state at the end). Body b's pivot follows the compression
/// `x(t)` and lateral offset `y(t)` along a's x axis, and b yaws by `yaw(t)` about it.
fn work_over_motion(
    conn: &Connection,
    x: &dyn Fn(f64) -> (f64, f64),
    y: &dyn Fn(f64) -> (f64, f64),
    yaw: &dyn Fn(f64) -> (f64, f64),
    duration_s: f64,
    steps: usize,
) -> (f64, ConnectionState) {
    let a = BodyState::default();
    let pivot_a = conn.params().sides[0].pivot_m;
    let pivot_b = conn.params().sides[1].pivot_m;
    let l0 = conn.params().length_m;
    let body_b = |t: f64| {
        let ((xv, xr), (yv, yr), (psi, r)) = (x(t), y(t), yaw(t));
        let pivot = pivot_a - Vector3::new(l0 - xv, -yv, 0.0);
        let pivot_rate = Vector3::new(xr, yr, 0.0);
        let arm = Rotation3::from_axis_angle(&Vector3::z_axis(), psi) * pivot_b;
        let w = Vector3::new(0.0, 0.0, r);
        BodyState {
            position: pivot - arm,
            yaw: psi,
            velocity: pivot_rate - w.cross(&arm),
            angular_velocity: w,
            ..Default::default()
        }
    };
    let mut state = conn.initial_state(&a, &body_b(0.0)).unwrap();
    let dt = duration_s / steps as f64;
    let mut work = 0.0;
    for k in 0..steps {
        let b = body_b((k as f64 + 0.5) * dt);
        let l = conn.loads(&state, &a, &b).unwrap();
        work -= (l.force_n[1].dot(&b.velocity) + l.moment_nm[1].dot(&b.angular_velocity)) * dt;
        let end = conn.loads(&state, &a, &body_b((k + 1) as f64 * dt)).unwrap();
        conn.commit(&mut state, &end, 0.0);
    }
    (work, state)
}

/// A closed path: value and rate of mean + amplitude sin(2 pi k t / T + phase).
fn harmonic(mean: f64, amplitude: f64, k: f64, phase: f64, period: f64) -> impl Fn(f64) -> (f64, f64) {
    move |t| {
        let w = std::f64::consts::TAU * k / period;
        (mean + amplitude * (w * t + phase).sin(), amplitude * w * (w * t + phase).cos())
    }
}

/// Closed cycles of any combination of rotation, compression (so force) and lateral offset
/// never create energy with the paper's mechanism: each cycle starts and ends at the slack's
/// centre at rest (every state released, nothing stored), so the work done on the connection
/// must be >= 0, for the ThroughGear shoulder, the ElasticSlip pair, the VelocityBand and
/// Friction gears and the followers, alone and combined. (The midpoint rule's error over a
/// cycle is far below the tolerance, 0.05 J: halving the step changes the work by less.)
#[test]
fn closed_cycles_never_create_energy_with_the_paper_mechanism() {
    use Kinematics::{FixedPivots, Followers};
    let cases = [
        ("DFC_E100", "DFC_E100", ShoulderModel::ThroughGear, FrictionModel::StickSlip, FixedPivots),
        ("DFC_E100", "DFC_E100", ShoulderModel::ThroughGear, FrictionModel::StickSlip, Followers),
        ("QKX100_13A", "QKX100_13A", ShoulderModel::Continuous, FrictionModel::ElasticSlip, FixedPivots),
        ("QKX100_13A", "QKX100_13A", ShoulderModel::Continuous, FrictionModel::ElasticSlip, Followers),
        ("QKX100_13A", "DFC_E100", ShoulderModel::ThroughGear, FrictionModel::ElasticSlip, Followers),
    ];
    let mut rng = Rng::new(103);
    for (na, nb, shoulder, friction, kin) in cases {
        for gear in DraftGearModel::ALL {
            let conn = with_gear_law(connection_with(na, nb, shoulder, friction, kin), gear);
            // Side b's free angle: the yaw range crosses it.
            let yaw_scale = if nb == "DFC_E100" { 5f64.to_radians() } else { 0.3f64.to_radians() };
            let mut least = f64::INFINITY;
            for _ in 0..2 {
                let period = 1.0;
                let mut draw = |lo: f64, hi: f64| rng.uniform(lo, hi);
                // x = X (1 - cos wt)/2 (1 + c sin kwt): from the slack centre at rest and back.
                let (reach, ripple, k) = (draw(0.02, 0.1), draw(-0.3, 0.3), draw(2.0, 5.0).floor());
                let w = std::f64::consts::TAU / period;
                let x = move |t: f64| {
                    let (envelope, envelope_rate) =
                        (reach * (1.0 - (w * t).cos()) / 2.0, reach * w * (w * t).sin() / 2.0);
                    let (wave, wave_rate) = (1.0 + ripple * (k * w * t).sin(), ripple * k * w * (k * w * t).cos());
                    (envelope * wave, envelope_rate * wave + envelope * wave_rate)
                };
                let y = harmonic(0.0, draw(0.0, 0.01), draw(1.0, 3.0).floor(), draw(0.0, 6.3), period);
                let yaw = harmonic(
                    draw(-1.0, 1.0) * yaw_scale,
                    draw(0.2, 0.6) * yaw_scale,
                    draw(1.0, 3.0).floor(),
                    draw(0.0, 6.3),
                    period,
                );
                let (work, _) = work_over_motion(&conn, &x, &y, &yaw, period, 200_000);
                least = least.min(work);
                assert!(
                    work >= -0.05,
                    "{na}+{nb} {shoulder:?}/{friction:?}/{kin:?}/{gear:?}: cycle created {} J",
                    -work
                );
            }
            println!("{na}+{nb} {shoulder:?}/{friction:?}/{kin:?}/{gear:?}: least work over the cycles {least:.3} J");
        }
    }
}

/// The cycle for the Continuous shoulder: rotating 4 -> 5 deg at 135 kN and back at
/// 456 kN returns (456 - 135) kN x L x 1 deg = 756 J more than it took (T = F+ L, saturated,
/// does not touch the gear). ThroughGear on the same rotations takes energy.
#[test]
fn the_continuous_shoulder_creates_energy_where_through_gear_does_not() {
    let m = |model| AnglingMechanism::AligningShoulder {
        free_angle_rad: 3.5f64.to_radians(),
        max_angle_rad: 19f64.to_radians(),
        arm_m: 0.135,
        stiffness_n_per_rad: 1e8,
        model,
    };
    let continuous = m(ShoulderModel::Continuous);
    let work = |force: f64, from: f64, to: f64| {
        let n = 10_000;
        let d = (to - from).to_radians() / n as f64;
        (0..n)
            .map(|k| {
                continuous.torque((from + (k as f64 + 0.5) * (to - from) / n as f64).to_radians(), force).torque_nm * d
            })
            .sum::<f64>()
    };
    let net = work(135e3, 4.0, 5.0) + work(456e3, 5.0, 4.0);
    let expected = -(456e3 - 135e3) * 0.135 * 1f64.to_radians();
    assert!((net - expected).abs() < 1e-6 * expected.abs(), "{net} vs {expected}");
    assert!((expected + 756.3).abs() < 0.1);

    // ThroughGear through the connection: the force follows the compression, here held at
    // two levels while b rotates 4 -> 5 deg and back (a closed loop in compression and angle).
    let conn = connection_with(
        "DFC_E100",
        "DFC_E100",
        ShoulderModel::ThroughGear,
        FrictionModel::StickSlip,
        Kinematics::FixedPivots,
    );
    let g = DEFAULT_GAP_M / 2.0;
    // Square loop: (x1, 4) -> (x1, 5) -> (x2, 5) -> (x2, 4) -> (x1, 4), smoothly in time.
    let leg = |t: f64, lo: f64, hi: f64, t0: f64| {
        let u = ((t - t0) / 0.25).clamp(0.0, 1.0);
        let s = 0.5 - 0.5 * (std::f64::consts::PI * u).cos();
        let ds = if (0.0..1.0).contains(&u) {
            0.5 * std::f64::consts::PI * (std::f64::consts::PI * u).sin() / 0.25
        } else {
            0.0
        };
        (lo + (hi - lo) * s, (hi - lo) * ds)
    };
    let (x1, x2) = (g + 0.002, g + 0.030);
    let x = move |t: f64| if t < 0.5 { leg(t, x1, x2, 0.25) } else { leg(t, x2, x1, 0.75) };
    let yaw = move |t: f64| {
        if t < 0.5 {
            leg(t, -4f64.to_radians(), -5f64.to_radians(), 0.0)
        } else {
            leg(t, -5f64.to_radians(), -4f64.to_radians(), 0.5)
        }
    };
    let (work, _) = work_over_motion(&conn, &x, &|_| (0.0, 0.0), &yaw, 1.0, 200_000);
    assert!(work >= 0.0, "ThroughGear created {} J", -work);
}

/// The 9 km/h impact (paper Fig. 4) passes full travel: the VelocityBand law keeps its band
/// there, so the impact absorbs more than a full-travel loop (the loop area, 80 % and 70 % of
/// the 100 kJ capacity): the rest is the band beyond full travel, where an elastic solid
/// would return it (docs/model.md §2.1).
#[test]
fn beyond_full_travel_the_velocity_band_absorbs_energy() {
    for (name, absorptivity) in [("DFC_E100", 0.80), ("QKX100_13A", 0.70)] {
        let conn = connection(name, "Rigid");
        let gear = conn.gear();
        let r = impact(gear, 100e3, 9.0 / 3.6, 1e-6);
        let loop_area = absorptivity * 100e3;
        assert!(r.dissipated_beyond_travel_j > 10e3, "{name}: {}", r.dissipated_beyond_travel_j);
        let within = r.dissipated_energy_j - r.dissipated_beyond_travel_j;
        // Within the table the mass's single loading-unloading pass dissipates at most the loop.
        assert!(within <= loop_area * 1.001, "{name}: {within} within the travel vs loop {loop_area}");
        println!(
            "{name}: absorbed {:.2} kJ = {:.2} kJ within the table travel + {:.2} kJ beyond (loop area {:.0} kJ)",
            r.absorbed_energy_j / 1e3,
            within / 1e3,
            r.dissipated_beyond_travel_j / 1e3,
            loop_area / 1e3
        );
    }
}
