//! The section's parameters with their documented defaults (docs/vehicle-host.md §7 gives the
//! source and confidence of every number).

use serde::{Deserialize, Serialize};
use std::fmt;

pub use crate::choices::Wheelsets;

/// A parameter the model refuses, named by its field.
#[derive(Clone, Debug, PartialEq)]
pub struct ParameterError {
    pub field: &'static str,
    pub reason: String,
}

impl fmt::Display for ParameterError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "parameter {}: {}", self.field, self.reason)
    }
}

impl std::error::Error for ParameterError {}

/// All physical parameters of one Bo-Bo section, SI units in the names.
///
/// Frames: x forward, y left, z up; heights are above the rail top; per-unit stiffnesses and
/// dampers act per element (an axle box, a flexicoil unit, a damper).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SectionParameters {
    // Wheel–rail geometry
    pub wheel_radius_m: f64,
    pub conicity: f64,
    /// Tread contact angle δ0 at the centred position (rad).
    pub contact_angle_rad: f64,
    /// Contact-angle parameter ε: δL − δR = 2 ε y / l0 (Wickens).
    pub contact_angle_parameter: f64,
    pub contact_half_distance_m: f64,
    pub flangeway_clearance_m: f64,
    /// Lateral stiffness of the flange–rail contact beyond the clearance (per wheel).
    pub flange_stiffness_n_per_m: f64,
    /// Flange penetration beyond which the model leaves its validity (step refused).
    pub flange_max_penetration_m: f64,
    pub rail_crown_radius_m: f64,
    pub youngs_modulus_pa: f64,
    pub poisson_ratio: f64,
    // Creep force law (Polach)
    pub adhesion_coefficient: f64,
    pub polach_ka: f64,
    pub polach_ks: f64,
    /// Polach falling friction: μ = μ0 ((1 − A) e^(−B w) + A).
    pub friction_ratio_a: f64,
    pub friction_decay_b_s_per_m: f64,
    /// Speed below which creepages are referred to this speed instead (regularisation).
    pub creep_reference_speed_min_m_s: f64,
    /// Speed below which the electric brake fades out linearly.
    pub brake_fade_speed_m_s: f64,
    // Geometry
    pub wheelbase_m: f64,
    pub bogie_base_m: f64,
    pub coupler_base_m: f64,
    pub carbody_cg_height_m: f64,
    pub bogie_cg_height_m: f64,
    pub secondary_height_m: f64,
    pub reference_point_height_m: f64,
    pub traction_rod_height_m: f64,
    pub primary_half_spacing_m: f64,
    pub secondary_half_spacing_m: f64,
    /// Longitudinal half spacing of the two flexicoil units on one side of a bogie.
    pub secondary_longitudinal_half_spacing_m: f64,
    pub yaw_damper_half_spacing_m: f64,
    // Masses and inertias (roll, pitch, yaw about the body's centre of mass)
    pub carbody_mass_kg: f64,
    pub carbody_inertia_kg_m2: [f64; 3],
    pub bogie_mass_kg: f64,
    pub bogie_inertia_kg_m2: [f64; 3],
    pub wheelset_mass_kg: f64,
    pub wheelset_inertia_kg_m2: [f64; 3],
    // Primary suspension, per axle box, [x, y, z]
    pub primary_stiffness_n_per_m: [f64; 3],
    pub primary_damping_n_s_per_m: [f64; 3],
    // Secondary (flexicoil) suspension, per unit (4 per bogie), [x, y, z]
    pub secondary_stiffness_n_per_m: [f64; 3],
    /// Secondary lateral damper per bogie.
    pub secondary_lateral_damping_n_s_per_m: f64,
    /// Secondary vertical damper per bogie side.
    pub secondary_vertical_damping_n_s_per_m: f64,
    /// Yaw damper (longitudinal, per bogie side): linear slope and saturation force.
    pub yaw_damping_n_s_per_m: f64,
    pub yaw_damper_saturation_n: f64,
    pub lateral_stop_gap_m: f64,
    /// Lateral stop characteristic beyond the gap: (penetration m, force N) pairs, ascending.
    pub lateral_stop_curve: Vec<[f64; 2]>,
    pub traction_rod_stiffness_n_per_m: f64,
    pub anti_roll_stiffness_nm_per_rad: f64,
    // Track
    pub track_curve_radius_m: f64,
    pub track_cant_m: f64,
    pub track_transition_length_m: f64,
    /// Distance travelled at which the entry transition starts.
    pub track_curve_start_m: f64,
    pub track_irregularity_amplitude: f64,
    pub track_seed: u64,
    // Initial state
    pub initial_x_m: f64,
    pub initial_speed_m_s: f64,
    pub initial_wheelset_lateral_offset_m: f64,
    pub wheelsets: Wheelsets,
    /// Where the track probes read the track (docs/vehicle-host.md §4.3): distances along the
    /// track from the carbody reference point, + ahead.
    pub track_probe_offset_m: [f64; 4],
}

