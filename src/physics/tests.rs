//! Connection-level physics tests (docs/model.md §2-§4): mechanics of the load assembly at random 3-D
//! states, rates against finite differences, the 3-D path against the paper's planar path,
//! invariance under rigid motions, the paper's Fig. 4 impact, stick-slip through the
//! connection, the geometry errors, and the analytic (forward-mode AD) Jacobian against
//! finite differences.

use super::connection::{COUPLER_BASE_M, DEFAULT_GAP_M, DEFAULT_LENGTH_M};
use super::test_rng::Rng;
use super::*;
use nalgebra::{Rotation3, Vector3};

// ---------------------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------------------

/// The four connection kinds of the property tests, side a then side b.
const KINDS: [(&str, &str); 4] =
    [("DFC_E100", "DFC_E100"), ("QKX100_13A", "QKX100_13A"), ("DFC_E100", "QKX100_13A"), ("QKX100_13A", "Rigid")];

const SHOULDER_MODELS: [ShoulderModel; 3] =
    [ShoulderModel::Continuous, ShoulderModel::AsPrinted, ShoulderModel::ThroughGear];
const FRICTION_MODELS: [FrictionModel; 3] =
    [FrictionModel::StickSlip, FrictionModel::AsPrinted, FrictionModel::ElasticSlip];
const ALL_KINEMATICS: [Kinematics; 2] = [Kinematics::FixedPivots, Kinematics::Followers];

/// Every connection kind with every combination of the shoulder and friction laws, both
/// draft-gear laws and the given kinematics.
fn connections_with_all_laws(
    kinds: impl IntoIterator<Item = (&'static str, &'static str)>,
    kinematics: &[Kinematics],
) -> Vec<(String, Connection)> {
    let mut out = Vec::new();
    for (na, nb) in kinds {
        for shoulder in SHOULDER_MODELS {
            for friction in FRICTION_MODELS {
                for &kin in kinematics {
                    for gear in [DraftGearModel::VelocityBand, DraftGearModel::Friction] {
                        let conn = with_gear_law(connection_with(na, nb, shoulder, friction, kin), gear);
                        out.push((format!("{na}+{nb} {shoulder:?}/{friction:?}/{kin:?}/{gear:?}"), conn));
                    }
                }
            }
        }
    }
    out
}

/// The connection with another draft-gear law.
fn with_gear_law(conn: Connection, model: DraftGearModel) -> Connection {
    let mut params = conn.params().clone();
    params.draft_gear_model = model;
    Connection::new(params).unwrap()
}

fn connection_with(a: &str, b: &str, shoulder: ShoulderModel, friction: FrictionModel, kin: Kinematics) -> Connection {
    let mut params =
        ConnectionParams::new(preset_with_models(a, shoulder, friction), preset_with_models(b, shoulder, friction));
    params.kinematics = kin;
    Connection::new(params).unwrap()
}

fn preset(name: &str) -> Preset {
    Preset::builtin(name).unwrap()
}

fn connection(a: &str, b: &str) -> Connection {
    Connection::new(ConnectionParams::new(preset(a), preset(b))).unwrap()
}

/// A preset with the given shoulder and friction laws (where the system has them).
fn preset_with_models(name: &str, shoulder: ShoulderModel, friction: FrictionModel) -> Preset {
    let mut p = preset(name);
    if let AnglingMechanism::AligningShoulder { model, .. } = &mut p.angling {
        *model = shoulder;
    }
    if let Some(pair) = &mut p.friction {
        pair.model = friction;
    }
    p
}

/// |x - y| <= tol * max(|x|, |y|, scale).
fn close(x: f64, y: f64, scale: f64, tol: f64) -> bool {
    (x - y).abs() <= tol * x.abs().max(y.abs()).max(scale)
}

fn rotation(b: &BodyState) -> Rotation3<f64> {
    Rotation3::from_euler_angles(b.roll, b.pitch, b.yaw)
}

/// Sets the attitude of `b` from a rotation (Z-Y-X Euler angles, nalgebra's convention).
fn set_rotation(b: &mut BodyState, r: &Rotation3<f64>) {
    let (roll, pitch, yaw) = r.euler_angles();
    b.roll = roll;
    b.pitch = pitch;
    b.yaw = yaw;
}

/// The scene moved rigidly: x -> q x + t for positions, q for attitudes and rates.
fn moved(b: &BodyState, q: &Rotation3<f64>, t: &Vector3<f64>) -> BodyState {
    let mut m = BodyState {
        position: q * b.position + t,
        velocity: q * b.velocity,
        angular_velocity: q * b.angular_velocity,
        ..*b
    };
    set_rotation(&mut m, &(q * rotation(b)));
    m
}

/// Body state after time `t` of motion at constant velocity and constant world angular
/// velocity: O(t) = O + v t, R(t) = exp([w] t) R.
fn advanced(b: &BodyState, t: f64) -> BodyState {
    let mut m = BodyState { position: b.position + b.velocity * t, ..*b };
    set_rotation(&mut m, &(Rotation3::new(b.angular_velocity * t) * rotation(b)));
    m
}

/// The straight, slack-centred pair: a at the origin, b at x = -(C + L0).
fn straight_pair() -> (BodyState, BodyState) {
    let a = BodyState::default();
    let b = BodyState { position: Vector3::new(-(COUPLER_BASE_M + DEFAULT_LENGTH_M), 0.0, 0.0), ..Default::default() };
    (a, b)
}

/// How random states are drawn.
#[derive(Clone, Copy)]
struct Draw {
    /// Roll/pitch, z, vz, wx, wy all zero.
    planar: bool,
    /// Largest yaw of each body \[rad\] (the rod angle is about 5 times the yaw).
    yaw_amp: f64,
    /// Range of the compression x the state is set to \[m\].
    compression: (f64, f64),
}

const WIDE: Draw = Draw { planar: false, yaw_amp: 0.045, compression: (-0.12, 0.12) };

/// A random state near the straight, slack-centred pair: positions perturbed by a few cm
/// (z by a few mm), small attitudes, random velocities; then body b is shifted along the rod
/// to give a compression drawn from `draw.compression` (shifting along n keeps the angles).
fn random_pair(rng: &mut Rng, conn: &Connection, draw: Draw) -> (BodyState, BodyState) {
    let (mut a, mut b) = straight_pair();
    let small = |rng: &mut Rng, amp: f64| rng.uniform(-amp, amp);
    for body in [&mut a, &mut b] {
        body.position += Vector3::new(small(rng, 0.05), small(rng, 0.05), small(rng, 0.005));
        body.yaw = small(rng, draw.yaw_amp);
        body.roll = small(rng, 0.05);
        body.pitch = small(rng, 0.05);
        body.velocity = Vector3::new(small(rng, 0.5), small(rng, 0.3), small(rng, 0.05));
        body.angular_velocity = Vector3::new(small(rng, 0.05), small(rng, 0.05), small(rng, 0.08));
        if draw.planar {
            body.position.z = 0.0;
            body.roll = 0.0;
            body.pitch = 0.0;
            body.velocity.z = 0.0;
            body.angular_velocity.x = 0.0;
            body.angular_velocity.y = 0.0;
        }
    }
    let rod = conn.rod(&a, &b).unwrap();
    let x = rng.uniform(draw.compression.0, draw.compression.1);
    let target = conn.params().length_m - x;
    b.position += rod.direction * (rod.length_m - target);
    (a, b)
}

/// A friction state near the current angles, so that some pairs stick and some slip; the
/// connection's draft-gear law unloaded.
fn random_friction(rng: &mut Rng, conn: &Connection, rod: &kinematics::Rod) -> ConnectionState {
    let stick_angle = 1e-4 / 0.13;
    let mut state = ConnectionState { gear: conn.law().initial_state(), ..ConnectionState::default() };
    for i in 0..2 {
        let s = rng.uniform(-0.99, 0.99);
        state.friction[i] = FrictionState {
            s,
            // Up to the ElasticSlip limit mu F / k_f at about 500 kN (from s: the same draws
            // as before the ElasticSlip state existed).
            elastic_m: s * 5e-5,
            theta_ref_rad: rod.angle_rad[i] + rng.uniform(-2.0, 2.0) * stick_angle,
        };
    }
    state
}

