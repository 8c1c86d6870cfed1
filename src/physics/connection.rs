//! One coupler connection between two carbodies (docs/model.md §4): its parameters, its state (the
//! friction states and the dissipated energy), the loads for given body states, and the step
//! that advances the state over a communication step.

use super::angling::{FrictionResponse, FrictionState};
use super::draft_gear::{GearResponse, SeriesGear};
use super::draft_gear_law::{DraftGearLaw, DraftGearState};
use super::dual::{dot, zeros, Dual, Scalar};
use super::friction_gear::DraftGearModel;
use super::kinematics::{rod_3d, rod_followers, rod_longitudinal, rod_planar, BodyState, Kinematics, PlanarBody, Rod};
use super::presets::Preset;
use nalgebra::Vector3;
use std::fmt;

/// Side a is the front carbody (coupler at its rear), side b the rear one.
pub const SIDE_A: usize = 0;
pub const SIDE_B: usize = 1;

/// One side's coupler system and where its pivot sits on its carbody.
#[derive(Clone, Debug, PartialEq)]
pub struct Side {
    pub system: Preset,
    /// Pivot in the body frame \[m\] (a: (-C/2, 0, 0), b: (+C/2, 0, 0) by default).
    pub pivot_m: Vector3<f64>,
}

/// Default couplerbase C \[m\] (paper Table 1).
pub const COUPLER_BASE_M: f64 = 15.652;
/// Default L0 = 2 G \[m\]: rod length at the slack centre.
pub const DEFAULT_LENGTH_M: f64 = 1.66;
/// Default total free play \[m\].
pub const DEFAULT_GAP_M: f64 = 0.010;
/// Stiffness behind the slack when both sides are Rigid \[N/m\] (no gear to give any).
pub const RIGID_BAR_STIFFNESS_N_PER_M: f64 = 1e8;
/// Rod lengths outside [0.5, 1.5] L0 are impossible geometry.
pub const ROD_LENGTH_RANGE: (f64, f64) = (0.5, 1.5);
/// Vertical coupler angles beyond 60 deg are impossible geometry (real couplers stay within
/// a few degrees; near 90 deg the horizontal angle is undefined).
pub const MAX_VERTICAL_ANGLE_RAD: f64 = std::f64::consts::FRAC_PI_3;

#[derive(Clone, Debug, PartialEq)]
pub struct ConnectionParams {
    /// L0 \[m\].
    pub length_m: f64,
    /// Total free play \[m\].
    pub gap_m: f64,
    pub kinematics: Kinematics,
    pub sides: [Side; 2],
    pub draft_gear_model: DraftGearModel,
}

impl ConnectionParams {
    /// Both sides with the same built-in system at the default pivots.
    pub fn symmetric(system: &Preset) -> ConnectionParams {
        ConnectionParams::new(system.clone(), system.clone())
    }

    pub fn new(a: Preset, b: Preset) -> ConnectionParams {
        ConnectionParams {
            length_m: DEFAULT_LENGTH_M,
            gap_m: DEFAULT_GAP_M,
            kinematics: Kinematics::default(),
            sides: [
                Side { system: a, pivot_m: Vector3::new(-COUPLER_BASE_M / 2.0, 0.0, 0.0) },
                Side { system: b, pivot_m: Vector3::new(COUPLER_BASE_M / 2.0, 0.0, 0.0) },
            ],
            draft_gear_model: DraftGearModel::default(),
        }
    }
}

/// Parameters that cannot make a connection.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ParamError(pub String);

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

/// Body states that put the coupler where it cannot be.
#[derive(Clone, Debug, PartialEq)]
pub enum GeometryError {
    RodLength {
        length_m: f64,
        nominal_m: f64,
    },
    Angle {
        side: usize,
        angle_rad: f64,
    },
    VerticalAngle {
        side: usize,
        angle_rad: f64,
    },
    NotFinite,
    /// ThroughGear bumps (§3.1) reaching the followers while the rod pulls the gears in draft:
    /// `bump_m` (both sides) beyond the slack's far edge from the rod's compression `compression_m`.
    ShoulderInDraft {
        bump_m: f64,
        compression_m: f64,
        half_gap_m: f64,
    },
    /// Finite inputs whose step leaves floating point (the dissipated energy overflows).
    Overflow,
}