impl Default for SectionParameters {
    /// Sources: docs/vehicle-host.md §7 (paper Table 1, Zhai's locomotive set, GZ18, Manchester
    /// benchmark, Polach/Spiryagin; assumptions marked there).
    fn default() -> Self {
        let wheelset_mass_kg = 5827.0;
        let bogie_mass_kg = 15293.0;
        let section_mass_kg = 100_000.0;
        let carbody_mass_kg = section_mass_kg - 2.0 * bogie_mass_kg - 4.0 * wheelset_mass_kg;
        // Zhai's ordinary locomotive carbody inertias scaled to this carbody mass.
        let inertia_scale = carbody_mass_kg / 72452.0;
        SectionParameters {
            wheel_radius_m: 0.625,
            conicity: 0.1,
            contact_angle_rad: 0.1,
            contact_angle_parameter: 5.0,
            contact_half_distance_m: 0.7465,
            flangeway_clearance_m: 0.009,
            flange_stiffness_n_per_m: 40.0e6,
            flange_max_penetration_m: 0.010,
            rail_crown_radius_m: 0.3,
            youngs_modulus_pa: 210.0e9,
            poisson_ratio: 0.3,
            adhesion_coefficient: 0.36,
            polach_ka: 1.0,
            polach_ks: 1.0,
            friction_ratio_a: 0.38,
            friction_decay_b_s_per_m: 0.7,
            creep_reference_speed_min_m_s: 1.0,
            brake_fade_speed_m_s: 1.0,
            wheelbase_m: 2.6,
            bogie_base_m: 10.8,
            coupler_base_m: 15.652,
            carbody_cg_height_m: 2.099,
            bogie_cg_height_m: 0.765,
            secondary_height_m: 0.684,
            reference_point_height_m: 0.88,
            traction_rod_height_m: 0.5,
            primary_half_spacing_m: 0.978,
            secondary_half_spacing_m: 0.978,
            secondary_longitudinal_half_spacing_m: 0.5,
            yaw_damper_half_spacing_m: 1.2,
            carbody_mass_kg,
            carbody_inertia_kg_m2: [1.604e5 * inertia_scale, 1.71e6 * inertia_scale, 1.92e6 * inertia_scale],
            bogie_mass_kg,
            bogie_inertia_kg_m2: [6263.7, 59091.0, 39699.0],
            wheelset_mass_kg,
            wheelset_inertia_kg_m2: [2913.0, 408.0, 4126.0],
            primary_stiffness_n_per_m: [54.55e6, 7.24e6, 9.615e6],
            primary_damping_n_s_per_m: [15.0e3, 2.0e3, 100.0e3],
            secondary_stiffness_n_per_m: [0.26e6, 0.26e6, 2.679e6 / 2.0],
            secondary_lateral_damping_n_s_per_m: 2.0 * 60.0e3,
            secondary_vertical_damping_n_s_per_m: 80.0e3,
            yaw_damping_n_s_per_m: 600.0e3,
            yaw_damper_saturation_n: 12.0e3,
            lateral_stop_gap_m: 0.060,
            lateral_stop_curve: vec![
                [0.0, 0.0],
                [0.005, 600.0],
                [0.010, 1760.0],
                [0.015, 3730.0],
                [0.020, 6870.0],
                [0.025, 11580.0],
                [0.030, 17170.0],
                [0.035, 29200.0],
                [0.040, 230000.0],
            ],
            traction_rod_stiffness_n_per_m: 10.0e6,
            anti_roll_stiffness_nm_per_rad: 3.5e6,
            track_curve_radius_m: 0.0,
            track_cant_m: 0.0,
            track_transition_length_m: 0.0,
            track_curve_start_m: 0.0,
            track_irregularity_amplitude: 0.0,
            track_seed: 1,
            initial_x_m: 0.0,
            initial_speed_m_s: 20.0,
            initial_wheelset_lateral_offset_m: 0.0,
            wheelsets: Wheelsets::Free,
            track_probe_offset_m: [0.0; 4],
        }
    }
}