// ---------------------------------------------------------------------------------------
// 5. Impact (paper Fig. 4)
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

// ---------------------------------------------------------------------------------------
// 1. Mechanics at random 3-D states
// ---------------------------------------------------------------------------------------

/// Action equals reaction, the total moment about any point is zero, and the force's
/// component along the rod is the gear force, at random 3-D states with the angling
/// torques and the friction pairs active.
#[test]
fn mechanics_at_random_3d_states() {
    let mut rng = Rng::new(11);
    for (na, nb) in KINDS {
        let conn = connection(na, nb);
        // Coverage: beyond the free angle, friction active in buff, draft.
        let (mut beyond_free, mut friction, mut draft, mut twist) = (0, 0, 0, 0);
        for _ in 0..20_000 {
            let (a, b) = random_pair(&mut rng, &conn, WIDE);
            let rod = conn.rod(&a, &b).unwrap();
            let state = random_friction(&mut rng, &conn, &rod);
            let loads = conn.loads(&state, &a, &b).unwrap();
            let [fa, fb] = loads.force_n;
            assert_eq!(fa, -fb, "action != reaction");

            let p = Vector3::new(rng.uniform(-50.0, 50.0), rng.uniform(-50.0, 50.0), rng.uniform(-10.0, 10.0));
            let origins = [a.position, b.position];
            let mut total = Vector3::zeros();
            let mut magnitude = 0.0;
            for i in 0..2 {
                let arm = (origins[i] - p).cross(&loads.force_n[i]);
                total += arm + loads.moment_nm[i];
                magnitude += arm.norm() + loads.moment_nm[i].norm();
            }
            assert!(
                total.norm() <= 1e-9 * magnitude.max(1.0),
                "{na}+{nb}: moment about P {total:?} (terms {magnitude})"
            );

            let f = loads.coupler_force_n;
            let along = fa.dot(&rod.direction);
            assert!((along - f).abs() <= 1e-12 * fa.norm().max(1.0), "{na}+{nb}: F.n = {along}, F = {f}");
            assert_eq!(loads.compression_m, rod.compression_m);

            let free = match preset(na).angling {
                AnglingMechanism::AligningShoulder { free_angle_rad, .. }
                | AnglingMechanism::Stop { free_angle_rad, .. } => free_angle_rad,
                AnglingMechanism::Free => f64::INFINITY,
            };
            beyond_free += (loads.angle_rad[0].abs() > free && loads.align_torque_nm[0] != 0.0) as usize;
            friction += (loads.friction_force_n.iter().any(|&x| x != 0.0)) as usize;
            draft += (f < 0.0) as usize;
            let z = [rotation(&a).matrix().column(2).into_owned(), rotation(&b).matrix().column(2).into_owned()];
            twist += (z.iter().any(|z| z.dot(&rod.direction).abs() > 1e-3)) as usize;
        }
        println!(
            "{na}+{nb}: of 20000 states {beyond_free} beyond the free angle (side a), \
             {friction} with friction, {draft} in draft, {twist} with twist"
        );
        assert!(beyond_free > 1000, "{na}+{nb}: {beyond_free} states beyond the free angle");
        assert!(draft > 1000, "{na}+{nb}: {draft} draft states");
        assert!(twist > 1000, "{na}+{nb}: {twist} states with twist");
        if preset(na).friction.is_some() || preset(nb).friction.is_some() {
            assert!(friction > 1000, "{na}+{nb}: {friction} states with friction");
        }
    }
}

// ---------------------------------------------------------------------------------------
// 2. Rates against finite differences
// ---------------------------------------------------------------------------------------

/// Central differences of x and theta_i along the motion agree with the rod's rates.
/// `general`: angular velocities with roll/pitch components (attitude by the exponential
/// map); otherwise world-z angular velocities only, for which yaw(t) = yaw + r t exactly.
fn check_rates(general: bool, seed: u64) {
    let mut rng = Rng::new(seed);
    let dt = 1e-4;
    for (na, nb) in KINDS {
        for kin in ALL_KINEMATICS {
            let conn = connection_with(na, nb, ShoulderModel::Continuous, FrictionModel::StickSlip, kin);
            for _ in 0..5_000 {
                let (mut a, mut b) = random_pair(&mut rng, &conn, WIDE);
                let step = |body: &BodyState, t: f64| {
                    if general {
                        advanced(body, t)
                    } else {
                        BodyState {
                            position: body.position + body.velocity * t,
                            yaw: body.yaw + body.angular_velocity.z * t,
                            ..*body
                        }
                    }
                };
                if !general {
                    a.angular_velocity.x = 0.0;
                    a.angular_velocity.y = 0.0;
                    b.angular_velocity.x = 0.0;
                    b.angular_velocity.y = 0.0;
                }
                let rod = conn.rod(&a, &b).unwrap();
                let plus = conn.rod(&step(&a, dt), &step(&b, dt)).unwrap();
                let minus = conn.rod(&step(&a, -dt), &step(&b, -dt)).unwrap();
                // The followers' x is continuous at the slack edge and where their split changes
                // slope (a breakpoint of the curves, different gears) but its rate is not: no
                // difference across either.
                let split = |r: &kinematics::Rod| r.followers.map(|f| conn.gear().follower_shares(f.travel_m).1);
                if split(&plus) != split(&rod) || split(&minus) != split(&rod) {
                    continue;
                }
                // Scale of the rates: the relative speed of the pivots and the body rates.
                let speed =
                    (a.velocity - b.velocity).norm() + 8.0 * (a.angular_velocity.norm() + b.angular_velocity.norm());
                let x_rate = (plus.compression_m - minus.compression_m) / (2.0 * dt);
                assert!(
                    close(x_rate, rod.compression_rate_mps, speed, 1e-6),
                    "{na}+{nb} {kin:?}: dx/dt {x_rate} vs {}",
                    rod.compression_rate_mps
                );
                for i in 0..2 {
                    let th_rate = (plus.angle_rad[i] - minus.angle_rad[i]) / (2.0 * dt);
                    assert!(
                        close(th_rate, rod.angle_rate_radps[i], speed / rod.length_m, 1e-6),
                        "{na}+{nb} {kin:?} side {i}: dtheta/dt {th_rate} vs {}",
                        rod.angle_rate_radps[i]
                    );
                }
            }
        }
    }
}

#[test]
fn rates_match_finite_differences_with_yaw_rates() {
    check_rates(false, 21);
}

#[test]
fn rates_match_finite_differences_with_roll_pitch_yaw_rates() {
    check_rates(true, 22);
}

// ---------------------------------------------------------------------------------------
// 3. The 3-D path equals the planar path for planar states
// ---------------------------------------------------------------------------------------