impl fmt::Display for GeometryError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GeometryError::RodLength { length_m, nominal_m } => write!(
                f,
                "impossible geometry: pivot distance {length_m:.6} m is outside [{:.3}, {:.3}] m ({}..{} x coupler.length {nominal_m} m); check the body positions and pivots",
                ROD_LENGTH_RANGE.0 * nominal_m, ROD_LENGTH_RANGE.1 * nominal_m, ROD_LENGTH_RANGE.0, ROD_LENGTH_RANGE.1
            ),
            GeometryError::Angle { side, angle_rad } => write!(
                f,
                "impossible geometry: coupler angle on side {} is {:.3} deg, beyond +/-90 deg",
                ["a", "b"][*side],
                angle_rad.to_degrees()
            ),
            GeometryError::VerticalAngle { side, angle_rad } => write!(
                f,
                "impossible geometry: vertical coupler angle on side {} is {:.3} deg, beyond +/-60 deg",
                ["a", "b"][*side],
                angle_rad.to_degrees()
            ),
            GeometryError::ShoulderInDraft { bump_m, compression_m, half_gap_m } => write!(
                f,
                "outside the model: the ThroughGear shoulders' bumps ({:.2} mm, both sides) would press the followers while the rod is {:.2} mm in draft (compression {:.2} mm, slack +/-{:.2} mm); \
                 the shoulder acting against the draft gear's pull is not modelled (docs/model.md §3.1): the coupler angles are too large for this draft",
                bump_m * 1e3, (-compression_m - half_gap_m) * 1e3, compression_m * 1e3, half_gap_m * 1e3
            ),
            GeometryError::NotFinite => f.write_str("non-finite body state"),
            GeometryError::Overflow => {
                f.write_str("the step's state would not be finite (input rates far beyond any vehicle's motions?)")
            }
        }
    }
}

/// The committed state of a connection.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ConnectionState {
    pub friction: [FrictionState; 2],
    /// The draft-gear law's committed state (the variant of the connection's law).
    pub gear: DraftGearState,
    /// Integral of the dissipated power \[J\].
    pub dissipated_energy_j: f64,
}

/// Loads and diagnostics (docs/model.md §6 outputs) for the inputs now set; on `f64`, or on dual
/// numbers (then each field carries its derivative along an input direction, see
/// [`Connection::loads_derivative`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Loads<S = f64> {
    /// Force on body i at its pivot \[N\], world frame.
    pub force_n: [Vector3<S>; 2],
    /// Moment on body i about its reference point \[N m\], world frame.
    pub moment_nm: [Vector3<S>; 2],
    /// F \[N\], buff > 0: the draft gears' force.
    pub coupler_force_n: S,
    /// The rod's axial force \[N\] (buff > 0): F with fixed pivots; with followers F less the
    /// share of the angling torques that the followers' travel carries, over n.w (§4.3).
    pub rod_force_n: S,
    pub compression_m: S,
    pub compression_rate_mps: S,
    /// The compression the gears see \[m\]: x, plus the ThroughGear bumps' in buff (§3.1).
    pub gear_compression_m: S,
    pub angle_rad: [S; 2],
    pub vertical_angle_rad: [S; 2],
    /// T_i \[N m\], sign of theta_i.
    pub align_torque_nm: [S; 2],
    /// f_i \[N\].
    pub friction_force_n: [S; 2],
    pub gear_travel_m: [S; 2],
    /// Gears plus friction pairs \[W\].
    pub dissipated_power_w: S,
    /// What a step commits: the friction responses (s*) at these inputs.
    pub friction: [FrictionResponse<S>; 2],
    /// The gear's response at these inputs.
    pub gear: GearResponse<S>,
}

impl<S: Scalar> Loads<S> {
    /// All zero.
    pub fn zero() -> Self {
        Loads {
            force_n: [zeros(); 2],
            moment_nm: [zeros(); 2],
            coupler_force_n: S::zero(),
            rod_force_n: S::zero(),
            compression_m: S::zero(),
            gear_compression_m: S::zero(),
            compression_rate_mps: S::zero(),
            angle_rad: [S::zero(); 2],
            vertical_angle_rad: [S::zero(); 2],
            align_torque_nm: [S::zero(); 2],
            friction_force_n: [S::zero(); 2],
            gear_travel_m: [S::zero(); 2],
            dissipated_power_w: S::zero(),
            friction: [FrictionResponse::zero(); 2],
            gear: GearResponse::zero(),
        }
    }

