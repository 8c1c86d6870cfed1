//! Validation of the section against textbook and published values (docs/vehicle-host.md §6).

use super::*;

fn run(section: &mut Section, seconds: f64, dt: f64, loads: &ExternalLoads) {
    let steps = (seconds / dt).round() as usize;
    for _ in 0..steps {
        section.advance(dt, loads).unwrap();
    }
}

#[test]
fn defaults_are_valid_and_at_rest_in_equilibrium() {
    let p = SectionParameters::default();
    p.validate().unwrap();
    let mut s = Section::new(p).unwrap();
    run(&mut s, 0.5, 1e-3, &ExternalLoads::default());
    let r = s.report();
    for j in 0..4 {
        assert!(r.wheelset_lateral_m[j].abs() < 1e-9, "{:?}", r.wheelset_lateral_m);
        for side in 0..2 {
            let q0 = s.model().static_wheel_load_n;
            assert!((r.wheel_q_n[j][side] - q0).abs() < 1e-6 * q0, "{:?}", r.wheel_q_n);
        }
    }
    let e = r.energy;
    assert!(e.residual_j().abs() < 1e-3, "{:?}", e);
}

/// Each refusal names the field, and the message carries the name and the value.
fn refused(p: SectionParameters) -> ParameterError {
    let e = Section::new(p).unwrap_err();
    assert!(e.to_string().contains(e.field), "{}", e);
    e
}

#[test]
fn bad_parameters_are_named() {
    let d = SectionParameters::default;
    let e = refused(SectionParameters { carbody_mass_kg: -1.0, ..d() });
    assert_eq!(e.field, "carbody_mass_kg");
    assert!(e.to_string().contains("-1"), "{}", e);
    assert_eq!(refused(SectionParameters { bogie_mass_kg: -1.0, ..d() }).field, "bogie_mass_kg");
    assert_eq!(refused(SectionParameters { wheelset_mass_kg: 0.0, ..d() }).field, "wheelset_mass_kg");
    assert_eq!(refused(SectionParameters { wheel_radius_m: 0.0, ..d() }).field, "wheel_radius_m");
    assert_eq!(refused(SectionParameters { conicity: f64::NAN, ..d() }).field, "conicity");
    assert_eq!(refused(SectionParameters { wheelbase_m: 11.0, ..d() }).field, "bogie_base_m");
    assert_eq!(
        refused(SectionParameters { bogie_inertia_kg_m2: [6263.7, f64::NAN, 39699.0], ..d() }).field,
        "bogie_inertia_kg_m2"
    );
    assert_eq!(
        refused(SectionParameters { initial_wheelset_lateral_offset_m: 0.05, ..d() }).field,
        "initial_wheelset_lateral_offset_m"
    );
}

#[test]
fn non_finite_loads_are_refused_and_leave_the_section_unchanged() {
    let mut s = Section::new(SectionParameters::default()).unwrap();
    let before = s.state().to_vec();
    let mut loads = ExternalLoads::default();
    loads.rear_moment_nm[2] = f64::NAN;
    let e = s.advance(1e-3, &loads).unwrap_err();
    assert_eq!(e, StepError::NonFiniteLoad { input: "rear moment" });
    assert!(e.to_string().contains("rear moment"));
    assert_eq!(s.state(), &before[..]);
    assert_eq!(s.time_s(), 0.0);
    // Every input, each named.
    let d = ExternalLoads::default;
    let cases: [(ExternalLoads, &str); 6] = [
        (ExternalLoads { front_force_n: [0.0, f64::NAN, 0.0], ..d() }, "front force"),
        (ExternalLoads { front_moment_nm: [f64::INFINITY, 0.0, 0.0], ..d() }, "front moment"),
        (ExternalLoads { rear_force_n: [0.0, 0.0, f64::NAN], ..d() }, "rear force"),
        (ExternalLoads { rear_moment_nm: [0.0, f64::NAN, 0.0], ..d() }, "rear moment"),
        (ExternalLoads { brake_force_n: f64::NAN, ..d() }, "brake force"),
        (ExternalLoads { traction_force_n: f64::NEG_INFINITY, ..d() }, "traction force"),
    ];
    for (loads, name) in cases.iter() {
        let e = s.advance(1e-3, loads).unwrap_err();
        assert_eq!(e, StepError::NonFiniteLoad { input: name });
        assert!(e.to_string().contains(name), "{}", e);
    }
    assert_eq!(s.state(), &before[..]);
}