#[test]
fn three_d_path_equals_planar_path_for_planar_states() {
    let mut rng = Rng::new(31);
    let draw = Draw { planar: true, ..WIDE };
    let mut worst = std::collections::BTreeMap::new();
    for (label, conn) in connections_with_all_laws(KINDS, &[Kinematics::FixedPivots]) {
        for _ in 0..5_000 {
            let (a3, b3) = random_pair(&mut rng, &conn, draw);
            let pa = PlanarBody {
                x: a3.position.x,
                y: a3.position.y,
                yaw: a3.yaw,
                vx: a3.velocity.x,
                vy: a3.velocity.y,
                yaw_rate: a3.angular_velocity.z,
            };
            let pb = PlanarBody {
                x: b3.position.x,
                y: b3.position.y,
                yaw: b3.yaw,
                vx: b3.velocity.x,
                vy: b3.velocity.y,
                yaw_rate: b3.angular_velocity.z,
            };
            let (a, b) = (pa.to_body_state(), pb.to_body_state());
            assert_eq!((a, b), (a3, b3));
            let rod = conn.rod(&a, &b).unwrap();
            let state = random_friction(&mut rng, &conn, &rod);
            let l3 = conn.loads(&state, &a, &b).unwrap();
            let lp = conn.loads_planar(&state, &pa, &pb);
            let mut cmp = |what: &'static str, x: f64, y: f64, scale: f64| {
                let rel = (x - y).abs() / x.abs().max(y.abs()).max(scale).max(1e-300);
                let w = worst.entry(what).or_insert(0.0f64);
                *w = w.max(rel);
                assert!(rel <= 1e-12, "{label} {what}: 3-D {x} vs planar {y} (scale {scale})");
            };
            // A length round-off of 1e-12 relative moves the force by the tangent
            // stiffness times 1e-12 L0 (the preload ramp is 1e9 N/m): that is the
            // force's floor. Moments: lever arms of about C/2 = 7.8 m.
            let stiffness = conn.gear().tangent(l3.compression_m, l3.compression_rate_mps).0;
            // The rod torques' share: the shear carries their round-off over the rod length,
            // and a contact's k_c L times the angle's round-off (relative to theta itself).
            let contact = |i: usize| match conn.params().sides[i].system.angling {
                AnglingMechanism::Stop { arm_m, stiffness_n_per_rad, .. }
                | AnglingMechanism::AligningShoulder { arm_m, stiffness_n_per_rad, .. } => {
                    arm_m * stiffness_n_per_rad * l3.angle_rad[i].abs()
                }
                AnglingMechanism::Free => 0.0,
            };
            let torques = l3.align_torque_nm.iter().map(|t| t.abs()).sum::<f64>()
                + 0.13 * l3.friction_force_n.iter().map(|f| f.abs()).sum::<f64>()
                + contact(0)
                + contact(1);
            let force_scale =
                l3.force_n[0].norm().max(stiffness.abs() * DEFAULT_LENGTH_M).max(torques / DEFAULT_LENGTH_M);
            let moment_scale = 8.0 * force_scale + torques;
            for i in 0..2 {
                for k in 0..3 {
                    cmp("force", l3.force_n[i][k], lp.force_n[i][k], force_scale);
                    cmp("moment", l3.moment_nm[i][k], lp.moment_nm[i][k], moment_scale);
                }
                cmp("angle", l3.angle_rad[i], lp.angle_rad[i], 1.0);
                cmp("vertical angle", l3.vertical_angle_rad[i], lp.vertical_angle_rad[i], 1.0);
                cmp("align torque", l3.align_torque_nm[i], lp.align_torque_nm[i], moment_scale);
                let mu_f = 0.32 * force_scale;
                cmp("friction", l3.friction_force_n[i], lp.friction_force_n[i], mu_f);
                cmp("s*", l3.friction[i].s_star, lp.friction[i].s_star, 1.0);
                cmp("gear travel", l3.gear_travel_m[i], lp.gear_travel_m[i], 0.1);
            }
            cmp("coupler force", l3.coupler_force_n, lp.coupler_force_n, force_scale);
            cmp("compression", l3.compression_m, lp.compression_m, 0.1);
            cmp("compression rate", l3.compression_rate_mps, lp.compression_rate_mps, 1.0);
            cmp("dissipated power", l3.dissipated_power_w, lp.dissipated_power_w, force_scale);
        }
    }
    println!("worst relative difference 3-D vs planar: {worst:?}");
}

// ---------------------------------------------------------------------------------------
// 4. Rigid motion of the whole scene
// ---------------------------------------------------------------------------------------

/// Moving both bodies rigidly (x -> Q x + t, attitudes composed with Q, velocities and
/// angular velocities rotated by Q) moves the loads with them: forces and moments (about
/// the moved reference points) rotate by Q, the scalar outputs do not change.
fn check_rigid_motion(seed: u64, draw_motion: impl Fn(&mut Rng) -> (Rotation3<f64>, Vector3<f64>)) {
    let mut rng = Rng::new(seed);
    for (na, nb) in KINDS {
        let conn = connection(na, nb);
        for _ in 0..5_000 {
            let (a, b) = random_pair(&mut rng, &conn, WIDE);
            let rod = conn.rod(&a, &b).unwrap();
            let state = random_friction(&mut rng, &conn, &rod);
            let before = conn.loads(&state, &a, &b).unwrap();
            let (q, t) = draw_motion(&mut rng);
            let after = conn.loads(&state, &moved(&a, &q, &t), &moved(&b, &q, &t)).unwrap();
            // Floors as in the planar comparison: a length round-off times the stiffness.
            let stiffness = conn.gear().tangent(before.compression_m, before.compression_rate_mps).0;
            let force_scale = before.force_n[0].norm().max(stiffness.abs() * DEFAULT_LENGTH_M);
            let moment_scale = 8.0 * force_scale
                + before.align_torque_nm.iter().map(|t| t.abs()).sum::<f64>()
                + 0.13 * before.friction_force_n.iter().map(|f| f.abs()).sum::<f64>();
            let tol = 1e-9;
            for i in 0..2 {
                let f = q * before.force_n[i];
                let m = q * before.moment_nm[i];
                for k in 0..3 {
                    assert!(
                        close(after.force_n[i][k], f[k], force_scale, tol),
                        "{na}+{nb}: force {i}: {:?} vs {f:?}",
                        after.force_n[i]
                    );
                    assert!(
                        close(after.moment_nm[i][k], m[k], moment_scale, tol),
                        "{na}+{nb}: moment {i}: {:?} vs {m:?}",
                        after.moment_nm[i]
                    );
                }
                assert!(close(after.angle_rad[i], before.angle_rad[i], 1.0, tol));
                assert!(close(after.vertical_angle_rad[i], before.vertical_angle_rad[i], 1.0, tol));
                assert!(close(after.friction_force_n[i], before.friction_force_n[i], 0.32 * force_scale, tol));
                assert!(close(after.align_torque_nm[i], before.align_torque_nm[i], moment_scale, tol));
            }
            assert!(close(after.coupler_force_n, before.coupler_force_n, force_scale, tol));
            assert!(close(after.compression_m, before.compression_m, 0.1, tol));
            assert!(close(after.compression_rate_mps, before.compression_rate_mps, 1.0, tol));
        }
    }
}

#[test]
fn translation_leaves_the_loads_unchanged() {
    check_rigid_motion(41, |rng| {
        let t = Vector3::new(rng.uniform(-200.0, 200.0), rng.uniform(-200.0, 200.0), rng.uniform(-20.0, 20.0));
        (Rotation3::identity(), t)
    });
}

#[test]
fn rotation_about_the_world_z_axis_rotates_the_loads() {
    check_rigid_motion(42, |rng| {
        let q = Rotation3::from_axis_angle(&Vector3::z_axis(), rng.uniform(-3.14, 3.14));
        (q, Vector3::zeros())
    });
}

#[test]
fn general_3d_rotation_and_translation_rotate_the_loads() {
    check_rigid_motion(43, |rng| {
        // Pitch of the composed attitude kept away from +/-90 deg, where the Z-Y-X angles
        // are singular and their round-off would swamp the comparison.
        let q =
            Rotation3::from_euler_angles(rng.uniform(-3.14, 3.14), rng.uniform(-1.2, 1.2), rng.uniform(-3.14, 3.14));
        let t = Vector3::new(rng.uniform(-50.0, 50.0), rng.uniform(-50.0, 50.0), rng.uniform(-50.0, 50.0));
        (q, t)
    });
}

// ---------------------------------------------------------------------------------------
// 6. Stick-slip through the connection
// ---------------------------------------------------------------------------------------