    /// Each scalar mapped (e.g. the values or the derivatives of dual loads).
    pub fn map<T: Scalar>(&self, f: impl Fn(S) -> T) -> Loads<T> {
        let v = |x: &Vector3<S>| Vector3::new(f(x.x), f(x.y), f(x.z));
        let p = |x: &[S; 2]| [f(x[0]), f(x[1])];
        Loads {
            force_n: [v(&self.force_n[0]), v(&self.force_n[1])],
            moment_nm: [v(&self.moment_nm[0]), v(&self.moment_nm[1])],
            coupler_force_n: f(self.coupler_force_n),
            rod_force_n: f(self.rod_force_n),
            compression_m: f(self.compression_m),
            gear_compression_m: f(self.gear_compression_m),
            compression_rate_mps: f(self.compression_rate_mps),
            angle_rad: p(&self.angle_rad),
            vertical_angle_rad: p(&self.vertical_angle_rad),
            align_torque_nm: p(&self.align_torque_nm),
            friction_force_n: p(&self.friction_force_n),
            gear_travel_m: p(&self.gear_travel_m),
            dissipated_power_w: f(self.dissipated_power_w),
            friction: [self.friction[0].map(&f), self.friction[1].map(&f)],
            gear: self.gear.map(&f),
        }
    }
}

// Only for f64, so that `Loads::default()` needs no type annotation.
impl Default for Loads<f64> {
    fn default() -> Self {
        Loads::zero()
    }
}

/// The connection: parameters plus the combined draft-gear law built from them.
#[derive(Clone, Debug, PartialEq)]
pub struct Connection {
    params: ConnectionParams,
    gear: SeriesGear,
    /// The chosen draft-gear law (docs/model.md §2) on the series gear.
    law: DraftGearLaw,
}

/// The force laws on the rod, independent of how the rod's kinematics were found.
struct RodLoads<S> {
    loads: Loads<S>,
    /// Torque on the rod at each side, about that body's z axis \[N m\].
    rod_torque_nm: [S; 2],
}

impl Connection {
    pub fn new(params: ConnectionParams) -> Result<Connection, ParamError> {
        let finite_positive = |x: f64| x.is_finite() && x > 0.0;
        if !finite_positive(params.length_m) {
            return Err(ParamError(format!("coupler.length must be > 0, got {}", params.length_m)));
        }
        if !(params.gap_m.is_finite() && params.gap_m >= 0.0 && params.gap_m < params.length_m) {
            return Err(ParamError(format!("coupler.gap must be in [0, coupler.length), got {}", params.gap_m)));
        }
        for (side, name) in params.sides.iter().zip(["a", "b"]) {
            if !side.pivot_m.iter().all(|c| c.is_finite()) {
                return Err(ParamError(format!("{name}.pivot must be finite")));
            }
            if let Some(gear) = &side.system.draft_gear {
                if !finite_positive(gear.gear_stick_stiffness_n_per_m) {
                    return Err(ParamError(format!(
                        "{name}.gearStickStiffness must be > 0, got {}",
                        gear.gear_stick_stiffness_n_per_m
                    )));
                }
            }
        }
        let gear = SeriesGear::new(
            params.gap_m,
            params.sides[0].system.draft_gear.as_ref(),
            params.sides[1].system.draft_gear.as_ref(),
            RIGID_BAR_STIFFNESS_N_PER_M,
        );
        if !gear.is_representable() {
            return Err(ParamError(
                "the draft gears' force-travel curves leave floating point (docs/model.md §2.3, §2.4): a stiffness too near zero or too large".into(),
            ));
        }
        let stick_stiffness_n_per_m =
            [0, 1].map(|i| params.sides[i].system.draft_gear.as_ref().map(|g| g.gear_stick_stiffness_n_per_m));
        let law = DraftGearLaw::new(params.draft_gear_model, &gear, stick_stiffness_n_per_m).map_err(ParamError)?;
        Ok(Connection { params, gear, law })
    }

