//! The benchmark's draft gear as a user system file (the preset format of
//! resources/presets/*.json), and the energy a connection of two such gears stores, computed
//! here from the same table, independently of the FMU (docs/model.md §2.2, §2.3).

use super::data::GearTable;
use super::Law;

/// Rise added where the digitised curves are flat [kN per point]: the preset format needs
/// strictly increasing tables (the gear-travel split inverts them).
const STRICT_RISE_KN: f64 = 1e-3;

/// The least-squares non-decreasing fit of `y` (pool adjacent violators).
fn isotonic(y: &[f64]) -> Vec<f64> {
    // Blocks of (mean, count).
    let mut blocks: Vec<(f64, usize)> = Vec::with_capacity(y.len());
    for &v in y {
        blocks.push((v, 1));
        while blocks.len() > 1 && blocks[blocks.len() - 2].0 > blocks[blocks.len() - 1].0 {
            let (m2, n2) = blocks.pop().expect("two blocks");
            let (m1, n1) = blocks.pop().expect("two blocks");
            blocks.push(((m1 * n1 as f64 + m2 * n2 as f64) / (n1 + n2) as f64, n1 + n2));
        }
    }
    blocks.iter().flat_map(|&(m, n)| std::iter::repeat_n(m, n)).collect()
}

fn strictly_increasing(y: &mut [f64]) {
    for i in 1..y.len() {
        y[i] = y[i].max(y[i - 1] + STRICT_RISE_KN);
    }
}

/// One gear's curves as the FMU gets them: both tables monotone, unloading <= loading.
#[derive(Clone, Debug)]
pub struct BenchmarkGear {
    pub travel_m: Vec<f64>,
    pub loading_n: Vec<f64>,
    pub unloading_n: Vec<f64>,
    /// Stiffness beyond full travel (the gear gone solid) [N/m], per gear.
    pub lockup_stiffness_n_per_m: f64,
    /// Shift velocity of the VelocityBand law [m/s] (unused by the Friction law).
    pub shift_velocity_mps: f64,
}

impl BenchmarkGear {
    pub fn new(table: &GearTable, lockup_stiffness_n_per_m: f64, shift_velocity_mps: f64) -> Result<Self, String> {
        if !(lockup_stiffness_n_per_m > 0.0 && lockup_stiffness_n_per_m.is_finite()) {
            return Err(format!("lock-up stiffness must be > 0, got {lockup_stiffness_n_per_m}"));
        }
        let mut loading = isotonic(&table.loading_kn);
        let mut unloading = isotonic(&table.unloading_kn);
        strictly_increasing(&mut loading);
        strictly_increasing(&mut unloading);
        for (u, l) in unloading.iter_mut().zip(&loading) {
            *u = u.min(*l);
        }
        if unloading.windows(2).any(|w| w[1] <= w[0]) {
            return Err("draft_gear.csv: unloading cannot be made strictly increasing below loading".to_string());
        }
        if table.travel_mm.first() != Some(&0.0) || table.travel_mm.windows(2).any(|w| w[1] <= w[0]) {
            return Err("draft_gear.csv: travel must start at 0 and increase".to_string());
        }
        Ok(BenchmarkGear {
            travel_m: table.travel_mm.iter().map(|s| s * 1e-3).collect(),
            loading_n: loading.iter().map(|f| f * 1e3).collect(),
            unloading_n: unloading.iter().map(|f| f * 1e3).collect(),
            lockup_stiffness_n_per_m,
            shift_velocity_mps,
        })
    }

    /// The user system file (JSON, the preset format): this gear, a free pin, no friction pair.
    pub fn system_file_json(&self) -> String {
        let list = |v: &[f64], scale: f64| v.iter().map(|x| format!("{}", x * scale)).collect::<Vec<_>>().join(", ");
        format!(
            "{{\n \"name\": \"LTD_benchmark_gear\",\n \"description\": \"Friction draft gear of the international LTD benchmark (Spiryagin, Wu & Cole 2017, Fig. 3, digitised; monotone fit), a free pin\",\n \"draftGear\": {{\n  \"travel_mm\": [{}],\n  \"loading_kN\": [{}],\n  \"unloading_kN\": [{}],\n  \"shiftVelocity_mps\": {},\n  \"rigidImpactStiffness_N_per_m\": {},\n  \"preloadRampStiffness_N_per_m\": 1e10\n }},\n \"angling\": {{\"type\": \"Free\"}},\n \"frictionPair\": null\n}}\n",
            list(&self.travel_m, 1e3),
            list(&self.loading_n, 1e-3),
            list(&self.unloading_n, 1e-3),
            self.shift_velocity_mps,
            self.lockup_stiffness_n_per_m,
        )
    }

    /// (force, integral from 0) of a table curve at travel s >= 0, extended beyond the last
    /// point with slope `k_beyond`.
    fn curve(&self, table: &[f64], k_beyond: f64, s: f64) -> (f64, f64) {
        let t = &self.travel_m;
        let mut area = 0.0;
        for i in 1..t.len() {
            if s <= t[i] {
                let f = table[i - 1] + (table[i] - table[i - 1]) * (s - t[i - 1]) / (t[i] - t[i - 1]);
                return (f, area + 0.5 * (table[i - 1] + f) * (s - t[i - 1]));
            }
            area += 0.5 * (table[i - 1] + table[i]) * (t[i] - t[i - 1]);
        }
        let (s_max, f_max) = (t[t.len() - 1], table[table.len() - 1]);
        let f = f_max + k_beyond * (s - s_max);
        (f, area + 0.5 * (f_max + f) * (s - s_max))
    }

