//! Coupler kinematics (SPEC 3): the rod between the two pivots, its compression, and the
//! coupler angle relative to each carbody, from planar or full 6-DOF body states.

use nalgebra::{Matrix3, Rotation3, Vector3};

/// A carbody's rigid-body state in the world frame (SPEC 5 inputs).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BodyState {
    /// Reference point O [m].
    pub position: Vector3<f64>,
    /// Attitude: R = Rz(yaw) Ry(pitch) Rx(roll) [rad].
    pub roll: f64,
    pub pitch: f64,
    pub yaw: f64,
    /// Velocity of O [m/s].
    pub velocity: Vector3<f64>,
    /// Angular velocity in the world frame [rad/s].
    pub angular_velocity: Vector3<f64>,
}

impl BodyState {
    /// Body-to-world rotation Rz(yaw) Ry(pitch) Rx(roll).
    #[inline]
    pub fn rotation(&self) -> Matrix3<f64> {
        Rotation3::from_euler_angles(self.roll, self.pitch, self.yaw).into_inner()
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

/// Everything the force laws and the load assembly need about the rod.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rod {
    /// Pivots P_a, P_b in the world frame [m].
    pub pivot: [Vector3<f64>; 2],
    /// Reference points O_a, O_b [m] (for the moments).
    pub origin: [Vector3<f64>; 2],
    /// D = |P_a - P_b| [m].
    pub length_m: f64,
    /// n: unit vector P_b -> P_a.
    pub direction: Vector3<f64>,
    /// x = L0 - D [m] and v = dx/dt [m/s].
    pub compression_m: f64,
    pub compression_rate_mps: f64,
    /// theta_i, dtheta_i/dt, vertical angle of the rod relative to body i.
    pub angle_rad: [f64; 2],
    pub angle_rate_radps: [f64; 2],
    pub vertical_angle_rad: [f64; 2],
    /// Body i's z axis in the world frame (the axis of its angling torques).
    pub body_z: [Vector3<f64>; 2],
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

/// The 3-D rod from two 6-DOF states; `pivots` are the body-frame pivot positions p_a, p_b.
#[inline]
pub fn rod_3d(bodies: [&BodyState; 2], pivots: [Vector3<f64>; 2], length_m: f64) -> Rod {
    let rot = [bodies[0].rotation(), bodies[1].rotation()];
    let arm = [rot[0] * pivots[0], rot[1] * pivots[1]];
    let pivot = [bodies[0].position + arm[0], bodies[1].position + arm[1]];
    let pivot_vel = [
        bodies[0].velocity + bodies[0].angular_velocity.cross(&arm[0]),
        bodies[1].velocity + bodies[1].angular_velocity.cross(&arm[1]),
    ];
    let d = pivot[0] - pivot[1];
    let d_rate = pivot_vel[0] - pivot_vel[1];
    let length = d.norm();
    let n = d / length;
    let length_rate = n.dot(&d_rate);
    let n_rate = (d_rate - n * length_rate) / length;
    let mut angle = [0.0; 2];
    let mut angle_rate = [0.0; 2];
    let mut vertical = [0.0; 2];
    let mut body_z = [Vector3::zeros(); 2];
    for i in 0..2 {
        let rt = rot[i].transpose();
        let m = rt * n;
        let m_rate = rt * (n_rate - bodies[i].angular_velocity.cross(&n));
        let horizontal_sq = m.x * m.x + m.y * m.y;
        angle[i] = m.y.atan2(m.x);
        angle_rate[i] = (m.x * m_rate.y - m.y * m_rate.x) / horizontal_sq;
        vertical[i] = m.z.atan2(horizontal_sq.sqrt());
        body_z[i] = rot[i].column(2).into_owned();
    }
    Rod {
        pivot,
        origin: [bodies[0].position, bodies[1].position],
        length_m: length,
        direction: n,
        compression_m: length_m - length,
        compression_rate_mps: -length_rate,
        angle_rad: angle,
        angle_rate_radps: angle_rate,
        vertical_angle_rad: vertical,
        body_z,
    }
}

/// The planar rod exactly as SPEC 3 writes it (c_a = -a.pivot.x, c_b = b.pivot.x; the
/// pivots' lateral offsets are zero in the paper's model).
pub fn rod_planar(bodies: [&PlanarBody; 2], c: [f64; 2], length_m: f64) -> Rod {
    let [a, b] = bodies;
    let (ca, cb) = (c[0], c[1]);
    let (sa, cosa) = a.yaw.sin_cos();
    let (sb, cosb) = b.yaw.sin_cos();
    let pa = (a.x - ca * cosa, a.y - ca * sa);
    let pb = (b.x + cb * cosb, b.y + cb * sb);
    let pa_rate = (a.vx + ca * sa * a.yaw_rate, a.vy - ca * cosa * a.yaw_rate);
    let pb_rate = (b.vx - cb * sb * b.yaw_rate, b.vy + cb * cosb * b.yaw_rate);
    let d = (pa.0 - pb.0, pa.1 - pb.1);
    let dd = (pa_rate.0 - pb_rate.0, pa_rate.1 - pb_rate.1);
    let length = d.0.hypot(d.1);
    let n = (d.0 / length, d.1 / length);
    let gamma = n.1.atan2(n.0);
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
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
    }
}