    pub fn params(&self) -> &ConnectionParams {
        &self.params
    }

    pub fn gear(&self) -> &SeriesGear {
        &self.gear
    }

    fn pivots(&self) -> [Vector3<f64>; 2] {
        [self.params.sides[0].pivot_m, self.params.sides[1].pivot_m]
    }

    /// The 3-D rod for two 6-DOF states, checked for possible geometry.
    #[inline]
    pub fn rod(&self, a: &BodyState, b: &BodyState) -> Result<Rod, GeometryError> {
        let rod = self.rod_of_states(a, b);
        self.check(&rod)?;
        Ok(rod)
    }

    /// The rod for two 6-DOF states, not checked: a longitudinal state's without the 3-D
    /// algebra, the same bits (§4.4).
    #[inline(always)]
    fn rod_of_states(&self, a: &BodyState, b: &BodyState) -> Rod {
        self.with_rod_of_states(a, b, |rod| *rod)
    }

    /// `f` of `rod_of_states`, the rod not copied out of whichever path built it (a copy is
    /// 36 numbers, the longitudinal path's whole cost is a few more).
    #[inline(always)]
    fn with_rod_of_states<R>(&self, a: &BodyState, b: &BodyState, f: impl FnOnce(&Rod) -> R) -> R {
        let followers = match self.params.kinematics {
            Kinematics::FixedPivots => None,
            Kinematics::Followers => Some((self.gear.half_gap_m(), &self.gear)),
        };
        match &rod_longitudinal([a, b], self.pivots(), self.params.length_m, followers) {
            Some(rod) => f(rod),
            None => f(&self.rod_unchecked([a, b])),
        }
    }

    /// The rod of the chosen kinematics (§4.2, §4.3), on `f64` or on dual numbers, not checked
    /// for possible geometry.
    #[inline]
    pub fn rod_unchecked<S: Scalar>(&self, bodies: [&BodyState<S>; 2]) -> Rod<S> {
        match self.params.kinematics {
            Kinematics::FixedPivots => rod_3d(bodies, self.pivots(), self.params.length_m),
            Kinematics::Followers => {
                rod_followers(bodies, self.pivots(), self.params.length_m, self.gear.half_gap_m(), &self.gear)
            }
        }
    }

    fn check(&self, rod: &Rod) -> Result<(), GeometryError> {
        let l0 = self.params.length_m;
        // The distance of the pivots at rest decides, so that both kinematics accept the same
        // body states (the followers would otherwise absorb any distance into a gear travel).
        let rest_distance_m = rod.followers.map_or(rod.length_m, |f| f.rest_distance_m);
        // Length first: coincident pivots make the direction (and so the rates) 0/0.
        if !rest_distance_m.is_finite() {
            return Err(GeometryError::NotFinite);
        }
        if !(rest_distance_m >= ROD_LENGTH_RANGE.0 * l0 && rest_distance_m <= ROD_LENGTH_RANGE.1 * l0) {
            return Err(GeometryError::RodLength { length_m: rest_distance_m, nominal_m: l0 });
        }
        if !rod.length_m.is_finite() {
            return Err(GeometryError::NotFinite);
        }
        for side in 0..2 {
            let angle = rod.angle_rad[side];
            if !(angle.abs() <= std::f64::consts::FRAC_PI_2) {
                return Err(GeometryError::Angle { side, angle_rad: angle });
            }
            // A rod near vertical to a carbody has no meaningful horizontal angle.
            let vertical = rod.vertical_angle_rad[side];
            if !(vertical.abs() <= MAX_VERTICAL_ANGLE_RAD) {
                return Err(GeometryError::VerticalAngle { side, angle_rad: vertical });
            }
        }
        let rates = [rod.compression_rate_mps, rod.angle_rate_radps[0], rod.angle_rate_radps[1]];
        if !rates.iter().all(|r| r.is_finite()) {
            return Err(GeometryError::NotFinite);
        }
        // In draft the gears' compression is the rod's; once the bumps would carry it past the
        // slack into buff the force would jump from draft to buff (§3.1): refused.
        let g = self.gear.half_gap_m();
        if rod.compression_m < -g {
            let bump_m: f64 = (0..2).map(|i| self.params.sides[i].system.angling.bump_m(rod.angle_rad[i], 0.0).0).sum();
            if rod.compression_m + bump_m > g {
                return Err(GeometryError::ShoulderInDraft { bump_m, compression_m: rod.compression_m, half_gap_m: g });
            }
        }
        Ok(())
    }