fn check(field: &'static str, ok: bool, reason: &str) -> Result<(), ParameterError> {
    if ok {
        Ok(())
    } else {
        Err(ParameterError { field, reason: reason.to_string() })
    }
}

fn positive(field: &'static str, v: f64) -> Result<(), ParameterError> {
    check(field, v.is_finite() && v > 0.0, &format!("must be finite and > 0 (is {})", v))
}

fn non_negative(field: &'static str, v: f64) -> Result<(), ParameterError> {
    check(field, v.is_finite() && v >= 0.0, &format!("must be finite and >= 0 (is {})", v))
}

fn finite(field: &'static str, v: f64) -> Result<(), ParameterError> {
    check(field, v.is_finite(), &format!("must be finite (is {})", v))
}

impl SectionParameters {
    /// Refuses what the model cannot compute: NaN, non-positive masses or radii, impossible
    /// geometry.
    pub fn validate(&self) -> Result<(), ParameterError> {
        positive("wheel_radius_m", self.wheel_radius_m)?;
        non_negative("conicity", self.conicity)?;
        check("conicity", self.conicity < 1.0, "must be < 1")?;
        finite("contact_angle_rad", self.contact_angle_rad)?;
        check("contact_angle_rad", self.contact_angle_rad.abs() < 1.2, "tread contact angle must be below 1.2 rad")?;
        non_negative("contact_angle_parameter", self.contact_angle_parameter)?;
        positive("contact_half_distance_m", self.contact_half_distance_m)?;
        positive("flangeway_clearance_m", self.flangeway_clearance_m)?;
        positive("flange_stiffness_n_per_m", self.flange_stiffness_n_per_m)?;
        positive("flange_max_penetration_m", self.flange_max_penetration_m)?;
        positive("rail_crown_radius_m", self.rail_crown_radius_m)?;
        positive("youngs_modulus_pa", self.youngs_modulus_pa)?;
        check(
            "poisson_ratio",
            self.poisson_ratio.is_finite() && self.poisson_ratio >= 0.0 && self.poisson_ratio < 0.5,
            "must lie in [0, 0.5)",
        )?;
        positive("adhesion_coefficient", self.adhesion_coefficient)?;
        check(
            "polach_ka",
            self.polach_ka.is_finite() && self.polach_ka > 0.0 && self.polach_ka <= 1.0,
            "must lie in (0, 1]",
        )?;
        check(
            "polach_ks",
            self.polach_ks.is_finite() && self.polach_ks > 0.0 && self.polach_ks <= self.polach_ka,
            "must lie in (0, polach_ka]",
        )?;
        check(
            "friction_ratio_a",
            self.friction_ratio_a.is_finite() && self.friction_ratio_a > 0.0 && self.friction_ratio_a <= 1.0,
            "must lie in (0, 1]",
        )?;
        non_negative("friction_decay_b_s_per_m", self.friction_decay_b_s_per_m)?;
        positive("creep_reference_speed_min_m_s", self.creep_reference_speed_min_m_s)?;
        positive("brake_fade_speed_m_s", self.brake_fade_speed_m_s)?;
        positive("wheelbase_m", self.wheelbase_m)?;
        positive("bogie_base_m", self.bogie_base_m)?;
        check(
            "bogie_base_m",
            self.bogie_base_m > self.wheelbase_m,
            "must exceed wheelbase_m (the bogies would overlap)",
        )?;
        positive("coupler_base_m", self.coupler_base_m)?;
        check(
            "coupler_base_m",
            self.coupler_base_m > self.bogie_base_m,
            "must exceed bogie_base_m (the couplers lie beyond the bogies)",
        )?;
        positive("carbody_cg_height_m", self.carbody_cg_height_m)?;
        positive("bogie_cg_height_m", self.bogie_cg_height_m)?;
        positive("secondary_height_m", self.secondary_height_m)?;
        positive("reference_point_height_m", self.reference_point_height_m)?;
        positive("traction_rod_height_m", self.traction_rod_height_m)?;
        positive("primary_half_spacing_m", self.primary_half_spacing_m)?;
        positive("secondary_half_spacing_m", self.secondary_half_spacing_m)?;
        non_negative("secondary_longitudinal_half_spacing_m", self.secondary_longitudinal_half_spacing_m)?;
        positive("yaw_damper_half_spacing_m", self.yaw_damper_half_spacing_m)?;
        positive("carbody_mass_kg", self.carbody_mass_kg)?;
        positive("bogie_mass_kg", self.bogie_mass_kg)?;
        positive("wheelset_mass_kg", self.wheelset_mass_kg)?;
        for i in 0..3 {
            positive("carbody_inertia_kg_m2", self.carbody_inertia_kg_m2[i])?;
            positive("bogie_inertia_kg_m2", self.bogie_inertia_kg_m2[i])?;
            positive("wheelset_inertia_kg_m2", self.wheelset_inertia_kg_m2[i])?;
            positive("primary_stiffness_n_per_m", self.primary_stiffness_n_per_m[i])?;
            non_negative("primary_damping_n_s_per_m", self.primary_damping_n_s_per_m[i])?;
            positive("secondary_stiffness_n_per_m", self.secondary_stiffness_n_per_m[i])?;
        }
        non_negative("secondary_lateral_damping_n_s_per_m", self.secondary_lateral_damping_n_s_per_m)?;
        non_negative("secondary_vertical_damping_n_s_per_m", self.secondary_vertical_damping_n_s_per_m)?;
        non_negative("yaw_damping_n_s_per_m", self.yaw_damping_n_s_per_m)?;
        positive("yaw_damper_saturation_n", self.yaw_damper_saturation_n)?;
        positive("lateral_stop_gap_m", self.lateral_stop_gap_m)?;
        let curve = &self.lateral_stop_curve;
        check(
            "lateral_stop_curve",
            curve.len() >= 2 && curve[0] == [0.0, 0.0],
            "needs at least two points starting at [0, 0]",
        )?;
        check(
            "lateral_stop_curve",
            curve
                .windows(2)
                .all(|w| w[1][0].is_finite() && w[1][1].is_finite() && w[1][0] > w[0][0] && w[1][1] >= w[0][1]),
            "penetrations must ascend and forces must not decrease",
        )?;
        positive("traction_rod_stiffness_n_per_m", self.traction_rod_stiffness_n_per_m)?;
        non_negative("anti_roll_stiffness_nm_per_rad", self.anti_roll_stiffness_nm_per_rad)?;
        finite("track_curve_radius_m", self.track_curve_radius_m)?;
        check(
            "track_curve_radius_m",
            self.track_curve_radius_m == 0.0 || self.track_curve_radius_m.abs() >= 50.0,
            "0 (tangent) or |R| >= 50 m",
        )?;
        finite("track_cant_m", self.track_cant_m)?;
        check("track_cant_m", self.track_cant_m.abs() <= 0.2, "|cant| must not exceed 0.2 m")?;
        non_negative("track_transition_length_m", self.track_transition_length_m)?;
        finite("track_curve_start_m", self.track_curve_start_m)?;
        non_negative("track_irregularity_amplitude", self.track_irregularity_amplitude)?;
        check(
            "track_irregularity_amplitude",
            self.track_irregularity_amplitude <= 10.0,
            "must not exceed 10 (times the spectrum's level)",
        )?;
        finite("initial_x_m", self.initial_x_m)?;
        finite("initial_speed_m_s", self.initial_speed_m_s)?;
        check("initial_speed_m_s", self.initial_speed_m_s.abs() <= 100.0, "|speed| must not exceed 100 m/s")?;
        finite("initial_wheelset_lateral_offset_m", self.initial_wheelset_lateral_offset_m)?;
        check(
            "initial_wheelset_lateral_offset_m",
            self.initial_wheelset_lateral_offset_m.abs() < self.flangeway_clearance_m + self.flange_max_penetration_m,
            "must lie within the flangeway clearance plus the flange's valid penetration",
        )?;
        for offset in self.track_probe_offset_m {
            finite("track_probe_offset_m", offset)?;
        }
        let l0 = self.contact_half_distance_m;
        check(
            "primary_half_spacing_m",
            self.primary_half_spacing_m < 3.0 * l0,
            "axle boxes further than 3 contact half-distances from the centre",
        )?;
        check(
            "carbody_cg_height_m",
            self.carbody_cg_height_m > self.secondary_height_m,
            "must lie above secondary_height_m",
        )?;
        check(
            "bogie_cg_height_m",
            self.bogie_cg_height_m > self.wheel_radius_m * 0.5,
            "must lie above half the wheel radius",
        )?;
        Ok(())
    }
}
