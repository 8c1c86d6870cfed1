//! Coupler kinematics (docs/model.md §4): the rod between the two pivots, its compression, and the
//! coupler angle relative to each carbody, from planar or full 6-DOF body states.

use super::draft_gear::SeriesGear;
use super::dual::{dot, mat_t_vec, mat_vec, zeros, Dual, Scalar};
use nalgebra::{Matrix3, Vector3};

/// Where the pivots sit (docs/model.md §4): the choice `Kinematics` of variables.toml.
pub use crate::choices::Kinematics;

/// A carbody's rigid-body state in the world frame (docs/model.md §6 inputs). `BodyState` (on `f64`) is
/// the input type; a `BodyState<Dual>` carries an input direction too (see [`BodyState::lift`]),
/// and a `BodyState` used as a direction holds the derivative of each of the 12 inputs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyState<S = f64> {
    /// Reference point O \[m\].
    pub position: Vector3<S>,
    /// Attitude: R = Rz(yaw) Ry(pitch) Rx(roll) \[rad\].
    pub roll: S,
    pub pitch: S,
    pub yaw: S,
    /// Velocity of O \[m/s\].
    pub velocity: Vector3<S>,
    /// Angular velocity in the world frame \[rad/s\].
    pub angular_velocity: Vector3<S>,
}

// Only for f64, so that `BodyState::default()` needs no type annotation.
impl Default for BodyState<f64> {
    #[inline]
    fn default() -> Self {
        BodyState {
            position: Vector3::zeros(),
            roll: 0.0,
            pitch: 0.0,
            yaw: 0.0,
            velocity: Vector3::zeros(),
            angular_velocity: Vector3::zeros(),
        }
    }
}

impl<S: Scalar> BodyState<S> {
    /// Body-to-world rotation Rz(yaw) Ry(pitch) Rx(roll), built as nalgebra's
    /// `Rotation3::from_euler_angles(roll, pitch, yaw)` builds it (the same operations, so the
    /// same `f64` results), but for any scalar.
    #[inline]
    pub fn rotation(&self) -> Matrix3<S> {
        // Roll and pitch are often exactly zero (planar hosts), and yaw too (longitudinal
        // hosts): sin(+-0) = +-0 and cos 0 = 1 need no libm call (the angle itself is the
        // sine, so even the sign of zero is libm's). A dual with a direction attached is not
        // zero and takes the full path.
        let sin_cos = |angle: S| if angle == S::zero() { (angle, S::from_f64(1.0)) } else { angle.sin_cos() };
        let (sr, cr) = sin_cos(self.roll);
        let (sp, cp) = sin_cos(self.pitch);
        let (sy, cy) = sin_cos(self.yaw);
        Matrix3::new(
            cy * cp,
            cy * sp * sr - sy * cr,
            cy * sp * cr + sy * sr,
            sy * cp,
            sy * sp * sr + cy * cr,
            sy * sp * cr - cy * sr,
            -sp,
            cp * sr,
            cp * cr,
        )
    }
}

/// Number of inputs of one body: x y z, roll pitch yaw, vx vy vz, wx wy wz.
pub const BODY_INPUTS: usize = 12;

impl BodyState {
    /// The state with the derivative direction `direction` attached: each input x_k becomes
    /// the dual number x_k + direction_k eps.
    #[inline]
    pub fn lift(&self, direction: &BodyState) -> BodyState<Dual> {
        let v = |x: &Vector3<f64>, d: &Vector3<f64>| {
            Vector3::new(Dual::new(x.x, d.x), Dual::new(x.y, d.y), Dual::new(x.z, d.z))
        };
        BodyState {
            position: v(&self.position, &direction.position),
            roll: Dual::new(self.roll, direction.roll),
            pitch: Dual::new(self.pitch, direction.pitch),
            yaw: Dual::new(self.yaw, direction.yaw),
            velocity: v(&self.velocity, &direction.velocity),
            angular_velocity: v(&self.angular_velocity, &direction.angular_velocity),
        }
    }