/// A 13A pair in steady buff; the rear body yaws slowly about its own pivot (so the rod, the
/// compression and the front angle stay put and only theta_b changes, by minus the yaw).
/// Committing each step with step_held: the friction force grows linearly (stick) and stays
/// below mu F until the rotation reaches z0 / R_f, then equals mu F (slip); on reversal it
/// sticks again for 2 z0 / R_f; in draft it is zero and the pair is released.
#[test]
fn stick_slip_through_the_connection() {
    let conn = connection("QKX100_13A", "QKX100_13A");
    let pair = preset("QKX100_13A").friction.unwrap();
    let stick = pair.stick_displacement_m / pair.radius_m;
    let g = conn.gear().half_gap_m();
    let c_b = conn.params().sides[1].pivot_m.x;
    let a = BodyState::default();
    let pivot_a = conn.params().sides[0].pivot_m;
    let x0 = g + 0.03;
    let pivot_b = pivot_a - Vector3::new(DEFAULT_LENGTH_M - x0, 0.0, 0.0);
    let body_b = |yaw: f64, rate: f64, shift: f64| {
        let rz = Rotation3::from_axis_angle(&Vector3::z_axis(), yaw);
        let position = pivot_b - rz * Vector3::new(c_b, 0.0, 0.0) - Vector3::new(shift, 0.0, 0.0);
        let w = Vector3::new(0.0, 0.0, rate);
        BodyState { position, yaw, velocity: w.cross(&(position - pivot_b)), angular_velocity: w, ..Default::default() }
    };
    let h = 1e-3;
    // Not a divisor of z0/R_f: no step lands on the stick/slip boundary itself.
    let dyaw = stick / 99.7;
    let rate = dyaw / h;
    let mut state = conn.initial_state(&a, &body_b(0.0, 0.0, 0.0)).unwrap();
    let f0 = conn.loads(&state, &a, &body_b(0.0, 0.0, 0.0)).unwrap().coupler_force_n;
    assert!(f0 > 100e3, "not in buff: {f0}");
    let limit = pair.coefficient * f0;

    // Forward: yaw 0 -> 3 z0/R_f.
    let mut first_slip = None;
    let mut yaw = 0.0;
    for k in 1..=300 {
        yaw = k as f64 * dyaw;
        let loads = conn.step_held(&mut state, &a, &body_b(yaw, rate, 0.0), h).unwrap();
        assert!(close(loads.coupler_force_n, f0, 1.0, 1e-9), "force not steady");
        assert!(close(loads.angle_rad[1], -yaw, 0.0, 1e-9));
        assert!(loads.friction_force_n[0].abs() <= 1e-9 * limit, "front pair moved");
        let fb = loads.friction_force_n[1];
        if yaw < stick {
            assert!(fb.abs() < limit, "slipping at {yaw} < {stick}");
            assert!(close(fb, -limit * yaw / stick, limit, 1e-9), "{fb}");
            assert!(loads.dissipated_power_w.abs() <= 1e-6, "power while sticking");
        } else {
            first_slip.get_or_insert(yaw);
            assert!(close(fb, -limit, 0.0, 1e-12), "{fb} vs {}", -limit);
            let p = limit * pair.radius_m * rate;
            assert!(close(loads.dissipated_power_w, p, 0.0, 1e-6), "power {}", loads.dissipated_power_w);
        }
    }
    let first_slip = first_slip.expect("never slipped");
    assert!(first_slip >= stick && first_slip < stick + dyaw);

    // Reverse: sticks over 2 z0/R_f (f goes from -mu F through 0 to +mu F), then slips.
    let top = yaw;
    for k in 1..=300 {
        yaw = top - k as f64 * dyaw;
        let back = top - yaw;
        let loads = conn.step_held(&mut state, &a, &body_b(yaw, -rate, 0.0), h).unwrap();
        let fb = loads.friction_force_n[1];
        if back < 2.0 * stick {
            assert!(fb.abs() < limit, "slipping on reversal after {back}");
            assert!(close(fb, -limit + limit * back / stick, limit, 1e-9));
        } else {
            assert!(close(fb, limit, 0.0, 1e-12));
        }
    }

    // Draft (b pulled back 60 mm, same yaw): no friction, and the commit releases the pair.
    let draft_b = body_b(yaw, 0.0, 0.06);
    let loads = conn.step_held(&mut state, &a, &draft_b, h).unwrap();
    assert!(loads.coupler_force_n < 0.0);
    assert_eq!(loads.friction_force_n, [0.0, 0.0]);
    assert_eq!((state.friction[0].s, state.friction[1].s), (0.0, 0.0));
    // Back in buff at the same angle: the pair starts again from zero.
    let loads = conn.loads(&state, &a, &body_b(yaw, 0.0, 0.0)).unwrap();
    assert!(loads.coupler_force_n > 0.0);
    assert!(loads.friction_force_n[1].abs() <= 1e-9 * limit);
}

// ---------------------------------------------------------------------------------------
// 7. Geometry errors
// ---------------------------------------------------------------------------------------

#[test]
fn impossible_geometry_is_an_error() {
    let conn = connection("DFC_E100", "QKX100_13A");
    let (a, b) = straight_pair();
    let pivot_a = conn.params().sides[0].pivot_m;
    let c_b = conn.params().sides[1].pivot_m.x;
    let l0 = DEFAULT_LENGTH_M;
    let with_rod_length = |d: f64| BodyState { position: b.position + Vector3::new(l0 - d, 0.0, 0.0), ..b };
    let state = ConnectionState::default();

    // Rod length: accepted inside [0.5, 1.5] L0, refused far outside.
    for d in [0.51 * l0, 1.49 * l0] {
        assert!(conn.loads(&state, &a, &with_rod_length(d)).is_ok(), "{d}");
    }
    for d in [0.3 * l0, 2.0 * l0, 10.0 * l0] {
        let bb = with_rod_length(d);
        let err = conn.loads(&state, &a, &bb).unwrap_err();
        match err {
            GeometryError::RodLength { length_m, nominal_m } => {
                assert!((length_m - d).abs() < 1e-9 && nominal_m == l0, "{err:?}");
            }
            other => panic!("expected RodLength, got {other:?}"),
        }
        assert!(err.to_string().contains("impossible geometry"), "{err}");
        assert_eq!(conn.initial_state(&a, &bb).unwrap_err(), err);
        let mut s = state;
        assert_eq!(conn.step_held(&mut s, &a, &bb, 1e-3).unwrap_err(), err);
        assert_eq!(s, state, "a failed step must not commit");
    }

    // Angle on side a: rod at +/-100 deg to body a (length L0); accepted at 89 deg.
    let rod_at = |deg: f64| {
        let (s, c) = deg.to_radians().sin_cos();
        let pivot_b = pivot_a - Vector3::new(c, s, 0.0) * l0;
        BodyState { position: pivot_b - Vector3::new(c_b, 0.0, 0.0), ..b }
    };
    assert!(conn.loads(&state, &a, &rod_at(89.0)).is_ok());
    for deg in [100.0, -100.0, 170.0] {
        let err = conn.loads(&state, &a, &rod_at(deg)).unwrap_err();
        match err {
            GeometryError::Angle { side, angle_rad } => {
                assert_eq!(side, 0);
                assert!((angle_rad.to_degrees() - deg).abs() < 1e-9, "{err:?}");
            }
            other => panic!("expected Angle, got {other:?}"),
        }
        let msg = err.to_string();
        assert!(msg.contains("impossible geometry") && msg.contains("side a"), "{msg}");
    }

    // Angle on side b only: a straight rod, body b yawed by 100 deg about its pivot.
    let yaw = 100f64.to_radians();
    let rz = Rotation3::from_axis_angle(&Vector3::z_axis(), yaw);
    let pivot_b = pivot_a - Vector3::new(l0, 0.0, 0.0);
    let yawed = BodyState { position: pivot_b - rz * Vector3::new(c_b, 0.0, 0.0), yaw, ..b };
    let err = conn.loads(&state, &a, &yawed).unwrap_err();
    match err {
        GeometryError::Angle { side, angle_rad } => {
            assert_eq!(side, 1);
            assert!((angle_rad + yaw).abs() < 1e-9, "{err:?}");
        }
        other => panic!("expected Angle, got {other:?}"),
    }
    let msg = err.to_string();
    assert!(msg.contains("impossible geometry") && msg.contains("side b"), "{msg}");

    // Non-finite inputs.
    let nan = BodyState { position: Vector3::new(f64::NAN, 0.0, 0.0), ..b };
    assert_eq!(conn.loads(&state, &a, &nan).unwrap_err(), GeometryError::NotFinite);
}

/// Body b placed at x = -C instead of -(C + L0) (L0 forgotten) puts the two pivots on top of
/// each other: D = 0 with finite inputs is impossible geometry, not a non-finite state.
#[test]
fn coincident_pivots_are_a_rod_length_error() {
    let conn = connection("DFC_E100", "DFC_E100");
    let a = BodyState::default();
    let b = BodyState { position: Vector3::new(-COUPLER_BASE_M, 0.0, 0.0), ..Default::default() };
    let err = conn.loads(&ConnectionState::default(), &a, &b).unwrap_err();
    assert!(matches!(err, GeometryError::RodLength { length_m, .. } if length_m == 0.0), "{err:?}");
    assert!(err.to_string().contains("impossible geometry"), "{err}");
}