    /// The state at initialization: friction pairs released, referenced to the current angles;
    /// the draft-gear law unloaded.
    pub fn initial_state(&self, a: &BodyState, b: &BodyState) -> Result<ConnectionState, GeometryError> {
        let rod = self.rod(a, b)?;
        let mut state = ConnectionState { gear: self.law.initial_state(), ..ConnectionState::default() };
        for i in 0..2 {
            state.friction[i].theta_ref_rad = rod.angle_rad[i];
        }
        Ok(state)
    }

    /// The compression and its rate that the gears see (§3.1): the rod's, plus the ThroughGear
    /// bumps' L (|theta| - alpha) when that is beyond the slack in buff (the bumps press the
    /// followers only in buff).
    #[inline]
    pub fn gear_compression<S: Scalar>(&self, rod: &Rod<S>) -> (S, S) {
        let (mut x, mut v) = (rod.compression_m, rod.compression_rate_mps);
        let (mut bump, mut bump_rate) = (S::zero(), S::zero());
        for i in 0..2 {
            let (b, rate) = self.params.sides[i].system.angling.bump_m(rod.angle_rad[i], rod.angle_rate_radps[i]);
            bump += b;
            bump_rate += rate;
        }
        if bump.re() > 0.0 && (x + bump).re() > self.gear.half_gap_m() {
            x += bump;
            v += bump_rate;
        }
        (x, v)
    }

    /// Force laws on the rod: gear force, angling torques, friction (§2, §3). Always
    /// inlined, so that the loads are built in place, not returned and copied.
    #[inline(always)]
    fn rod_loads<S: Scalar>(&self, state: &ConnectionState, rod: &Rod<S>) -> RodLoads<S> {
        // The ThroughGear bumps' compression goes into either law (§3.1).
        let (x, v) = self.gear_compression(rod);
        let gear = self.law.response(&self.gear, &state.gear, x, v);
        let f = gear.force_n;
        let mut loads = Loads {
            coupler_force_n: f,
            rod_force_n: f,
            compression_m: rod.compression_m,
            gear_compression_m: x,
            compression_rate_mps: rod.compression_rate_mps,
            angle_rad: rod.angle_rad,
            vertical_angle_rad: rod.vertical_angle_rad,
            gear_travel_m: gear.travel_m,
            dissipated_power_w: gear.dissipated_power_w,
            gear,
            ..Loads::zero()
        };
        let mut rod_torque_nm = [S::zero(); 2];
        for i in 0..2 {
            let system = &self.params.sides[i].system;
            let align = system.angling.torque(rod.angle_rad[i], f).torque_nm;
            let (friction, radius) = match &system.friction {
                Some(pair) => {
                    (pair.response(&state.friction[i], rod.angle_rad[i], rod.angle_rate_radps[i], f), pair.radius_m)
                }
                None => (FrictionResponse::zero(), 0.0),
            };
            loads.align_torque_nm[i] = align;
            loads.friction_force_n[i] = friction.force_n;
            loads.dissipated_power_w += friction.dissipated_power_w;
            loads.friction[i] = friction;
            // -T - R_f f, the product commuted (the same floating-point result).
            rod_torque_nm[i] = -align - friction.force_n * radius;
        }
        RodLoads { loads, rod_torque_nm }
    }

    /// Loads on both carbodies from their 6-DOF states (the FMU's path). Always inlined, with
    /// `loads_on_rod`, so that the caller's loads are built in place, not copied.
    #[inline(always)]
    pub fn loads(&self, state: &ConnectionState, a: &BodyState, b: &BodyState) -> Result<Loads, GeometryError> {
        // The rod checked where it was built (`rod()` would copy it into its result).
        self.with_rod_of_states(a, b, |rod| {
            self.check(rod)?;
            Ok(self.loads_on_rod(state, rod))
        })
    }