    /// The 12 inputs in docs/model.md §6 order: x y z roll pitch yaw vx vy vz wx wy wz.
    pub fn to_array(&self) -> [f64; BODY_INPUTS] {
        let (p, v, w) = (&self.position, &self.velocity, &self.angular_velocity);
        [p.x, p.y, p.z, self.roll, self.pitch, self.yaw, v.x, v.y, v.z, w.x, w.y, w.z]
    }

    /// The inverse of [`BodyState::to_array`].
    pub fn from_array(u: &[f64; BODY_INPUTS]) -> BodyState {
        BodyState {
            position: Vector3::new(u[0], u[1], u[2]),
            roll: u[3],
            pitch: u[4],
            yaw: u[5],
            velocity: Vector3::new(u[6], u[7], u[8]),
            angular_velocity: Vector3::new(u[9], u[10], u[11]),
        }
    }

    /// The unit direction of input k (docs/model.md §6 order, see [`BodyState::to_array`]).
    pub fn unit(k: usize) -> BodyState {
        let mut u = [0.0; BODY_INPUTS];
        u[k] = 1.0;
        BodyState::from_array(&u)
    }
}

/// A carbody in the plane (the paper's model): x, y, yaw and their rates.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlanarBody {
    pub x: f64,
    pub y: f64,
    pub yaw: f64,
    pub vx: f64,
    pub vy: f64,
    pub yaw_rate: f64,
}

impl PlanarBody {
    pub fn to_body_state(&self) -> BodyState {
        BodyState {
            position: Vector3::new(self.x, self.y, 0.0),
            yaw: self.yaw,
            velocity: Vector3::new(self.vx, self.vy, 0.0),
            angular_velocity: Vector3::new(0.0, 0.0, self.yaw_rate),
            ..Default::default()
        }
    }
}

/// Everything the force laws and the load assembly need about the rod (on `f64`, or on dual
/// numbers: then with its derivative along an input direction).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rod<S = f64> {
    /// Pivots P_a, P_b in the world frame \[m\].
    pub pivot: [Vector3<S>; 2],
    /// Reference points O_a, O_b \[m\] (for the moments).
    pub origin: [Vector3<S>; 2],
    /// D = |P_a - P_b| \[m\].
    pub length_m: S,
    /// n: unit vector P_b -> P_a.
    pub direction: Vector3<S>,
    /// x = L0 - D \[m\] and v = dx/dt \[m/s\].
    pub compression_m: S,
    pub compression_rate_mps: S,
    /// theta_i, dtheta_i/dt, vertical angle of the rod relative to body i.
    pub angle_rad: [S; 2],
    pub angle_rate_radps: [S; 2],
    pub vertical_angle_rad: [S; 2],
    /// Body i's z axis in the world frame (the axis of its angling torques).
    pub body_z: [Vector3<S>; 2],
    /// Followers kinematics beyond the slack: how the pivots moved (None: fixed pivots).
    pub followers: Option<FollowerTravel<S>>,
}

/// How the followers moved the pivots (docs/model.md §4.3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FollowerTravel<S = f64> {
    /// X: the travel beyond the slack that the rod imposes on the gears \[m\], signed like x.
    pub travel_m: S,
    /// D0: the pivot distance with the followers at rest \[m\] (what the geometry check bounds).
    pub rest_distance_m: S,
    /// w = d(P_a - P_b)/dX, world frame: how the pivot separation moves with X.
    pub separation_rate: Vector3<S>,
}