/// A rod standing near vertical to a carbody (body pitched ~90 deg) has no horizontal angle.
#[test]
fn near_vertical_rod_is_impossible_geometry() {
    let conn = connection("QKX100_13A", "QKX100_13A");
    let a = BodyState { pitch: 1.5, ..Default::default() };
    let b = BodyState { position: Vector3::new(-(COUPLER_BASE_M + 1.66), 0.0, 0.0), ..Default::default() };
    let state = ConnectionState::default();
    let err = conn.loads(&state, &a, &b).unwrap_err();
    assert!(matches!(err, GeometryError::VerticalAngle { side: 0, .. } | GeometryError::RodLength { .. }), "{err}");
    assert!(err.to_string().contains("impossible geometry"));
}

// ---------------------------------------------------------------------------------------
// 8. The analytic Jacobian (forward-mode AD) against central differences
// ---------------------------------------------------------------------------------------

/// The docs/model.md §6 outputs that are functions of the inputs (coupler.dissipatedEnergy is state).
const OUTPUTS: usize = 26;
const OUTPUT_NAMES: [&str; OUTPUTS] = [
    "a.Fx",
    "a.Fy",
    "a.Fz",
    "b.Fx",
    "b.Fy",
    "b.Fz",
    "a.Mx",
    "a.My",
    "a.Mz",
    "b.Mx",
    "b.My",
    "b.Mz",
    "coupler.force",
    "coupler.compression",
    "coupler.compressionRate",
    "a.angle",
    "b.angle",
    "a.verticalAngle",
    "b.verticalAngle",
    "a.alignTorque",
    "b.alignTorque",
    "a.frictionForce",
    "b.frictionForce",
    "a.gearTravel",
    "b.gearTravel",
    "coupler.dissipatedPower",
];

fn outputs(l: &Loads) -> [f64; OUTPUTS] {
    let (f, m) = (&l.force_n, &l.moment_nm);
    [
        f[0].x,
        f[0].y,
        f[0].z,
        f[1].x,
        f[1].y,
        f[1].z,
        m[0].x,
        m[0].y,
        m[0].z,
        m[1].x,
        m[1].y,
        m[1].z,
        l.coupler_force_n,
        l.compression_m,
        l.compression_rate_mps,
        l.angle_rad[0],
        l.angle_rad[1],
        l.vertical_angle_rad[0],
        l.vertical_angle_rad[1],
        l.align_torque_nm[0],
        l.align_torque_nm[1],
        l.friction_force_n[0],
        l.friction_force_n[1],
        l.gear_travel_m[0],
        l.gear_travel_m[1],
        l.dissipated_power_w,
    ]
}

/// Both bodies' inputs as one vector: a then b, each in docs/model.md §6 order (x y z roll pitch yaw
/// vx vy vz wx wy wz).
const INPUTS: usize = 2 * kinematics::BODY_INPUTS;

fn input_vector(a: &BodyState, b: &BodyState) -> [f64; INPUTS] {
    let (ua, ub) = (a.to_array(), b.to_array());
    std::array::from_fn(|k| if k < 12 { ua[k] } else { ub[k - 12] })
}

fn bodies(u: &[f64; INPUTS]) -> (BodyState, BodyState) {
    let half = |o: usize| -> [f64; 12] { std::array::from_fn(|k| u[o + k]) };
    (BodyState::from_array(&half(0)), BodyState::from_array(&half(12)))
}

/// Difference step per input: 1e-4 m and m/s, 1e-5 rad and rad/s (a rotation of 1e-5 rad
/// moves a pivot by 8e-5 m). Smaller steps drown the differences in round-off: the outputs
/// carry an absolute error of about 1e-15 x 17 m (the body coordinates) times the stiffness.
fn fd_step(k: usize) -> f64 {
    match k % 12 {
        0..=2 | 6..=8 => 1e-4,
        _ => 1e-5,
    }
}

/// The step along direction d: the largest t for which no input moves by more than its step.
fn fd_step_along(d: &[f64; INPUTS]) -> f64 {
    (0..INPUTS).filter(|&k| d[k] != 0.0).map(|k| fd_step(k) / d[k].abs()).fold(f64::INFINITY, f64::min)
}

/// Combined shift velocity e of the connection's gears (1 when both sides are Rigid).
fn shift_velocity(conn: &Connection) -> f64 {
    let e: f64 =
        conn.params().sides.iter().filter_map(|s| s.system.draft_gear.as_ref()).map(|g| g.shift_velocity_mps).sum();
    if e > 0.0 {
        e
    } else {
        1.0
    }
}

/// Whether the difference stencil (inputs moved by up to +-2t along the direction of the dual
/// rod) could reach a kink of one of the piecewise laws. Every kinked quantity q must be
/// farther from its kinks than max(margin, 4 |dq/dt| t), twice the stencil's reach: the
/// slack edges x = +-g, the gear-curve breakpoints in s (the table points, the preload point,
/// the start of rigid impact), the band edges w = 0, +-e, the angles 0, +-alpha, +-beta (or
/// the stop angle), the shoulder's switch between the elastic ramp and F+ L, the stick-slip
/// clamp s* = +-1, the sign of the slip rate while slipping, and the printed friction band's
/// edges. (F = 0 happens only at the slack edges.) Returns the first quantity that is too close.
fn near_kink(
    conn: &Connection,
    state: &ConnectionState,
    rod: &kinematics::Rod<Dual>,
    force: Dual,
    t: f64,
) -> Option<&'static str> {
    let mut hit = None;
    let mut check = |name: &'static str, q: Dual, kinks: &[f64], margin: f64| {
        let reach = margin.max(4.0 * q.eps.abs() * t);
        if kinks.iter().any(|&k| (q.re - k).abs() < reach) {
            hit.get_or_insert(name);
        }
    };
    let g = conn.gear().half_gap_m();
    check("slack edge", rod.compression_m, &[-g, g], 1e-5);
    // What the gears see (with the ThroughGear bumps).
    let (x, v) = conn.gear_compression(rod);
    check("gear slack edge", x, &[-g, g], 1e-5);
    if x.re.abs() > g {
        let sigma = x.re.signum();
        let breakpoints: Vec<f64> =
            conn.gear().loading().breakpoints().chain(conn.gear().unloading().breakpoints()).map(|p| p.0).collect();
        check("gear breakpoint", x * sigma - g, &breakpoints, 1e-5);
        let e = shift_velocity(conn);
        check("band edge", v * sigma, &[-e, 0.0, e], 1e-5);
        // The followers split the rod's travel (without the bumps) on the same curves.
        if let Some(f) = &rod.followers {
            check("follower split breakpoint", f.travel_m.abs(), &breakpoints, 1e-5);
        }
    }
    for i in 0..2 {
        let system = &conn.params().sides[i].system;
        let theta = rod.angle_rad[i];
        match system.angling {
            AnglingMechanism::AligningShoulder {
                free_angle_rad: alpha,
                max_angle_rad: beta,
                stiffness_n_per_rad: k_c,
                model,
                ..
            } => {
                check("shoulder angle", theta, &[-beta, -alpha, 0.0, alpha, beta], 1e-5);
                if model == ShoulderModel::Continuous && theta.re.abs() > alpha && force.re > 0.0 {
                    // k_c L (|theta| - alpha) = F L, in angle units.
                    check("shoulder limit", theta.abs() - alpha - force / k_c, &[0.0], 1e-5);
                }
            }
            AnglingMechanism::Stop { free_angle_rad, .. } => {
                check("stop angle", theta, &[-free_angle_rad, 0.0, free_angle_rad], 1e-5)
            }
            AnglingMechanism::Free => {}
        }
        if let (Some(pair), true) = (&system.friction, force.re > 0.0) {
            let rate = rod.angle_rate_radps[i];
            match pair.model {
                FrictionModel::StickSlip => {
                    let fs = &state.friction[i];
                    let raw = (theta - fs.theta_ref_rad) * (pair.radius_m / pair.stick_displacement_m) + fs.s;
                    check("stick-slip clamp", raw, &[-1.0, 1.0], 1e-5);
                    if raw.re.abs() >= 1.0 {
                        check("slip rate sign", rate, &[0.0], 1e-5);
                    }
                }
                FrictionModel::AsPrinted => check(
                    "printed friction band",
                    rate * (pair.radius_m / pair.kinetic_velocity_mps),
                    &[-1.0, 1.0],
                    1e-5,
                ),
                FrictionModel::ElasticSlip => {
                    let fs = &state.friction[i];
                    let trial =
                        ((theta - fs.theta_ref_rad) * pair.radius_m + fs.elastic_m) * pair.stick_stiffness_n_per_m;
                    let ratio = trial / (force * pair.coefficient);
                    check("elastic slip clamp", ratio, &[-1.0, 1.0], 1e-5);
                    if ratio.re.abs() >= 1.0 {
                        check("slip rate sign", rate, &[0.0], 1e-5);
                    }
                }
            }
        }
    }
    hit
}

