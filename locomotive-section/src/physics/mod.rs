//! The locomotive section's equations of motion (docs/vehicle-host.md): pure, no FMI.

pub mod contact;
pub mod irregularity;
pub mod linear;
pub mod model;
mod params;
pub mod track;
pub mod validation;

#[cfg(test)]
mod tests;

pub use params::{ParameterError, SectionParameters, Wheelsets};

use model::{Diagnostics, Model, TrackLoads, DOFS, E_CONTACT, E_DAMPERS, E_EXTERNAL, E_TRACK, STATES};
use serde::{Deserialize, Serialize};
use std::fmt;

/// The couplers' and drives' loads, world frame, held over a step. Forces act at the coupler
/// pivots; moments are about the carbody reference point.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ExternalLoads {
    pub front_force_n: [f64; 3],
    pub front_moment_nm: [f64; 3],
    pub rear_force_n: [f64; 3],
    pub rear_moment_nm: [f64; 3],
    /// Total electric braking force demanded (N, >= 0), applied as wheel torques.
    pub brake_force_n: f64,
    /// Total traction force demanded (N), applied as wheel torques.
    pub traction_force_n: f64,
}

/// Motion of the carbody reference point, world frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BodyMotion {
    pub position_m: [f64; 3],
    /// [roll, pitch, yaw]
    pub angles_rad: [f64; 3],
    pub velocity_m_s: [f64; 3],
    pub angular_velocity_rad_s: [f64; 3],
}

/// Energy terms since the start (J). Closure: kinetic + elastic − initial (kinetic + elastic)
/// + dissipated_dampers + dissipated_contact = external_work + track_work.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EnergyAccount {
    pub kinetic_j: f64,
    /// Suspension, contact (Hertz, flange), stops and gravity potential.
    pub elastic_j: f64,
    pub dissipated_dampers_j: f64,
    pub dissipated_contact_j: f64,
    /// Work of the couplers' loads and of the drive torques.
    pub external_work_j: f64,
    /// Work of the track frame: curve (centripetal, moving cant and curvature) and
    /// irregularities moving under the wheels.
    pub track_work_j: f64,
    pub initial_j: f64,
}

impl EnergyAccount {
    /// The closure residual (J): zero for an exact integration.
    pub fn residual_j(&self) -> f64 {
        self.kinetic_j + self.elastic_j - self.initial_j + self.dissipated_dampers_j + self.dissipated_contact_j
            - self.external_work_j
            - self.track_work_j
    }

    /// The scale the residual is judged against: the magnitude of the energy flows.
    pub fn flow_j(&self) -> f64 {
        self.dissipated_dampers_j.abs()
            + self.dissipated_contact_j.abs()
            + self.external_work_j.abs()
            + self.track_work_j.abs()
    }
}

/// The real track's centre line (design line plus alignment irregularity) at one probe, world
/// frame (docs/vehicle-host.md §4.3).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TrackProbe {
    pub x_m: f64,
    pub y_m: f64,
    /// Heading of the centre line there (the design heading plus the alignment's slope).
    pub heading_rad: f64,
}

/// Per wheel (wheelset 1–4 front to rear; L, R) and per wheelset outputs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SectionReport {
    pub wheelset_lateral_m: [f64; 4],
    pub wheelset_yaw_rad: [f64; 4],
    /// Lateral force of the rails on the wheelset (H).
    pub wheelset_h_n: [f64; 4],
    /// [wheelset][L, R]
    pub wheel_y_n: [[f64; 2]; 4],
    pub wheel_q_n: [[f64; 2]; 4],
    pub wheel_yq: [[f64; 2]; 4],
    /// Secondary lateral stop force per bogie (front, rear), on the carbody, + = left.
    pub stop_force_n: [f64; 2],
    pub carbody_lateral_acceleration_m_s2: f64,
    pub speed_m_s: f64,
    pub energy: EnergyAccount,
    /// At `SectionParameters::track_probe_offset_m` from the carbody reference point.
    pub track_probe: [TrackProbe; 4],
}