impl<S: Scalar> Rod<S> {
    /// Each scalar mapped (e.g. the values of a dual rod).
    pub fn map<T: Scalar>(&self, f: impl Fn(S) -> T) -> Rod<T> {
        let v = |x: &Vector3<S>| Vector3::new(f(x.x), f(x.y), f(x.z));
        let p = |x: &[S; 2]| [f(x[0]), f(x[1])];
        Rod {
            pivot: [v(&self.pivot[0]), v(&self.pivot[1])],
            origin: [v(&self.origin[0]), v(&self.origin[1])],
            length_m: f(self.length_m),
            direction: v(&self.direction),
            compression_m: f(self.compression_m),
            compression_rate_mps: f(self.compression_rate_mps),
            angle_rad: p(&self.angle_rad),
            angle_rate_radps: p(&self.angle_rate_radps),
            vertical_angle_rad: p(&self.vertical_angle_rad),
            body_z: [v(&self.body_z[0]), v(&self.body_z[1])],
            followers: self.followers.as_ref().map(|t| FollowerTravel {
                travel_m: f(t.travel_m),
                rest_distance_m: f(t.rest_distance_m),
                separation_rate: v(&t.separation_rate),
            }),
        }
    }
}

/// wrap(): maps an angle to (-pi, pi].
#[inline]
pub fn wrap(angle: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let w = angle - two_pi * (angle / two_pi).round();
    if w <= -std::f64::consts::PI {
        w + two_pi
    } else {
        w
    }
}

/// y.atan2(x), without the libm call for y exactly +-0 and x > 0 (a rod in line with the
/// body: the usual case), where atan2 is +-0, that is y itself.
#[inline]
fn atan2_of_positive_x<S: Scalar>(y: S, x: S) -> S {
    if y == S::zero() && x.re() > 0.0 {
        y
    } else {
        y.atan2(x)
    }
}

/// The 3-D rod from two 6-DOF states; `pivots` are the body-frame pivot positions p_a, p_b.
/// Generic over the scalar; the vector algebra performs nalgebra's `f64` operations in
/// nalgebra's order (`norm` as `sqrt(dot)`, matrix products as in its gemv).
#[inline]
pub fn rod_3d<S: Scalar>(bodies: [&BodyState<S>; 2], pivots: [Vector3<f64>; 2], length_m: f64) -> Rod<S> {
    let rot = [bodies[0].rotation(), bodies[1].rotation()];
    let arm = [mat_vec(&rot[0], &pivots[0]), mat_vec(&rot[1], &pivots[1])];
    rod_from_arms(bodies, &rot, arm, length_m, None)
}

/// Largest Newton iterations for the followers' travel (it converges in 3-5: the separation
/// is nearly linear in X) and the correction \[m\] at which it stops: 10 pm, above the rounding
/// floor of a 10-20 m pivot separation, where at 1e-13 m the iteration often ran all 50
/// iterations (the long train 19 times slower than with fixed pivots).
const FOLLOWER_ITERATIONS: usize = 50;
const FOLLOWER_TOLERANCE_M: f64 = 1e-11;