/// The error's denominator is max(|fd|, SCALE_FRACTION x the output's largest sensitivity to
/// any one input at that state, FLOOR): an entry far below the output's own sensitivities is
/// measured against them, since differences resolve it only to their round-off.
const SCALE_FRACTION: f64 = 1e-3;

/// An absolute floor per output, 1e-3 of a typical sensitivity [SI units of the output per
/// SI unit of the input]: forces and moments 1e3 (typical 1e6 N per m, rad, m/s or rad/s),
/// lengths, rates and angles 1e-3 (typical 1 per unit), power 1e3 W (typical 1e6 W per
/// unit). It matters only where every sensitivity of an output is at round-off level, e.g.
/// the power of a gear whose loading and unloading tails coincide (u - l is round-off).
const FLOOR: [f64; OUTPUTS] = [
    1e3, 1e3, 1e3, 1e3, 1e3, 1e3, 1e3, 1e3, 1e3, 1e3, 1e3, 1e3, 1e3, 1e-3, 1e-3, 1e-3, 1e-3, 1e-3, 1e-3, 1e3, 1e3, 1e3,
    1e3, 1e-3, 1e-3, 1e3,
];

const JACOBIAN_TOLERANCE: f64 = 1e-6;

#[derive(Default)]
struct JacobianStats {
    /// Largest error per output: (relative error, derivative by AD, by differences, direction).
    worst: Vec<(f64, f64, f64, String)>,
    /// Largest plain relative error |ad - fd| / |fd| over the entries above the floors.
    worst_plain: f64,
    checked: usize,
    rejected: std::collections::BTreeMap<&'static str, usize>,
    /// Accepted states per regime (coverage).
    regimes: std::collections::BTreeMap<&'static str, usize>,
}

