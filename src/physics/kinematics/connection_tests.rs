//! The kinematics through a connection (docs/model.md §4.2, §4.3): the rod's rates against
//! finite differences, and the followers against fixed pivots.

// The tests sample angles in (-3.14, 3.14): a range, not an approximation of pi.
#![allow(clippy::approx_constant)]

use crate::physics::connection::{COUPLER_BASE_M, DEFAULT_GAP_M, DEFAULT_LENGTH_M};
use crate::physics::test_rng::Rng;
use crate::physics::test_support::*;
use crate::physics::*;
use nalgebra::Vector3;

// ---------------------------------------------------------------------------------------
// Rates against finite differences
// ---------------------------------------------------------------------------------------

/// Central differences of x and theta_i along the motion agree with the rod's rates.
/// `general`: angular velocities with roll/pitch components (attitude by the exponential
/// map); otherwise world-z angular velocities only, for which yaw(t) = yaw + r t exactly.
fn check_rates(general: bool, seed: u64) {
    let mut rng = Rng::new(seed);
    let dt = 1e-4;
    for (na, nb) in KINDS {
        for kin in Kinematics::ALL {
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
        for shoulder in ShoulderModel::ALL {
            for friction in FrictionModel::ALL {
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

/// The longitudinal fast path (docs/model.md §4.4) is the general path bit for bit on every
/// longitudinal state (every field of the rod, the signs of its zeros included): in the
/// slack, beyond it in buff and draft, past full travel, with velocities of either sign,
/// +-0 among them, for every kind (identical and different gears, a Rigid side) and both
/// kinematics; and a state with any lateral, vertical or angular input (even -0) takes the
/// general path.
#[test]
fn the_longitudinal_rod_is_the_general_rod_bit_for_bit() {
    let mut rng = Rng::new(41);
    let (a0, b0) = straight_pair();
    let mut checked = 0;
    for (na, nb) in KINDS {
        for kin in Kinematics::ALL {
            let conn = connection_with(na, nb, ShoulderModel::Continuous, FrictionModel::StickSlip, kin);
            let followers = match kin {
                Kinematics::FixedPivots => None,
                Kinematics::Followers => Some((conn.gear().half_gap_m(), conn.gear())),
            };
            let pivots = [conn.params().sides[0].pivot_m, conn.params().sides[1].pivot_m];
            let length = conn.params().length_m;
            let speed = |rng: &mut Rng| match rng.uniform(0.0, 1.0) {
                u if u < 0.1 => 0.0,
                u if u < 0.2 => -0.0,
                _ => rng.uniform(-5.0, 5.0),
            };
            for _ in 0..3_000 {
                let shift = rng.uniform(-2e3, 2e3);
                let x = rng.uniform(-0.4, 0.4) * rng.uniform(0.0, 1.0);
                let mut a = a0;
                let mut b = b0;
                a.position.x += shift;
                b.position.x += shift + x;
                a.velocity.x = speed(&mut rng);
                b.velocity.x = speed(&mut rng);
                let fast = kinematics::rod_longitudinal([&a, &b], pivots, length, followers).expect("longitudinal");
                let general = conn.rod_unchecked([&a, &b]);
                assert_eq!(format!("{fast:?}"), format!("{general:?}"), "{na}+{nb} {kin:?} x = {x}");
                checked += 1;
                // Any other input set, even to -0, leaves the fast path.
                let mut off = a;
                match checked % 4 {
                    0 => off.position.y = -0.0,
                    1 => off.yaw = 1e-9,
                    2 => off.angular_velocity.x = -0.0,
                    _ => off.velocity.z = 1e-3,
                }
                assert!(kinematics::rod_longitudinal([&off, &b], pivots, length, followers).is_none());
            }
        }
    }
    assert_eq!(checked, KINDS.len() * 2 * 3_000);
}