/// The 3-D rod with the followers (docs/model.md §4.3): beyond the slack each pivot moves
/// along its own body's x axis by its share of the travel X (`gear.follower_shares`), inward
/// in buff (a: +x, b: -x), outward in draft, and X is the root of |P_a(X) - P_b(X)| = L0 -+ g
/// (the rod keeps its length at the slack's edge). Inside the slack, or with no gear, the
/// pivots stay: the rod is [`rod_3d`]'s, bit for bit. Newton's iteration runs on the scalar
/// itself, so on dual numbers it converges to X's derivative too.
#[inline]
pub fn rod_followers<S: Scalar>(
    bodies: [&BodyState<S>; 2],
    pivots: [Vector3<f64>; 2],
    length_m: f64,
    half_gap_m: f64,
    gear: &SeriesGear,
) -> Rod<S> {
    let rot = [bodies[0].rotation(), bodies[1].rotation()];
    let arm = [mat_vec(&rot[0], &pivots[0]), mat_vec(&rot[1], &pivots[1])];
    let fixed = bodies[0].position + arm[0] - (bodies[1].position + arm[1]);
    let rest_distance_m = dot(&fixed, &fixed).sqrt();
    let x_fixed = S::from_f64(length_m) - rest_distance_m;
    if x_fixed.re().abs() <= half_gap_m || !gear.has_gears() {
        return rod_from_arms(bodies, &rot, arm, length_m, None);
    }
    let sigma = if x_fixed.re() > 0.0 { 1.0 } else { -1.0 };
    let target = length_m - sigma * half_gap_m;
    let axis = [
        Vector3::new(rot[0][(0, 0)], rot[0][(1, 0)], rot[0][(2, 0)]),
        Vector3::new(rot[1][(0, 0)], rot[1][(1, 0)], rot[1][(2, 0)]),
    ];
    // Buff moves pivot a along +x_a and pivot b along -x_b: both apart.
    let moved = |travel: S| {
        let ([s_a, s_b], slope_a) = gear.follower_shares(travel);
        let arms = [arm[0] + axis[0] * s_a, arm[1] - axis[1] * s_b];
        let rate = axis[0] * S::from_f64(slope_a) + axis[1] * S::from_f64(1.0 - slope_a);
        (arms, rate)
    };
    let mut travel = x_fixed - sigma * half_gap_m;
    for _ in 0..FOLLOWER_ITERATIONS {
        let (arms, rate) = moved(travel);
        let d = bodies[0].position + arms[0] - (bodies[1].position + arms[1]);
        let length = dot(&d, &d).sqrt();
        let correction = (length - target) / dot(&(d / length), &rate);
        travel -= correction;
        if correction.re().abs() <= FOLLOWER_TOLERANCE_M {
            break;
        }
    }
    let (arms, rate) = moved(travel);
    rod_from_arms(
        bodies,
        &rot,
        arms,
        length_m,
        Some(FollowerTravel { travel_m: travel, rest_distance_m, separation_rate: rate }),
    )
}