    /// `loads`, written into `out` (a caller that keeps the loads saves the copy of 42
    /// numbers); on an error `out` is unchanged.
    #[inline(always)]
    pub fn loads_into(
        &self,
        state: &ConnectionState,
        a: &BodyState,
        b: &BodyState,
        out: &mut Loads,
    ) -> Result<(), GeometryError> {
        self.with_rod_of_states(a, b, |rod| {
            self.check(rod)?;
            *out = self.loads_on_rod(state, rod);
            Ok(())
        })
    }

    /// The loads and their directional derivative along the input direction (da, db): the
    /// derivative of every output (every field of `Loads`) with respect to the 24 inputs,
    /// applied to (da, db), where a `BodyState` used as a direction holds the derivative of
    /// each input (position, roll, pitch, yaw, velocity, angular velocity). The committed
    /// state (the friction states) is held fixed, as the FMU's outputs are functions of the
    /// inputs and the committed state. One forward-mode dual evaluation; on a kink the
    /// derivative is one-sided, that of the branch the value takes. The first result equals
    /// `loads(state, a, b)` exactly.
    pub fn loads_derivative(
        &self,
        state: &ConnectionState,
        a: &BodyState,
        b: &BodyState,
        da: &BodyState,
        db: &BodyState,
    ) -> Result<(Loads, Loads), GeometryError> {
        let (a, b) = (a.lift(da), b.lift(db));
        let rod = self.rod_unchecked([&a, &b]);
        // The values of a dual rod are the f64 rod: the same check as `rod()`.
        self.check(&rod.map(|x: Dual| x.re))?;
        let loads = self.loads_on_rod(state, &rod);
        Ok((loads.map(|x| x.re), loads.map(|x| x.eps)))
    }

    /// Loads for a rod already computed (and checked); on `f64` or on dual numbers.
    #[inline(always)]
    pub fn loads_on_rod<S: Scalar>(&self, state: &ConnectionState, rod: &Rod<S>) -> Loads<S> {
        let RodLoads { mut loads, rod_torque_nm } = self.rod_loads(state, rod);
        let n = rod.direction;
        let torque = rod.body_z[0] * rod_torque_nm[0] + rod.body_z[1] * rod_torque_nm[1];
        let shear = torque.cross(&n) / rod.length_m;
        if let Some(followers) = &rod.followers {
            // Virtual work of X (§4.3): the gear force and the rod torques' work as X moves
            // the rod's direction, carried along n.w.
            let w = followers.separation_rate;
            loads.rod_force_n = (loads.coupler_force_n - dot(&torque, &n.cross(&w)) / rod.length_m) / dot(&n, &w);
        }
        let force_a = n * loads.rod_force_n + shear;
        // The twist about the rod axis cannot be carried by shear: the pins react it, half each.
        let half_twist = n * (dot(&torque, &n) * 0.5);
        loads.force_n = [force_a, -force_a];
        for i in 0..2 {
            let arm = rod.pivot[i] - rod.origin[i];
            loads.moment_nm[i] = arm.cross(&loads.force_n[i]) - rod.body_z[i] * rod_torque_nm[i] + half_twist;
        }
        loads
    }

    /// The paper's planar model, docs/model.md §4.1 as written (for checking the 3-D path).
    pub fn loads_planar(&self, state: &ConnectionState, a: &PlanarBody, b: &PlanarBody) -> Loads {
        let c = [-self.params.sides[0].pivot_m.x, self.params.sides[1].pivot_m.x];
        let rod = rod_planar([a, b], c, self.params.length_m);
        let RodLoads { mut loads, rod_torque_nm } = self.rod_loads(state, &rod);
        let (nx, ny) = (rod.direction.x, rod.direction.y);
        let (tx, ty) = (-ny, nx);
        let q = -(rod_torque_nm[0] + rod_torque_nm[1]) / rod.length_m;
        let f = loads.coupler_force_n;
        let fa = (f * nx - q * tx, f * ny - q * ty);
        let cross = |r: Vector3<f64>, fx: f64, fy: f64| r.x * fy - r.y * fx;
        loads.force_n = [Vector3::new(fa.0, fa.1, 0.0), Vector3::new(-fa.0, -fa.1, 0.0)];
        let ma = cross(rod.pivot[0] - rod.origin[0], fa.0, fa.1) - rod_torque_nm[0];
        let mb = cross(rod.pivot[1] - rod.origin[1], -fa.0, -fa.1) - rod_torque_nm[1];
        loads.moment_nm = [Vector3::new(0.0, 0.0, ma), Vector3::new(0.0, 0.0, mb)];
        loads
    }