/// Why a step was refused; the section is unchanged.
#[derive(Clone, Debug, PartialEq)]
pub enum StepError {
    NonFiniteLoad { input: &'static str },
    NonPositiveStep { dt_s: f64 },
    FlangeTooDeep { wheelset: usize, penetration_m: f64, limit_m: f64 },
    NumericalFailure { time_s: f64 },
}

impl fmt::Display for StepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StepError::NonFiniteLoad { input } => write!(f, "input {} is not finite", input),
            StepError::NonPositiveStep { dt_s } => {
                write!(f, "communication step {} s is not finite and > 0", dt_s)
            }
            StepError::FlangeTooDeep { wheelset, penetration_m, limit_m } => write!(
                f,
                "wheelset {} flange penetrates the rail by {:.4} m beyond the flangeway \
                 clearance (validity limit {:.4} m): the model leaves its validity \
                 (derailment or gauge spreading)",
                wheelset + 1,
                penetration_m,
                limit_m
            ),
            StepError::NumericalFailure { time_s } => {
                write!(f, "the integration failed (non-finite state) at t = {} s", time_s)
            }
        }
    }
}

impl std::error::Error for StepError {}

/// One locomotive section: parameters, state and energy account (the FMU state).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Section {
    model: Model,
    state: Vec<f64>,
    time_s: f64,
    initial_energy_j: f64,
    /// Loads of the last step, for the report's derived quantities.
    last_loads: [f64; 8],
}

/// Largest internal step (s), whatever the stiffness estimate.
const MAX_SUBSTEP_S: f64 = 1.0e-3;
/// Sub-step × fastest creep relaxation rate estimate (a real eigenvalue, the estimate an upper
/// bound; RK4 is stable to 2.78): docs/vehicle-host.md §5.
const CREEP_STEP_PRODUCT: f64 = 1.0;
/// Sub-step × fastest contact or suspension frequency (RK4's numerical damping stays small).
const OSCILLATION_STEP_PRODUCT: f64 = 0.9;

impl Section {
    pub fn new(params: SectionParameters) -> Result<Section, ParameterError> {
        params.validate()?;
        let model = Model::new(params);
        let state = model.initial_state();
        let mut section = Section { model, state, time_s: 0.0, initial_energy_j: 0.0, last_loads: [0.0; 8] };
        let d = section.diagnostics(&TrackLoads::default());
        section.initial_energy_j = section.model.kinetic_energy(&section.state) + d.potential_j;
        Ok(section)
    }

    /// A section as `serde_json` wrote it (an FMU state), checked: its state has the model's
    /// STATES values, every one finite, and its parameters are valid.
    pub fn from_json(json: &str) -> Result<Section, String> {
        let section: Section = serde_json::from_str(json).map_err(|e| e.to_string())?;
        if section.state.len() != STATES {
            return Err(format!("the state has {} values, the model {STATES}", section.state.len()));
        }
        if !(section.state.iter().all(|v| v.is_finite()) && section.time_s.is_finite()) {
            return Err("the state is not finite".to_string());
        }
        section.model.p.validate().map_err(|e| e.to_string())?;
        Ok(section)
    }

    pub fn parameters(&self) -> &SectionParameters {
        &self.model.p
    }

    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// The raw state: positions and velocities of the 42 coordinates, then the energies.
    pub fn state(&self) -> &[f64] {
        &self.state
    }

    pub fn model(&self) -> &Model {
        &self.model
    }

    fn track_loads(&self, loads: &ExternalLoads) -> TrackLoads {
        // World → track frame of the carbody: rotate by −heading about z.
        let tp = self.model.track.at(self.state[0]);
        let (s, c) = (libm::sin(tp.heading_rad), libm::cos(tp.heading_rad));
        let rot = |v: [f64; 3]| [c * v[0] + s * v[1], -s * v[0] + c * v[1], v[2]];
        let f = rot([
            loads.front_force_n[0] + loads.rear_force_n[0],
            loads.front_force_n[1] + loads.rear_force_n[1],
            loads.front_force_n[2] + loads.rear_force_n[2],
        ]);
        let m = rot([
            loads.front_moment_nm[0] + loads.rear_moment_nm[0],
            loads.front_moment_nm[1] + loads.rear_moment_nm[1],
            loads.front_moment_nm[2] + loads.rear_moment_nm[2],
        ]);
        TrackLoads {
            force_n: f,
            moment_nm: m,
            brake_force_n: loads.brake_force_n,
            traction_force_n: loads.traction_force_n,
        }
    }

    fn diagnostics(&self, loads: &TrackLoads) -> Diagnostics {
        let mut out = [0.0; STATES];
        let mut d = Diagnostics::default();
        self.model.derivative(&self.state, loads, &mut out, &mut d);
        d
    }