/// The rod of a purely longitudinal state (docs/model.md §4.4), or None if the state is not:
/// both bodies with y, z, the three angles, vy, vz and the angular velocity exactly +0, the
/// pivots on the bodies' x axes (y, z exactly +0) and pivot a ahead of pivot b. Then every
/// lateral and vertical component is an exact zero and the rod is one-dimensional; this is
/// [`rod_3d`] (`followers` None) or [`rod_followers`] (Some: the half gap and the gear) on such
/// a state, operation for operation on the x components, so the same bits (the zero
/// components with the signs the general path gives them; a test compares every field).
/// Longitudinal train masters set only x and vx: this skips the general path's rotations,
/// cross products and angles.
#[inline]
pub fn rod_longitudinal(
    bodies: [&BodyState; 2],
    pivots: [Vector3<f64>; 2],
    length_m: f64,
    followers: Option<(f64, &SeriesGear)>,
) -> Option<Rod> {
    // Exactly +0 is all bits zero: one OR over the values, no branch per value.
    let bits = |p: &Vector3<f64>, b: &BodyState| {
        let w = &b.angular_velocity;
        [p.y, p.z, b.position.y, b.position.z, b.roll, b.pitch, b.yaw, b.velocity.y, b.velocity.z, w.x, w.y, w.z]
            .iter()
            .fold(0, |acc, v| acc | v.to_bits())
    };
    if bits(&pivots[0], bodies[0]) | bits(&pivots[1], bodies[1]) != 0 || pivots[0].x == 0.0 || pivots[1].x == 0.0 {
        return None;
    }
    let (x, v) = ([bodies[0].position.x, bodies[1].position.x], [bodies[0].velocity.x, bodies[1].velocity.x]);
    // The general path's sums with its zero products: R p = (p_x + 0 + 0, +0, +0); the norm
    // sqrt(d_x^2 + 0 + 0); a dot product n_x m_x + 0 + 0.
    let norm = |d: f64| (d * d + 0.0 + 0.0).sqrt();
    let arm = [pivots[0].x + 0.0 + 0.0, pivots[1].x + 0.0 + 0.0];
    // The followers' travel X, the pivots' arms moved by it and dD/dX (§4.3), as
    // `rod_followers` finds them (its axes are (1, +0, -0)).
    let mut moved = None;
    if let Some((half_gap_m, gear)) = followers {
        let rest_distance_m = norm((x[0] + arm[0]) - (x[1] + arm[1]));
        let x_fixed = length_m - rest_distance_m;
        if x_fixed.abs() > half_gap_m && gear.has_gears() {
            let sigma = if x_fixed > 0.0 { 1.0 } else { -1.0 };
            let target = length_m - sigma * half_gap_m;
            let shifted = |travel: f64| {
                let ([s_a, s_b], slope_a) = gear.follower_shares(travel);
                ([arm[0] + s_a, arm[1] - s_b], slope_a + (1.0 - slope_a))
            };
            let mut travel = x_fixed - sigma * half_gap_m;
            for _ in 0..FOLLOWER_ITERATIONS {
                let (arms, rate) = shifted(travel);
                let d = (x[0] + arms[0]) - (x[1] + arms[1]);
                let length = norm(d);
                let correction = (length - target) / ((d / length) * rate + 0.0 + -0.0);
                travel -= correction;
                if correction.abs() <= FOLLOWER_TOLERANCE_M {
                    break;
                }
            }
            let (arms, rate) = shifted(travel);
            moved = Some((
                arms,
                FollowerTravel { travel_m: travel, rest_distance_m, separation_rate: Vector3::new(rate, 0.0, -0.0) },
            ));
        }
    }
    let arm = moved.map_or(arm, |(arms, _)| arms);
    let followers = moved.map(|(_, travel)| travel);
    let pivot = [x[0] + arm[0], x[1] + arm[1]];
    let d = pivot[0] - pivot[1];
    if !(d > 0.0) {
        return None;
    }
    let mut d_rate = (v[0] + 0.0) - (v[1] + 0.0);
    let length = norm(d);
    let n = d / length;
    let (mut compression, mut travel_rate) = (length_m - length, 0.0);
    if let Some(f) = &followers {
        travel_rate = -(n * d_rate + 0.0 + 0.0) / (n * f.separation_rate.x + 0.0 + -0.0);
        d_rate += f.separation_rate.x * travel_rate;
        compression += f.travel_m;
    }
    let length_rate = n * d_rate + 0.0 + 0.0;
    let compression_rate = if followers.is_some() { travel_rate - length_rate } else { -length_rate };
    let zero_x = |c: f64| Vector3::new(c, 0.0, 0.0);
    Some(Rod {
        pivot: [zero_x(pivot[0]), zero_x(pivot[1])],
        origin: [zero_x(x[0]), zero_x(x[1])],
        length_m: length,
        direction: zero_x(n),
        compression_m: compression,
        compression_rate_mps: compression_rate,
        angle_rad: [0.0; 2],
        angle_rate_radps: [0.0; 2],
        vertical_angle_rad: [0.0; 2],
        body_z: [Vector3::new(0.0, 0.0, 1.0); 2],
        followers,
    })
}