    pub fn law(&self) -> &DraftGearLaw {
        &self.law
    }

    /// The part of `loads.dissipated_power_w` whose energy a step integrates over time: all
    /// of it except that of the laws that book their own exactly when committed: the Friction
    /// draft-gear law (docs/model.md §2.2) and ElasticSlip friction pairs (§3.3).
    #[inline]
    pub fn integrated_power_w(&self, loads: &Loads) -> f64 {
        let mut power = loads.dissipated_power_w;
        if self.law.follows_path() {
            power -= loads.gear.dissipated_power_w;
        }
        for i in 0..2 {
            if matches!(&self.params.sides[i].system.friction, Some(pair) if !pair.integrates_power()) {
                power -= loads.friction[i].dissipated_power_w;
            }
        }
        power
    }

    /// Moves the draft-gear law's state to the gears' compression (`gear_compression`) along a
    /// monotone path and adds the energy it dissipates (nothing for a law that does not follow
    /// the path). A step whose path turns calls this at points along it and at its end, then
    /// `commit_friction_pairs`.
    pub fn advance_gear(&self, state: &mut ConnectionState, compression_m: f64) {
        self.law.advance(&self.gear, &mut state.gear, compression_m, &mut state.dissipated_energy_j);
    }

    /// Commits the state at the end of a step whose end inputs gave `loads` with this `state`
    /// (a held step: the loads the outputs were read from): the friction states and the
    /// draft-gear law's state, which moves to the response in `loads` (the law is not evaluated
    /// again); adds the energy dissipated over the step: `integrated_j` (the integral of
    /// `integrated_power_w`) plus the law's own (Friction).
    pub fn commit(&self, state: &mut ConnectionState, loads: &Loads, integrated_j: f64) {
        let (x, response) = (loads.gear_compression_m, &loads.gear);
        self.law.commit(&self.gear, &mut state.gear, x, response, &mut state.dissipated_energy_j);
        self.commit_friction_pairs(state, loads, integrated_j);
    }

    /// Commits the friction pairs to the end of a step whose end inputs gave `loads` and adds
    /// `integrated_j` and the pairs' own (ElasticSlip); the draft-gear law's state is not moved
    /// (a step whose path turns moves it with `advance_gear`, then commits this).
    pub fn commit_friction_pairs(&self, state: &mut ConnectionState, loads: &Loads, integrated_j: f64) {
        let mut energy_j = integrated_j;
        for i in 0..2 {
            if let Some(pair) = &self.params.sides[i].system.friction {
                energy_j += pair.commit(&mut state.friction[i], &loads.friction[i], loads.angle_rad[i]);
            }
        }
        state.dissipated_energy_j += energy_j;
    }

    /// Energy stored in the connection's friction pairs \[J\] (ElasticSlip's 1/2 k_f z^2,
    /// docs/model.md §3.3): with the draft-gear law's, what a cycle that does not end at rest
    /// still holds.
    pub fn friction_stored_energy_j(&self, state: &ConnectionState) -> f64 {
        (0..2)
            .filter_map(|i| {
                self.params.sides[i].system.friction.as_ref().map(|p| p.stored_energy_j(&state.friction[i]))
            })
            .sum()
    }

    /// Advances the state over a step of length h with the inputs held.
    pub fn step_held(
        &self,
        state: &mut ConnectionState,
        a: &BodyState,
        b: &BodyState,
        h: f64,
    ) -> Result<Loads, GeometryError> {
        let loads = self.loads(state, a, b)?;
        self.commit(state, &loads, self.integrated_power_w(&loads) * h);
        Ok(loads)
    }
}

#[cfg(test)]
mod tests;

#[cfg(test)]
mod jacobian_tests;