/// At random 3-D states away from every kink, the directional derivative of every output by
/// `loads_derivative` equals differences of `loads` along each of the 24 unit input
/// directions and along 4 random unit directions, and the dual evaluation's values equal
/// `loads` exactly. Differences: Richardson-extrapolated central differences
/// (4 D(t) - D(2t)) / 3, D(t) = (y(u + t d) - y(u - t d)) / 2t, truncation O(t^4).
fn check_jacobian(conn: &Connection, seed: u64, states: usize, stats: &mut JacobianStats) {
    let mut rng = Rng::new(seed);
    // Compression up to +-0.25 m: slack, buff, draft and the rigid-impact zone.
    let draw = Draw { planar: false, yaw_amp: 0.045, compression: (-0.25, 0.25) };
    let (g, e) = (conn.gear().half_gap_m(), shift_velocity(conn));
    stats.worst = vec![(0.0, 0.0, 0.0, String::new()); OUTPUTS];
    let (mut accepted, mut drawn) = (0, 0);
    while accepted < states {
        drawn += 1;
        assert!(drawn <= 10 * states, "too many states near kinks: {:?}", stats.rejected);
        let (a, b) = random_pair(&mut rng, conn, draw);
        let rod = conn.rod(&a, &b).unwrap();
        let state = random_friction(&mut rng, conn, &rod);
        let values = conn.loads(&state, &a, &b).unwrap();
        let mut dirs: Vec<(String, [f64; INPUTS])> = (0..INPUTS)
            .map(|k| (format!("unit {k}"), std::array::from_fn(|j| if j == k { 1.0 } else { 0.0 })))
            .collect();
        for r in 0..4 {
            // Uniform on the unit sphere of R^24: normalised Gaussian components (Box-Muller).
            let gauss: [f64; INPUTS] = std::array::from_fn(|_| {
                let (u1, u2) = (1.0 - rng.next_f64(), rng.next_f64());
                (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
            });
            let norm = gauss.iter().map(|x| x * x).sum::<f64>().sqrt();
            dirs.push((format!("random {r}"), gauss.map(|x| x / norm)));
        }
        let mut near = None;
        let mut derivatives = Vec::with_capacity(dirs.len());
        for (_, d) in &dirs {
            let (da, db) = bodies(d);
            let (re, dl) = conn.loads_derivative(&state, &a, &b, &da, &db).unwrap();
            assert_eq!(re, values, "the dual evaluation's values differ from loads()");
            let drod = conn.rod_unchecked([&a.lift(&da), &b.lift(&db)]);
            let force = Dual::new(values.coupler_force_n, dl.coupler_force_n);
            near = near.or(near_kink(conn, &state, &drod, force, fd_step_along(d)));
            derivatives.push(dl);
        }
        if let Some(reason) = near {
            *stats.rejected.entry(reason).or_insert(0) += 1;
            continue;
        }
        accepted += 1;
        let x = values.compression_m;
        let mut regimes = vec![if x.abs() <= g {
            "slack"
        } else if x > 0.0 {
            "buff"
        } else {
            "draft"
        }];
        if x.abs() - g > conn.gear().max_travel_m() {
            regimes.push("rigid impact");
        }
        if x.abs() > g {
            regimes.push(if values.compression_rate_mps.abs() < e { "in band" } else { "band saturated" });
        }
        if values.align_torque_nm.iter().any(|&t| t != 0.0) {
            regimes.push("angling torque");
        }
        for (side, fr) in conn.params().sides.iter().zip(&values.friction) {
            match (&side.system.friction, fr.force_n != 0.0) {
                (Some(pair), true) if pair.model == FrictionModel::StickSlip => {
                    regimes.push(if fr.s_star.abs() < 1.0 { "friction sticking" } else { "friction at the limit" })
                }
                (Some(pair), true) if pair.model == FrictionModel::ElasticSlip => {
                    let limit = pair.coefficient * values.coupler_force_n;
                    regimes.push(if fr.force_n.abs() < limit { "friction sticking" } else { "friction at the limit" })
                }
                (Some(_), true) => regimes.push("printed friction"),
                _ => {}
            }
        }
        for r in regimes {
            *stats.regimes.entry(r).or_insert(0) += 1;
        }
        // Scale of output j at this state: its largest sensitivity to any one input.
        let scale: [f64; OUTPUTS] =
            std::array::from_fn(|j| derivatives[..INPUTS].iter().map(|dl| outputs(dl)[j].abs()).fold(0.0, f64::max));
        let u = input_vector(&a, &b);
        for ((label, d), dl) in dirs.iter().zip(&derivatives) {
            let t = fd_step_along(d);
            let at = |m: f64| {
                let (pa, pb) = bodies(&std::array::from_fn(|k| u[k] + m * t * d[k]));
                outputs(&conn.loads(&state, &pa, &pb).unwrap())
            };
            let (p1, m1, p2, m2) = (at(1.0), at(-1.0), at(2.0), at(-2.0));
            let ad = outputs(dl);
            for j in 0..OUTPUTS {
                let (d1, d2) = ((p1[j] - m1[j]) / (2.0 * t), (p2[j] - m2[j]) / (4.0 * t));
                let fd = (4.0 * d1 - d2) / 3.0;
                let floor = (SCALE_FRACTION * scale[j]).max(FLOOR[j]);
                let rel = if ad[j] == fd { 0.0 } else { (ad[j] - fd).abs() / fd.abs().max(floor) };
                if rel > stats.worst[j].0 {
                    stats.worst[j] = (rel, ad[j], fd, label.clone());
                }
                if fd.abs() >= floor && ad[j] != fd {
                    stats.worst_plain = stats.worst_plain.max((ad[j] - fd).abs() / fd.abs());
                }
                assert!(
                    rel <= JACOBIAN_TOLERANCE,
                    "d {} along {label}: AD {} vs differences {fd} (relative error {rel:.2e})\na = {a:?}\nb = {b:?}\n{state:?}",
                    OUTPUT_NAMES[j],
                    ad[j]
                );
            }
            stats.checked += 1;
        }
    }
}

#[test]
fn jacobian_matches_finite_differences_at_random_3d_states() {
    use Kinematics::{FixedPivots, Followers};
    let cases: [(&str, &str, ShoulderModel, FrictionModel, Kinematics); 11] = [
        ("DFC_E100", "DFC_E100", ShoulderModel::Continuous, FrictionModel::StickSlip, FixedPivots),
        ("DFC_E100", "DFC_E100", ShoulderModel::AsPrinted, FrictionModel::StickSlip, FixedPivots),
        ("QKX100_13A", "QKX100_13A", ShoulderModel::Continuous, FrictionModel::StickSlip, FixedPivots),
        ("QKX100_13A", "QKX100_13A", ShoulderModel::Continuous, FrictionModel::AsPrinted, FixedPivots),
        ("DFC_E100", "QKX100_13A", ShoulderModel::Continuous, FrictionModel::StickSlip, FixedPivots),
        ("DFC_E100", "QKX100_13A", ShoulderModel::Continuous, FrictionModel::AsPrinted, FixedPivots),
        ("DFC_E100", "DFC_E100", ShoulderModel::ThroughGear, FrictionModel::StickSlip, FixedPivots),
        ("QKX100_13A", "QKX100_13A", ShoulderModel::Continuous, FrictionModel::ElasticSlip, FixedPivots),
        ("DFC_E100", "DFC_E100", ShoulderModel::Continuous, FrictionModel::StickSlip, Followers),
        ("DFC_E100", "DFC_E100", ShoulderModel::ThroughGear, FrictionModel::StickSlip, Followers),
        ("DFC_E100", "QKX100_13A", ShoulderModel::ThroughGear, FrictionModel::ElasticSlip, Followers),
    ];
    let mut overall: f64 = 0.0;
    for (seed, (na, nb, shoulder, friction, kin)) in cases.into_iter().enumerate() {
        let conn = connection_with(na, nb, shoulder, friction, kin);
        let mut stats = JacobianStats::default();
        check_jacobian(&conn, 80 + seed as u64, 500, &mut stats);
        let worst = stats.worst.iter().map(|w| w.0).fold(0.0, f64::max);
        overall = overall.max(worst);
        println!(
            "{na}+{nb} {shoulder:?}/{friction:?}/{kin:?}: {} directional derivatives x {OUTPUTS} outputs, largest error \
             {worst:.2e} (plain relative, above the floors: {:.2e}); states {:?}; rejected near kinks {:?}",
            stats.checked, stats.worst_plain, stats.regimes, stats.rejected
        );
        for (j, (rel, ad, fd, label)) in stats.worst.iter().enumerate() {
            println!("  {:24} {rel:9.2e}  AD {ad:14.7e}  differences {fd:14.7e}  ({label})", OUTPUT_NAMES[j]);
        }
        for regime in ["slack", "buff", "draft", "rigid impact", "in band", "band saturated", "angling torque"] {
            assert!(stats.regimes.get(regime).copied().unwrap_or(0) > 0, "{na}+{nb}: no state in {regime}");
        }
        if nb == "QKX100_13A" {
            let friction_regimes: &[&str] = match friction {
                FrictionModel::StickSlip | FrictionModel::ElasticSlip => {
                    &["friction sticking", "friction at the limit"]
                }
                FrictionModel::AsPrinted => &["printed friction"],
            };
            for &regime in friction_regimes {
                assert!(stats.regimes.get(regime).copied().unwrap_or(0) > 0, "{na}+{nb}: no state with {regime}");
            }
        }
    }
    println!("largest error over all cases: {overall:.2e} (tolerance {JACOBIAN_TOLERANCE:.0e})");
}

/// The values of a dual evaluation are the f64 path's, bit for bit, at random states of every
/// kind (kinks included: nothing is excluded here), and impossible geometry is the same error.
#[test]
fn dual_values_equal_the_f64_path_exactly() {
    let mut rng = Rng::new(91);
    let wide = Draw { planar: false, yaw_amp: 0.06, compression: (-0.3, 0.3) };
    for (label, conn) in connections_with_all_laws(KINDS.into_iter().chain([("Rigid", "Rigid")]), &ALL_KINEMATICS) {
        for k in 0..400 {
            let (a, b) = random_pair(&mut rng, &conn, if k % 2 == 0 { WIDE } else { wide });
            let rod = conn.rod(&a, &b).unwrap();
            let state = random_friction(&mut rng, &conn, &rod);
            let d: [f64; INPUTS] = std::array::from_fn(|_| rng.uniform(-1.0, 1.0));
            let (da, db) = bodies(&d);
            let (values, _) = conn.loads_derivative(&state, &a, &b, &da, &db).unwrap();
            assert_eq!(values, conn.loads(&state, &a, &b).unwrap(), "{label}");
        }
    }
    // Exactly on the slack edge and on a table breakpoint.
    let conn = connection("DFC_E100", "QKX100_13A");
    let (a, b) = straight_pair();
    let g = conn.gear().half_gap_m();
    for x in [g, -g, g + conn.gear().loading().breakpoints().nth(3).unwrap().0] {
        let b = BodyState { position: b.position + Vector3::new(x, 0.0, 0.0), ..b };
        let state = ConnectionState::default();
        let (values, _) = conn.loads_derivative(&state, &a, &b, &BodyState::unit(0), &BodyState::unit(6)).unwrap();
        assert_eq!(values, conn.loads(&state, &a, &b).unwrap());
    }
    // Impossible geometry: the same error as loads().
    let far = BodyState { position: b.position - Vector3::new(5.0, 0.0, 0.0), ..b };
    let state = ConnectionState::default();
    let unit = BodyState::unit(0);
    assert_eq!(
        conn.loads_derivative(&state, &a, &far, &unit, &unit).unwrap_err(),
        conn.loads(&state, &a, &far).unwrap_err()
    );
    let nan = BodyState { position: Vector3::new(f64::NAN, 0.0, 0.0), ..b };
    assert_eq!(conn.loads_derivative(&state, &a, &nan, &unit, &unit).unwrap_err(), GeometryError::NotFinite);
}

// ---------------------------------------------------------------------------------------
// 9. The paper's mechanism: followers, ThroughGear shoulder, ElasticSlip friction pair
// ---------------------------------------------------------------------------------------

/// Every law and both kinematics at random 3-D states: action equals reaction, the moments
/// about any point balance, the force along the rod is the rod force, and with fixed pivots
/// that is the gear force.
#[test]
fn every_law_and_kinematics_balances_at_random_3d_states() {
    let mut rng = Rng::new(101);
    for (label, conn) in connections_with_all_laws(KINDS, &ALL_KINEMATICS) {
        let mut moved = 0;
        for _ in 0..2_000 {
            let (a, b) = random_pair(&mut rng, &conn, WIDE);
            let rod = conn.rod(&a, &b).unwrap();
            let state = random_friction(&mut rng, &conn, &rod);
            let loads = conn.loads(&state, &a, &b).unwrap();
            let [fa, fb] = loads.force_n;
            assert_eq!(fa, -fb, "{label}: action != reaction");
            let p = Vector3::new(rng.uniform(-50.0, 50.0), rng.uniform(-50.0, 50.0), rng.uniform(-10.0, 10.0));
            let (mut total, mut magnitude) = (Vector3::zeros(), 0.0);
            for (i, origin) in [a.position, b.position].iter().enumerate() {
                let arm = (origin - p).cross(&loads.force_n[i]);
                total += arm + loads.moment_nm[i];
                magnitude += arm.norm() + loads.moment_nm[i].norm();
            }
            assert!(total.norm() <= 1e-9 * magnitude.max(1.0), "{label}: moment about P {total:?}");
            let along = fa.dot(&rod.direction);
            assert!((along - loads.rod_force_n).abs() <= 1e-12 * fa.norm().max(1.0), "{label}");
            match rod.followers {
                None => assert_eq!(loads.rod_force_n, loads.coupler_force_n, "{label}"),
                Some(f) => {
                    moved += 1;
                    // The pivots moved by the travel X, which the rod's compression includes.
                    let fixed = conn.params().sides.iter().map(|s| s.pivot_m).collect::<Vec<_>>();
                    let shift = |i: usize, body: &BodyState| {
                        (rod.pivot[i] - (body.position + rotation(body) * fixed[i])).norm()
                    };
                    assert!((shift(0, &a) + shift(1, &b) - f.travel_m.abs()).abs() < 1e-9, "{label}");
                }
            }
        }
        if label.contains("Followers") && !label.starts_with("Rigid") {
            assert!(moved > 500, "{label}: {moved} states with moved pivots");
        }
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
    for (label, conn) in connections_with_all_laws(KINDS, &ALL_KINEMATICS) {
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
        for gear in [DraftGearModel::VelocityBand, DraftGearModel::Friction] {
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

/// With no gear travel the followers are today's fixed pivots: in the slack (where the gears
/// do not move) every output equals the fixed pivots' bit for bit at random 3-D states, with
/// the angling torques and friction states active, and the paper's planar equations at
/// planar states; with both sides Rigid (no follower) everywhere.
#[test]
fn followers_reduce_to_fixed_pivots_without_gear_travel() {
    let mut rng = Rng::new(104);
    let slack = Draw { compression: (-0.0049, 0.0049), ..WIDE };
    let planar_slack = Draw { planar: true, ..slack };
    for (na, nb) in KINDS.into_iter().chain([("Rigid", "Rigid")]) {
        for shoulder in SHOULDER_MODELS {
            for friction in FRICTION_MODELS {
                let fixed = connection_with(na, nb, shoulder, friction, Kinematics::FixedPivots);
                let followers = connection_with(na, nb, shoulder, friction, Kinematics::Followers);
                let rigid = na == "Rigid" && nb == "Rigid";
                for k in 0..500 {
                    let draw = if rigid {
                        WIDE
                    } else if k % 2 == 0 {
                        slack
                    } else {
                        planar_slack
                    };
                    let (a, b) = random_pair(&mut rng, &fixed, draw);
                    let rod = fixed.rod(&a, &b).unwrap();
                    let state = random_friction(&mut rng, &fixed, &rod);
                    let l = followers.loads(&state, &a, &b).unwrap();
                    assert_eq!(l, fixed.loads(&state, &a, &b).unwrap(), "{na}+{nb} {shoulder:?}/{friction:?}");
                    if draw.planar {
                        let planar = |s: &BodyState| PlanarBody {
                            x: s.position.x,
                            y: s.position.y,
                            yaw: s.yaw,
                            vx: s.velocity.x,
                            vy: s.velocity.y,
                            yaw_rate: s.angular_velocity.z,
                        };
                        let p = fixed.loads_planar(&state, &planar(&a), &planar(&b));
                        let scale = l.force_n[0].norm().max(1e3);
                        for i in 0..2 {
                            assert!((l.force_n[i] - p.force_n[i]).norm() <= 1e-9 * scale);
                            assert!((l.moment_nm[i] - p.moment_nm[i]).norm() <= 1e-9 * 10.0 * scale);
                        }
                    }
                }
            }
        }
    }
}

/// Beyond the slack on a straight train (every angle zero) the followers change nothing but
/// where the pivots are: the same gear force, the rod force equal to it, each pivot moved
/// inward by its gear's half of the travel (identical gears), the pivot distance L0 - g.
#[test]
fn followers_on_a_straight_train_move_the_pivots_by_the_gear_travel() {
    let fixed = connection("DFC_E100", "DFC_E100");
    let followers = connection_with(
        "DFC_E100",
        "DFC_E100",
        ShoulderModel::Continuous,
        FrictionModel::StickSlip,
        Kinematics::Followers,
    );
    let (a, b0) = straight_pair();
    let g = DEFAULT_GAP_M / 2.0;
    for x in [0.006, 0.03, 0.1, 0.3, -0.02, -0.2] {
        let b = BodyState { position: b0.position + Vector3::new(x, 0.0, 0.0), ..b0 };
        let (lf, lx) = (
            followers.loads(&ConnectionState::default(), &a, &b).unwrap(),
            fixed.loads(&ConnectionState::default(), &a, &b).unwrap(),
        );
        assert!(close(lf.coupler_force_n, lx.coupler_force_n, 1.0, 1e-12), "{x}");
        assert!(close(lf.rod_force_n, lf.coupler_force_n, 1.0, 1e-12));
        assert!(close(lf.compression_m, x, 1.0, 1e-12));
        let rod = followers.rod(&a, &b).unwrap();
        let sigma = x.signum();
        assert!(close(rod.length_m, DEFAULT_LENGTH_M - sigma * g, 1.0, 1e-14));
        let half = (x - sigma * g) / 2.0;
        assert!(close(rod.pivot[0].x, -COUPLER_BASE_M / 2.0 + half, 1.0, 1e-14), "{}", rod.pivot[0].x);
        assert!(close(rod.pivot[1].x, b.position.x + COUPLER_BASE_M / 2.0 - half, 1.0, 1e-14));
    }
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

/// A side whose preload-ramp stiffness is so near zero that the series curves leave floating
/// point (a denormal, as a fuzzer set it) is refused when the connection is built.
#[test]
fn a_stiffness_whose_curves_leave_floating_point_is_refused() {
    let mut b = preset("DFC_E100");
    b.draft_gear.as_mut().expect("a gear").preload_ramp_stiffness_n_per_m = 3.6e-322;
    let err = Connection::new(ConnectionParams::new(preset("DFC_E100"), b)).unwrap_err();
    assert!(err.0.contains("stiffness too near zero"), "{err}");
}

/// Both kinematics refuse the same body states: with followers the pivot distance at rest is
/// what the range check bounds, not the distance after the followers moved (which is always
/// L0 -/+ the half gap). A fuzzer found bodies 1e155 m apart and a near-zero stiffness on side
/// b: the follower search overflowed and a table lookup panicked on the NaN. Now it is the
/// rod-length error of fixed pivots.
#[test]
fn both_kinematics_refuse_the_same_pivot_distances() {
    let soft = |kinematics: Kinematics| {
        let mut b = preset("DFC_E100");
        b.draft_gear.as_mut().expect("a gear").preload_ramp_stiffness_n_per_m = 1e-250;
        let mut params = ConnectionParams::new(preset("DFC_E100"), b);
        params.kinematics = kinematics;
        Connection::new(params).unwrap()
    };
    let (a, b) = straight_pair();
    let state = ConnectionState::default();
    let unit = BodyState::unit(0);
    for shift in [1e150, -1e150, 0.6 * DEFAULT_LENGTH_M, -0.6 * DEFAULT_LENGTH_M] {
        let far = BodyState { position: b.position + Vector3::new(shift, 0.0, 0.0), ..b };
        let fixed = soft(Kinematics::FixedPivots).loads(&state, &a, &far).unwrap_err();
        assert!(matches!(fixed, GeometryError::RodLength { .. }), "{fixed:?}");
        let followers = soft(Kinematics::Followers);
        assert_eq!(followers.loads(&state, &a, &far).unwrap_err(), fixed, "shift {shift:e}");
        assert_eq!(followers.loads_derivative(&state, &a, &far, &unit, &unit).unwrap_err(), fixed);
    }
    // Within the range the soft side takes the travel at a force near zero.
    let near = BodyState { position: b.position + Vector3::new(0.1, 0.0, 0.0), ..b };
    let loads = soft(Kinematics::Followers).loads(&state, &a, &near).unwrap();
    assert!(loads.coupler_force_n.abs() < 1e-150 && loads.gear_travel_m[1] > 0.09, "{loads:?}");
    // A non-finite body is still reported as such with followers.
    let nan = BodyState { yaw: f64::NAN, ..near };
    assert_eq!(soft(Kinematics::Followers).loads(&state, &a, &nan).unwrap_err(), GeometryError::NotFinite);
}