/// The rod from the world-frame pivot arms R_i p_i (moved by the followers, if any). With
/// followers the pivot separation also moves with X at the rate X' = -n.(V_a - V_b)/(n.w)
/// that keeps the rod's length, and x = L0 - D + X.
#[inline]
fn rod_from_arms<S: Scalar>(
    bodies: [&BodyState<S>; 2],
    rot: &[Matrix3<S>; 2],
    arm: [Vector3<S>; 2],
    length_m: f64,
    followers: Option<FollowerTravel<S>>,
) -> Rod<S> {
    let pivot = [bodies[0].position + arm[0], bodies[1].position + arm[1]];
    let pivot_vel = [
        bodies[0].velocity + bodies[0].angular_velocity.cross(&arm[0]),
        bodies[1].velocity + bodies[1].angular_velocity.cross(&arm[1]),
    ];
    let d = pivot[0] - pivot[1];
    let mut d_rate = pivot_vel[0] - pivot_vel[1];
    let length = dot(&d, &d).sqrt();
    let n = d / length;
    let (mut compression, mut travel_rate) = (S::from_f64(length_m) - length, S::zero());
    if let Some(f) = &followers {
        travel_rate = -dot(&n, &d_rate) / dot(&n, &f.separation_rate);
        d_rate += f.separation_rate * travel_rate;
        compression += f.travel_m;
    }
    let length_rate = dot(&n, &d_rate);
    let compression_rate = if followers.is_some() { travel_rate - length_rate } else { -length_rate };
    let n_rate = (d_rate - n * length_rate) / length;
    let mut angle = [S::zero(); 2];
    let mut angle_rate = [S::zero(); 2];
    let mut vertical = [S::zero(); 2];
    let mut body_z = [zeros(); 2];
    for i in 0..2 {
        let m = mat_t_vec(&rot[i], &n);
        let m_rate = mat_t_vec(&rot[i], &(n_rate - bodies[i].angular_velocity.cross(&n)));
        let horizontal_sq = m.x * m.x + m.y * m.y;
        angle[i] = atan2_of_positive_x(m.y, m.x);
        angle_rate[i] = (m.x * m_rate.y - m.y * m_rate.x) / horizontal_sq;
        vertical[i] = atan2_of_positive_x(m.z, horizontal_sq.sqrt());
        body_z[i] = Vector3::new(rot[i][(0, 2)], rot[i][(1, 2)], rot[i][(2, 2)]);
    }
    Rod {
        pivot,
        origin: [bodies[0].position, bodies[1].position],
        length_m: length,
        direction: n,
        compression_m: compression,
        compression_rate_mps: compression_rate,
        angle_rad: angle,
        angle_rate_radps: angle_rate,
        vertical_angle_rad: vertical,
        body_z,
        followers,
    }
}