fn relative(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn free_wheelset_hunts_at_klingels_wavelength() {
    let p = validation::free_wheelset_parameters(5.0, 0.003);
    let expected = validation::klingel_wavelength_m(&p);
    let history = validation::lateral_history(p, 9.0, 1e-3, &ExternalLoads::default()).unwrap();
    let measured = validation::wavelength_m(&history).unwrap();
    assert!(relative(measured, expected) < 0.02, "measured {} m, Klingel {} m", measured, expected);
}

#[test]
fn rigid_bogie_hunts_at_the_rigid_bogie_wavelength() {
    // 1 mm: the small-amplitude (linear) regime of the formula.
    let p = validation::isolated_rigid_bogie_parameters(5.0, 0.001);
    let kalker = Section::new(p.clone()).unwrap().model().hertz.kalker;
    let expected = validation::rigid_bogie_wavelength_m(&p, kalker[1] / kalker[0]);
    let history = validation::lateral_history(p, 17.0, 1e-3, &ExternalLoads::default()).unwrap();
    let measured = validation::wavelength_m(&history).unwrap();
    assert!(relative(measured, expected) < 0.02, "measured {} m, rigid bogie {} m", measured, expected);
}

#[test]
fn free_wheelset_curves_at_the_pure_rolling_offset_then_in_flange_contact() {
    let free = validation::free_wheelset_parameters(10.0, 0.0);
    let (r0, l0, lambda) = (free.wheel_radius_m, free.contact_half_distance_m, free.conicity);
    let clearance = free.flangeway_clearance_m;
    for &radius in &[1000.0, -2000.0] {
        let (y, outer_y) = validation::steady_curving(free.clone(), radius).unwrap();
        let expected = -r0 * l0 / (lambda * radius);
        for (j, yj) in y.iter().enumerate() {
            assert!(
                relative(*yj, expected) < 0.01,
                "R {}: wheelset {} at {} m, pure rolling {} m",
                radius,
                j + 1,
                yj,
                expected
            );
        }
        assert!(outer_y.abs() < 1.0e3, "R {}: outer wheel lateral force {} N", radius, outer_y);
    }
    // R = 400 m: pure rolling would need 11.7 mm, beyond the 9 mm clearance: every wheelset
    // runs against its outer flange, which carries the saturated lateral creep force.
    let radius = 400.0;
    assert!(r0 * l0 / (lambda * radius) > clearance);
    let (y, outer_y) = validation::steady_curving(free.clone(), radius).unwrap();
    for yj in y.iter() {
        assert!(-yj > clearance && -yj < clearance + free.flange_max_penetration_m, "offsets {:?} m", y);
    }
    assert!(outer_y > 20.0e3, "outer wheel lateral force {} N", outer_y);
    // The default section at R = 300 m: its leading wheelset in flange contact, the trailing
    // one of the same bogie inside the play (the primary suspension holds it).
    let p = SectionParameters { initial_speed_m_s: 10.0, ..SectionParameters::default() };
    let (y, outer_y) = validation::steady_curving(p.clone(), 300.0).unwrap();
    assert!(-y[0] > clearance && -y[0] < clearance + p.flange_max_penetration_m, "offset {} m", y[0]);
    assert!(y[1].abs() < clearance, "trailing offset {} m", y[1]);
    assert!(outer_y > 20.0e3, "outer wheel lateral force {} N", outer_y);
}

/// Seed 1 at x = −51.9 m puts the rails' alignment beyond the flangeway clearance of the
/// ideal centre line: the section starts on the rails that are there (docs/vehicle-host.md §4.2).
#[test]
fn the_section_starts_on_the_irregular_rails() {
    let p = SectionParameters {
        initial_speed_m_s: 60.0 / 3.6,
        initial_x_m: -51.936,
        track_irregularity_amplitude: 1.0,
        track_seed: 1,
        adhesion_coefficient: 0.55,
        ..SectionParameters::default()
    };
    let mut s = Section::new(p).unwrap();
    let q0 = s.model().static_wheel_load_n;
    s.advance(1e-3, &ExternalLoads::default()).unwrap();
    let r = s.report();
    // Started on the ideal centre line the wheels carried up to 18 times the static load; what
    // remains (about 10 %) is the suspension, set up for level rails, settling on the profile.
    for j in 0..4 {
        for side in 0..2 {
            assert!((r.wheel_q_n[j][side] - q0).abs() < 0.2 * q0, "wheel loads {:?} N, static {} N", r.wheel_q_n, q0);
        }
    }
    run(&mut s, 2.0, 1e-3, &ExternalLoads::default());
}

#[test]
fn energy_closes_braking_in_a_canted_transition_on_irregular_track() {
    let p = SectionParameters {
        initial_speed_m_s: 20.0,
        initial_wheelset_lateral_offset_m: 0.002,
        track_curve_radius_m: 600.0,
        track_cant_m: 0.08,
        track_transition_length_m: 40.0,
        track_curve_start_m: 5.0,
        track_irregularity_amplitude: 1.0,
        ..SectionParameters::default()
    };
    let mut s = Section::new(p).unwrap();
    let loads = ExternalLoads {
        front_force_n: [-80.0e3, 3.0e3, 0.0],
        front_moment_nm: [0.0, 0.0, 5.0e3],
        rear_force_n: [20.0e3, -1.0e3, 0.0],
        rear_moment_nm: [0.0, 0.0, -2.0e3],
        brake_force_n: 40.0e3,
        traction_force_n: 0.0,
    };
    run(&mut s, 4.0, 1e-3, &loads);
    let e = s.report().energy;
    assert!(e.track_work_j.abs() > 0.0 && e.dissipated_contact_j > 0.0);
    assert!(e.residual_j().abs() < 1e-6 * e.flow_j(), "residual {} J of {} J: {:?}", e.residual_j(), e.flow_j(), e);
}

#[test]
fn halving_the_communication_step_changes_results_by_under_one_percent() {
    let p = SectionParameters {
        initial_speed_m_s: 25.0,
        initial_wheelset_lateral_offset_m: 0.004,
        track_irregularity_amplitude: 1.0,
        ..SectionParameters::default()
    };
    let loads = ExternalLoads { brake_force_n: 60.0e3, ..ExternalLoads::default() };
    let coarse = validation::lateral_history(p.clone(), 2.0, 1e-3, &loads).unwrap();
    let fine = validation::lateral_history(p, 2.0, 0.5e-3, &loads).unwrap();
    let peak = coarse.iter().map(|h| h.1.abs()).fold(0.0, f64::max);
    for (i, c) in coarse.iter().enumerate() {
        let f = fine[2 * i + 1];
        assert!((c.1 - f.1).abs() < 0.01 * peak, "t {}: {} vs {}", i, c.1, f.1);
        assert!(relative(c.2, f.2) < 0.01);
    }
}

#[test]
fn linear_critical_speed_lies_above_the_design_speed_and_the_section_is_stable_there() {
    let p = SectionParameters::default();
    let design = 120.0 / 3.6;
    let (growth, _) = linear::largest_oscillatory_growth(&p, design).unwrap();
    assert!(growth < 0.0, "growth {} 1/s at 120 km/h", growth);
    let critical = linear::critical_speed(&p, 10.0, 100.0, 9).unwrap().unwrap();
    assert!(critical > design, "critical {} m/s", critical);
    // Nonlinear run at 120 km/h from a 4 mm offset: the hunting decays.
    let start = SectionParameters { initial_speed_m_s: design, initial_wheelset_lateral_offset_m: 0.004, ..p };
    let history = validation::lateral_history(start, 6.0, 1e-3, &ExternalLoads::default()).unwrap();
    let last = history[history.len() - 1000..].iter().map(|h| h.1.abs()).fold(0.0, f64::max);
    assert!(last < 0.0005, "amplitude {} m after 6 s", last);
}

/// The ramp-down at 10 kN braking (about 0.1 m/s², quasi-static: docs/vehicle-host.md §6.3
/// shows the measured speed converging from below as the ramp slows) against the Hopf point of
/// the linearised model: within 10 %, and above the design speed.
#[test]
fn nonlinear_critical_speed_from_a_ramp_down_agrees_with_the_linear_one_within_ten_percent() {
    let p = SectionParameters::default();
    let linear = linear::critical_speed(&p, 10.0, 100.0, 9).unwrap().unwrap();
    let (nonlinear, _) = validation::ramp_down_critical_speed(&p, 1.1 * linear, 10.0e3, 200.0, 0.002, 3.0).unwrap();
    let nonlinear = nonlinear.expect("the section hunts at the start of the ramp");
    assert!(relative(nonlinear, linear) < 0.10, "nonlinear {} m/s, linear {} m/s", nonlinear, linear);
    assert!(nonlinear > 120.0 / 3.6, "nonlinear {} m/s", nonlinear);
}

#[test]
fn locked_wheelsets_stay_on_the_centre_line_and_take_the_lateral_load() {
    let p = SectionParameters {
        wheelsets: Wheelsets::LockedToTrack,
        initial_wheelset_lateral_offset_m: 0.003,
        ..SectionParameters::default()
    };
    let mut s = Section::new(p).unwrap();
    let loads = ExternalLoads { front_force_n: [0.0, 40.0e3, 0.0], ..ExternalLoads::default() };
    run(&mut s, 1.0, 1e-3, &loads);
    let r = s.report();
    let total_h: f64 = r.wheelset_h_n.iter().sum();
    for j in 0..4 {
        assert_eq!(r.wheelset_lateral_m[j], 0.0);
        assert_eq!(r.wheelset_yaw_rad[j], 0.0);
    }
    // The rails hold the lateral load (less what the carbody still accelerates with).
    assert!(total_h < -20.0e3, "rail lateral force {} N", total_h);
}

#[test]
fn flange_too_deep_is_refused_with_the_wheelset_named() {
    let p = SectionParameters { initial_speed_m_s: 5.0, ..SectionParameters::default() };
    let mut s = Section::new(p).unwrap();
    let loads =
        ExternalLoads { front_force_n: [0.0, 2.0e6, 0.0], rear_force_n: [0.0, 2.0e6, 0.0], ..ExternalLoads::default() };
    let mut err = None;
    for _ in 0..5000 {
        let before = s.state().to_vec();
        match s.advance(1e-3, &loads) {
            Ok(()) => {}
            Err(e) => {
                assert_eq!(s.state(), &before[..]);
                err = Some(e);
                break;
            }
        }
    }
    match err {
        Some(StepError::FlangeTooDeep { penetration_m, .. }) => assert!(penetration_m > 0.01),
        other => panic!("expected FlangeTooDeep, got {:?}", other),
    }
}

#[test]
fn the_state_round_trips_through_serde() {
    let p = SectionParameters {
        initial_wheelset_lateral_offset_m: 0.002,
        track_irregularity_amplitude: 1.0,
        ..SectionParameters::default()
    };
    let mut a = Section::new(p).unwrap();
    let loads = ExternalLoads::default();
    run(&mut a, 0.1, 1e-3, &loads);
    let json = serde_json::to_string(&a).unwrap();
    let mut b = Section::from_json(&json).unwrap();
    // A state of the wrong length is refused, named (it would index past the model's
    // coordinates); large finite values are kept; a value that is not a number is refused (the
    // parser's error: JSON holds no NaN or infinity, so from_json's finiteness check is not
    // reachable from text).
    let mut value: serde_json::Value = serde_json::from_str(&json).unwrap();
    value["state"].as_array_mut().unwrap().pop();
    let short = Section::from_json(&value.to_string()).unwrap_err();
    assert!(short.contains("the state has") && short.contains("values"), "{short}");
    value["state"].as_array_mut().unwrap().push(serde_json::Value::from(1e308));
    value["time_s"] = serde_json::Value::from(f64::MAX);
    assert!(Section::from_json(&value.to_string()).is_ok());
    value["state"][3] = serde_json::Value::Null;
    assert!(Section::from_json(&value.to_string()).is_err());
    // serde_json parses floats to within an ulp unless its float_roundtrip feature is on.
    for (x, y) in a.state().iter().zip(b.state()) {
        assert!((x - y).abs() <= 1e-12 * x.abs().max(1e-3));
    }
    run(&mut a, 0.1, 1e-3, &loads);
    run(&mut b, 0.1, 1e-3, &loads);
    for (x, y) in a.state().iter().zip(b.state()) {
        assert!((x - y).abs() <= 1e-9 * x.abs().max(1e-3), "{} {}", x, y);
    }
}

#[test]
fn hertz_ellipse_and_kalker_coefficients_match_the_circular_limit_and_the_table() {
    use contact::*;
    // Equal curvatures (a 0.3 m sphere on a plane): circle of radius (3 N R / (4 E*))^(1/3).
    let h = HertzContact::new(0.3, 0.3, 210e9, 0.3);
    let (a, b) = h.semi_axes_m(100e3);
    let e_star: f64 = 210e9 / (2.0 * (1.0 - 0.09));
    let radius = (3.0 * 100e3 * 0.3 / (4.0 * e_star)).cbrt();
    assert!(relative(a, radius) < 1e-6 && relative(b, radius) < 1e-6, "{} {} {}", a, b, radius);
    assert!(relative(h.kalker[0], 4.300) < 1e-6);
    // Wheel 0.625 m on a 0.3 m crown: a > b.
    let h = HertzContact::new(0.625, 0.3, 210e9, 0.3);
    assert!(h.axis_ratio > 1.0);
    let k = kalker_coefficients(1.0, 0.5);
    assert!(relative(k[1], 5.020) < 1e-9);
}

#[test]
fn polach_is_kalker_at_small_creep_and_saturates_at_the_adhesion_limit() {
    let law = contact::Polach { mu0: 0.36, ka: 1.0, ks: 1.0, a: 1.0, b_s_per_m: 0.0 };
    let n = 100e3;
    let small = law.saturate([-10.0, 0.0], n, 0.0);
    assert!(relative(small[0], -10.0) < 1e-6);
    let large = law.saturate([-1e9, -1e9], n, 0.0);
    let mag = (large[0].powi(2) + large[1].powi(2)).sqrt();
    assert!(relative(mag, 0.36 * n) < 1e-3, "{}", mag);
}

#[test]
fn the_tabulated_irregularities_follow_the_spectral_sum_and_restore_identically() {
    let field = irregularity::IrregularityField::new(1.0, 7, 0.7465);
    let b = 0.7465;
    let (mut peak, mut peak_slope, mut error, mut error_slope) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let mut s = -70.0;
    while s < 200.0 {
        let table = field.at(s);
        let e = field.exact(s);
        let exact_vertical = [e[2] + b * e[4], e[2] - b * e[4]];
        let exact_slope = [e[3] + b * e[5], e[3] - b * e[5]];
        peak = peak.max(e[0].abs()).max(exact_vertical[0].abs());
        peak_slope = peak_slope.max(e[1].abs()).max(exact_slope[0].abs());
        error = error.max((table.lateral_m - e[0]).abs()).max((table.vertical_m[0] - exact_vertical[0]).abs());
        error_slope =
            error_slope.max((table.lateral_slope - e[1]).abs()).max((table.vertical_slope[1] - exact_slope[1]).abs());
        s += 0.0137;
    }
    assert!(peak > 1e-4 && error < 1e-6 * peak, "error {} m of {} m", error, peak);
    assert!(error_slope < 1e-4 * peak_slope, "slope error {} of {}", error_slope, peak_slope);
    // A fresh copy (as after a restored FMU state) builds the same table: identical numbers.
    let copy = field.clone();
    for &s in &[-63.99, 0.0, 63.999, 64.0, 130.5] {
        assert_eq!(copy.at(s), field.at(s));
    }
}

/// The probes read the rails the wheelsets run on: at the start each free wheelset sits on the
/// alignment under it (§4.2), so a probe placed under wheelset j reads that wheelset's lateral
/// position, and its heading is the alignment's slope there.
#[test]
fn track_probes_read_the_alignment_the_wheelsets_start_on() {
    let base = SectionParameters {
        initial_x_m: 123.4,
        track_irregularity_amplitude: 1.0,
        track_seed: 7,
        ..SectionParameters::default()
    };
    let first = 3; // wheelset bodies 3..7
    let probe = Section::new(base.clone()).unwrap();
    let m = probe.model();
    let offsets = [0, 1, 2, 3].map(|j| m.offset_x[first + j] - m.reference_offset_m[0]);
    let s = Section::new(SectionParameters { track_probe_offset_m: offsets, ..base }).unwrap();
    let r = s.report();
    for (j, (p, offset)) in r.track_probe.iter().zip(offsets).enumerate() {
        let at = s.model().irregularity.at(123.4 + offset);
        assert!(at.lateral_m.abs() > 1e-4, "the alignment under wheelset {j} is {} m: not a test", at.lateral_m);
        assert_eq!(p.x_m, 123.4 + offset);
        assert!((p.y_m - r.wheelset_lateral_m[j]).abs() < 1e-12, "probe {:?}, wheelset {}", p, r.wheelset_lateral_m[j]);
        assert!((p.heading_rad - at.lateral_slope.atan()).abs() < 1e-15);
    }
}

/// On an ideal circular curve a probe lies on the circle of the curve's radius, heading along its
/// tangent, wherever it is put.
#[test]
fn track_probes_lie_on_the_design_curve() {
    let (radius, start, transition) = (400.0, 20.0, 60.0);
    let p = SectionParameters {
        track_curve_radius_m: radius,
        track_cant_m: 0.1,
        track_transition_length_m: transition,
        track_curve_start_m: start,
        initial_x_m: start + transition + 50.0,
        track_probe_offset_m: [0.0, 30.0, -20.0, -49.0],
        ..SectionParameters::default()
    };
    let s = Section::new(p.clone()).unwrap();
    let probes = s.report().track_probe;
    // The circle's centre from probe 1: a radius to the left of its heading.
    let c =
        [probes[0].x_m - radius * probes[0].heading_rad.sin(), probes[0].y_m + radius * probes[0].heading_rad.cos()];
    for (k, probe) in probes.iter().enumerate() {
        let (dx, dy) = (probe.x_m - c[0], probe.y_m - c[1]);
        assert!(((dx * dx + dy * dy).sqrt() - radius).abs() < 1e-9, "probe {k}: {:?}", probe);
        // The tangent is perpendicular to the radius.
        assert!((dx * probe.heading_rad.cos() + dy * probe.heading_rad.sin()).abs() < 1e-9, "probe {k}");
        let s_k = p.initial_x_m + p.track_probe_offset_m[k];
        assert_eq!(probe.heading_rad, s.model().track.at(s_k).heading_rad);
    }
}