    /// Advance by dt with the loads held; internal RK4 sub-steps bounded by the fastest
    /// creep and contact rates. On error nothing changes.
    pub fn advance(&mut self, dt_s: f64, loads: &ExternalLoads) -> Result<(), StepError> {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(StepError::NonPositiveStep { dt_s });
        }
        let named: [(&'static str, &[f64]); 4] = [
            ("front force", &loads.front_force_n),
            ("front moment", &loads.front_moment_nm),
            ("rear force", &loads.rear_force_n),
            ("rear moment", &loads.rear_moment_nm),
        ];
        for (name, values) in named.iter() {
            if values.iter().any(|v| !v.is_finite()) {
                return Err(StepError::NonFiniteLoad { input: name });
            }
        }
        if !loads.brake_force_n.is_finite() {
            return Err(StepError::NonFiniteLoad { input: "brake force" });
        }
        if !loads.traction_force_n.is_finite() {
            return Err(StepError::NonFiniteLoad { input: "traction force" });
        }
        let track_loads = {
            let mut l = self.track_loads(loads);
            l.brake_force_n = l.brake_force_n.max(0.0);
            l
        };
        // The RK4 stages on the stack: no allocation per step.
        let n = STATES;
        let mut y = [0.0; STATES];
        y.copy_from_slice(&self.state);
        let (mut k1, mut k2, mut k3, mut k4, mut tmp) =
            ([0.0; STATES], [0.0; STATES], [0.0; STATES], [0.0; STATES], [0.0; STATES]);
        let mut diag = Diagnostics::default();
        let mut t = 0.0;
        let within_flange_limit = |diag: &Diagnostics| {
            let limit_m = self.model.p.flange_max_penetration_m;
            if diag.max_flange_penetration_m > limit_m {
                Err(StepError::FlangeTooDeep {
                    wheelset: diag.flange_wheelset,
                    penetration_m: diag.max_flange_penetration_m,
                    limit_m,
                })
            } else {
                Ok(())
            }
        };
        while t < dt_s * (1.0 - 1e-12) {
            self.model.derivative(&y, &track_loads, &mut k1, &mut diag);
            within_flange_limit(&diag)?;
            let h_bound = (CREEP_STEP_PRODUCT / diag.creep_rate.max(1e-9))
                .min(OSCILLATION_STEP_PRODUCT / diag.oscillation_rate.max(1e-9))
                .min(MAX_SUBSTEP_S);
            let remaining = dt_s - t;
            let steps = (remaining / h_bound).ceil().max(1.0);
            let h = remaining / steps;
            for i in 0..n {
                tmp[i] = y[i] + 0.5 * h * k1[i];
            }
            self.model.derivative(&tmp, &track_loads, &mut k2, &mut diag);
            for i in 0..n {
                tmp[i] = y[i] + 0.5 * h * k2[i];
            }
            self.model.derivative(&tmp, &track_loads, &mut k3, &mut diag);
            for i in 0..n {
                tmp[i] = y[i] + h * k3[i];
            }
            self.model.derivative(&tmp, &track_loads, &mut k4, &mut diag);
            for i in 0..n {
                y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            t += h;
            if y.iter().any(|v| !v.is_finite()) {
                return Err(StepError::NumericalFailure { time_s: self.time_s + t });
            }
        }
        self.model.derivative(&y, &track_loads, &mut k1, &mut diag);
        within_flange_limit(&diag)?;
        self.state.copy_from_slice(&y);
        self.time_s += dt_s;
        self.last_loads = [
            track_loads.force_n[0],
            track_loads.force_n[1],
            track_loads.force_n[2],
            track_loads.moment_nm[0],
            track_loads.moment_nm[1],
            track_loads.moment_nm[2],
            track_loads.brake_force_n,
            track_loads.traction_force_n,
        ];
        Ok(())
    }

    fn last_track_loads(&self) -> TrackLoads {
        let l = &self.last_loads;
        TrackLoads {
            force_n: [l[0], l[1], l[2]],
            moment_nm: [l[3], l[4], l[5]],
            brake_force_n: l[6],
            traction_force_n: l[7],
        }
    }

    /// The carbody reference point's distance along the track.
    fn reference_track_distance_m(&self) -> f64 {
        let q = &self.state[0..6];
        let r = self.model.reference_offset_m;
        q[0] + q[4] * r[2] - q[5] * r[1]
    }

    /// The real track's centre line at the probes (docs/vehicle-host.md §4.3): at distance
    /// s = s_ref + offset along the track, the design line's point and heading moved by the
    /// alignment irregularity y(s) along the track frame's normal; the offset line's heading
    /// is the design heading plus atan2(y', 1 − κ y).
    pub fn track_probes(&self) -> [TrackProbe; 4] {
        let s_ref = self.reference_track_distance_m();
        let track = &self.model.track;
        self.model.p.track_probe_offset_m.map(|offset| {
            let s = s_ref + offset;
            let tp = track.at(s);
            let irr = self.model.irregularity.at(s);
            let centre = track.world_xy(s);
            let (sin_h, cos_h) = (libm::sin(tp.heading_rad), libm::cos(tp.heading_rad));
            TrackProbe {
                x_m: centre[0] - sin_h * irr.lateral_m,
                y_m: centre[1] + cos_h * irr.lateral_m,
                heading_rad: tp.heading_rad + libm::atan2(irr.lateral_slope, 1.0 - tp.curvature_per_m * irr.lateral_m),
            }
        })
    }

    /// The carbody reference point in the world frame.
    pub fn carbody(&self) -> BodyMotion {
        let q = &self.state[0..6];
        let v = &self.state[DOFS..DOFS + 6];
        let r = self.model.reference_offset_m;
        // Displacement of the reference point in the track frame: u + θ × r.
        let ux = self.reference_track_distance_m();
        let uy = q[1] + q[5] * r[0] - q[3] * r[2];
        let uz = q[2] + q[3] * r[1] - q[4] * r[0];
        let vx = v[0] + v[4] * r[2] - v[5] * r[1];
        let vy = v[1] + v[5] * r[0] - v[3] * r[2];
        let vz = v[2] + v[3] * r[1] - v[4] * r[0];
        let track = &self.model.track;
        let tp = track.at(ux);
        let centre = track.world_xy(ux);
        let (s, c) = (libm::sin(tp.heading_rad), libm::cos(tp.heading_rad));
        let height = self.model.p.reference_point_height_m;
        BodyMotion {
            position_m: [centre[0] - s * uy, centre[1] + c * uy, height + uz],
            angles_rad: [q[3] + tp.roll_rad, q[4], q[5] + tp.heading_rad],
            velocity_m_s: [
                c * vx * (1.0 - tp.curvature_per_m * uy) - s * vy,
                s * vx * (1.0 - tp.curvature_per_m * uy) + c * vy,
                vz,
            ],
            angular_velocity_rad_s: [c * v[3] - s * v[4], s * v[3] + c * v[4], v[5] + tp.curvature_per_m * vx],
        }
    }

    pub fn energy(&self) -> EnergyAccount {
        let d = self.diagnostics(&self.last_track_loads());
        self.energy_with(&d)
    }

    fn energy_with(&self, d: &Diagnostics) -> EnergyAccount {
        EnergyAccount {
            kinetic_j: self.model.kinetic_energy(&self.state),
            elastic_j: d.potential_j,
            dissipated_dampers_j: self.state[E_DAMPERS],
            dissipated_contact_j: self.state[E_CONTACT],
            external_work_j: self.state[E_EXTERNAL],
            track_work_j: self.state[E_TRACK],
            initial_j: self.initial_energy_j,
        }
    }

    pub fn report(&self) -> SectionReport {
        let d = self.diagnostics(&self.last_track_loads());
        let mut r = SectionReport {
            wheelset_h_n: d.wheelset_h_n,
            wheel_y_n: d.wheel_y_n,
            wheel_q_n: d.wheel_q_n,
            stop_force_n: d.stop_force_n,
            carbody_lateral_acceleration_m_s2: d.carbody_lateral_acceleration_m_s2,
            speed_m_s: self.state[DOFS],
            energy: self.energy_with(&d),
            track_probe: self.track_probes(),
            ..SectionReport::default()
        };
        for j in 0..4 {
            let w = 3 + j;
            r.wheelset_lateral_m[j] = self.state[6 * w + 1];
            r.wheelset_yaw_rad[j] = self.state[6 * w + 5];
            for side in 0..2 {
                let qn = d.wheel_q_n[j][side];
                r.wheel_yq[j][side] = if qn > 0.0 { d.wheel_y_n[j][side] / qn } else { 0.0 };
            }
        }
        r
    }
}