/// The planar rod exactly as docs/model.md §4.1 writes it (c_a = -a.pivot.x, c_b = b.pivot.x; the
/// pivots' lateral offsets are zero in the paper's model).
pub fn rod_planar(bodies: [&PlanarBody; 2], c: [f64; 2], length_m: f64) -> Rod {
    let [a, b] = bodies;
    let (ca, cb) = (c[0], c[1]);
    // The crate's trigonometry (`impl Scalar for f64`), the same bits on every platform.
    let (sa, cosa) = Scalar::sin_cos(a.yaw);
    let (sb, cosb) = Scalar::sin_cos(b.yaw);
    let pa = (a.x - ca * cosa, a.y - ca * sa);
    let pb = (b.x + cb * cosb, b.y + cb * sb);
    let pa_rate = (a.vx + ca * sa * a.yaw_rate, a.vy - ca * cosa * a.yaw_rate);
    let pb_rate = (b.vx - cb * sb * b.yaw_rate, b.vy + cb * cosb * b.yaw_rate);
    let d = (pa.0 - pb.0, pa.1 - pb.1);
    let dd = (pa_rate.0 - pb_rate.0, pa_rate.1 - pb_rate.1);
    let length = libm::hypot(d.0, d.1);
    let n = (d.0 / length, d.1 / length);
    let gamma = Scalar::atan2(n.1, n.0);
    let gamma_rate = (n.0 * dd.1 - n.1 * dd.0) / length;
    let v = -(n.0 * dd.0 + n.1 * dd.1);
    Rod {
        pivot: [Vector3::new(pa.0, pa.1, 0.0), Vector3::new(pb.0, pb.1, 0.0)],
        origin: [Vector3::new(a.x, a.y, 0.0), Vector3::new(b.x, b.y, 0.0)],
        length_m: length,
        direction: Vector3::new(n.0, n.1, 0.0),
        compression_m: length_m - length,
        compression_rate_mps: v,
        angle_rad: [wrap(gamma - a.yaw), wrap(gamma - b.yaw)],
        angle_rate_radps: [gamma_rate - a.yaw_rate, gamma_rate - b.yaw_rate],
        vertical_angle_rad: [0.0, 0.0],
        body_z: [Vector3::z(), Vector3::z()],
        followers: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    #[test]
    fn wrap_maps_into_the_half_open_interval() {
        use std::f64::consts::PI;
        assert_eq!(wrap(PI), PI);
        assert!((wrap(-PI) - PI).abs() < 1e-15);
        assert!((wrap(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-15);
        assert!((wrap(0.1 + 4.0 * PI) - 0.1).abs() < 1e-12);
    }

    #[test]
    fn rotation_is_z_y_x() {
        let b = BodyState { roll: 0.1, pitch: 0.2, yaw: 0.3, ..Default::default() };
        let rz = Rotation3::from_axis_angle(&Vector3::z_axis(), 0.3);
        let ry = Rotation3::from_axis_angle(&Vector3::y_axis(), 0.2);
        let rx = Rotation3::from_axis_angle(&Vector3::x_axis(), 0.1);
        let expected = (rz * ry * rx).into_inner();
        assert!((b.rotation() - expected).norm() < 1e-15);
        // What nalgebra builds from the Euler angles, but for the last place: the sines and
        // cosines here are libm's, nalgebra's the platform's.
        let mut rng = crate::physics::test_rng::Rng::new(5);
        for _ in 0..1000 {
            let b = BodyState {
                roll: rng.uniform(-3.2, 3.2),
                pitch: rng.uniform(-1.6, 1.6),
                yaw: rng.uniform(-3.2, 3.2),
                ..Default::default()
            };
            let expected = Rotation3::from_euler_angles(b.roll, b.pitch, b.yaw).into_inner();
            assert!((b.rotation() - expected).amax() <= 2.0 * f64::EPSILON, "{b:?}");
        }
    }

    #[test]
    fn zero_angle_fast_paths_are_bit_identical_to_libm() {
        let bits = |m: Matrix3<f64>| m.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        let angles = [0.0, -0.0, 0.3, -1.2];
        for &roll in &angles {
            for &pitch in &angles {
                for &yaw in &angles {
                    let b = BodyState { roll, pitch, yaw, ..Default::default() };
                    let expected = Rotation3::from_euler_angles(roll, pitch, yaw).into_inner();
                    assert_eq!(bits(b.rotation()), bits(expected), "{roll} {pitch} {yaw}");
                }
            }
        }
        for &y in &[0.0, -0.0, 1e-300, -0.5] {
            for &x in &[1e-300, 0.7, 1e300, 0.0, -0.0, -2.0, f64::NAN] {
                let (fast, libm) = (atan2_of_positive_x(y, x), f64::atan2(y, x));
                assert!(fast.to_bits() == libm.to_bits() || (fast.is_nan() && libm.is_nan()), "{y} {x}");
            }
        }
    }

    #[test]
    fn input_array_round_trip() {
        let u: [f64; BODY_INPUTS] = std::array::from_fn(|k| k as f64 + 0.5);
        assert_eq!(BodyState::from_array(&u).to_array(), u);
        for k in 0..BODY_INPUTS {
            assert_eq!(BodyState::unit(k).to_array()[k], 1.0);
            assert_eq!(BodyState::unit(k).to_array().iter().sum::<f64>(), 1.0);
        }
        let lifted = BodyState::from_array(&u).lift(&BodyState::unit(5));
        assert_eq!((lifted.yaw.re, lifted.yaw.eps, lifted.roll.eps), (5.5, 1.0, 0.0));
    }
}

#[cfg(test)]
mod connection_tests;