    /// Loading force and its integral at one gear's travel s (the FMU's loading curve).
    fn loading(&self, s: f64) -> (f64, f64) {
        self.curve(&self.loading_n, self.lockup_stiffness_n_per_m, s)
    }

    /// Unloading force and its integral: beyond full travel the unloading table's last point
    /// equals the loading one, so the FMU's min(L + 2 k_r .., U) is the loading curve.
    fn unloading(&self, s: f64) -> (f64, f64) {
        let s_max = self.travel_m[self.travel_m.len() - 1];
        if s <= s_max {
            self.curve(&self.unloading_n, 2.0 * self.lockup_stiffness_n_per_m, s)
        } else {
            let (_, a_max) = self.curve(&self.unloading_n, 0.0, s_max);
            let (f, a) = self.loading(s);
            (f, a_max + a - self.loading(s_max).1)
        }
    }

    /// Energy stored in a connection of two of these gears in series at travel beyond the
    /// slack `travel_m` (both gears, each at travel_m / 2) carrying `force_n` (magnitude):
    /// Friction: the integral of the unloading curve plus the stick spring's
    /// (F - L_c)^2 / (2 k_s), 1/k_s = 2/k_t; VelocityBand: the integral of the mid-curve.
    pub fn stored_energy_j(&self, law: Law, travel_m: f64, force_n: f64, stick_stiffness_per_gear_n_per_m: f64) -> f64 {
        if travel_m <= 0.0 {
            return 0.0;
        }
        let s = travel_m / 2.0;
        let (l, l_area) = self.unloading(s);
        match law {
            Law::Friction => {
                let k_s = stick_stiffness_per_gear_n_per_m / 2.0;
                2.0 * l_area + (force_n - l).powi(2) / (2.0 * k_s)
            }
            Law::VelocityBand => {
                let (_, u_area) = self.loading(s);
                u_area + l_area
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn isotonic_fit_pools_violators_and_keeps_monotone_data() {
        assert_eq!(isotonic(&[1.0, 2.0, 3.0]), vec![1.0, 2.0, 3.0]);
        assert_eq!(isotonic(&[1.0, 3.0, 2.0, 4.0]), vec![1.0, 2.5, 2.5, 4.0]);
        // The least-squares fit keeps the mean of each pooled block.
        assert_eq!(isotonic(&[5.0, 1.0, 0.0]), vec![2.0, 2.0, 2.0]);
    }

    fn table() -> GearTable {
        // Loading 0 -> 100 kN over 10 mm, unloading 0 -> 20 kN (then both 100 kN at 11 mm).
        GearTable {
            travel_mm: vec![0.0, 10.0, 11.0],
            loading_kn: vec![0.0, 100.0, 200.0],
            unloading_kn: vec![0.0, 20.0, 200.0],
        }
    }

    #[test]
    fn stored_energy_of_two_gears_in_series() {
        let g = BenchmarkGear::new(&table(), 1e9, 0.1).unwrap();
        // Connection travel 10 mm: each gear at 5 mm, unloading 10 kN, integral 25 J per gear.
        let k_t = 1e8;
        let e = g.stored_energy_j(Law::Friction, 0.010, 10e3, k_t);
        assert!((e - 50.0).abs() < 1e-9, "{e}");
        // 30 kN: the stick spring holds (30 - 10) kN at k_s = k_t / 2.
        let e = g.stored_energy_j(Law::Friction, 0.010, 30e3, k_t);
        assert!((e - (50.0 + 20e3f64.powi(2) / (2.0 * 5e7))).abs() < 1e-9, "{e}");
        // VelocityBand: two gears times the integral of the mid-curve, (125 + 25) / 2 J each.
        let e = g.stored_energy_j(Law::VelocityBand, 0.010, 0.0, k_t);
        assert!((e - 150.0).abs() < 1e-9, "{e}");
        // Beyond full travel (11 mm per gear) both curves follow the loading line: 1 mm more
        // per gear at 1e9 N/m adds 200 kN x 1 mm + 1e9 x (1e-3)^2 / 2 = 700 J per gear.
        let full = g.stored_energy_j(Law::Friction, 0.022, 200e3, k_t);
        let beyond = g.stored_energy_j(Law::Friction, 0.024, 1.2e6, k_t);
        assert!((beyond - full - 1400.0).abs() < 1e-6, "{}", beyond - full);
    }

    #[test]
    fn system_file_tables_are_strictly_increasing_and_unloading_below_loading() {
        let mut t = table();
        t.unloading_kn = vec![0.0, 20.0, 20.0];
        t.loading_kn = vec![0.0, 100.0, 20.0];
        let g = BenchmarkGear::new(&t, 1e9, 0.1).unwrap();
        assert!(g.loading_n.windows(2).all(|w| w[1] > w[0]));
        assert!(g.unloading_n.windows(2).all(|w| w[1] > w[0]));
        assert!(g.unloading_n.iter().zip(&g.loading_n).all(|(u, l)| u <= l));
        assert!(g.system_file_json().contains("\"rigidImpactStiffness_N_per_m\": 1000000000"));
    }
}
