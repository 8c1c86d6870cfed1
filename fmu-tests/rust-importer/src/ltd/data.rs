//! The LTD benchmark's data (data/ltd-benchmark/*.csv): vehicles, trains, track, driving
//! schedules, output connections and the digitised draft gear. See docs/ltd-benchmark.md.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Default data directory: the repository's copy of the benchmark.
pub fn default_data_dir() -> PathBuf {
    crate::repo_root().join("data/ltd-benchmark")
}

/// The rows of a CSV file without its `#` comment lines and its header, split at commas.
fn rows(dir: &Path, file: &str, columns: usize) -> Result<Vec<Vec<String>>, String> {
    let path = dir.join(file);
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut out = Vec::new();
    let mut header_seen = false;
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        if !header_seen {
            header_seen = true;
            continue;
        }
        let cells: Vec<String> = line.split(',').map(|c| c.trim().to_string()).collect();
        if cells.len() != columns {
            return Err(format!("{}:{}: {} columns, expected {columns}", path.display(), n + 1, cells.len()));
        }
        out.push(cells);
    }
    if out.is_empty() {
        return Err(format!("{}: no data rows", path.display()));
    }
    Ok(out)
}

fn num(cell: &str, file: &str) -> Result<f64, String> {
    cell.parse::<f64>().ok().filter(|x| x.is_finite()).ok_or_else(|| format!("{file}: `{cell}` is not a finite number"))
}

#[derive(Clone, Debug)]
pub struct VehicleType {
    pub name: String,
    pub mass_kg: f64,
    pub axle_load_t: f64,
    pub length_m: f64,
    pub te_max_n: f64,
    pub p_max_w: f64,
    pub db_max_n: f64,
    pub p_db_max_w: f64,
}

impl VehicleType {
    pub fn is_locomotive(&self) -> bool {
        self.te_max_n > 0.0
    }
}

/// One vehicle of a consist.
#[derive(Clone, Debug)]
pub struct Vehicle {
    pub kind: VehicleType,
    /// A distributed-power locomotive (applies the lead's notch after the radio delay).
    pub remote: bool,
}

/// One curve: entry transition, arc of constant radius, exit transition.
#[derive(Clone, Copy, Debug)]
pub struct TrackCurve {
    pub start_m: f64,
    pub entry_end_m: f64,
    pub arc_end_m: f64,
    pub end_m: f64,
    pub radius_m: f64,
}

#[derive(Clone, Debug)]
pub struct Track {
    /// Sorted by start; curvature ramps linearly over the transitions.
    pub curves: Vec<TrackCurve>,
    /// (location [m], gradient [%]) step profile, sorted; level before the first row.
    pub gradients: Vec<(f64, f64)>,
    /// (from [m], to [m], limit [km/h]): the speed board (a check only).
    pub speed_limits: Vec<(f64, f64, f64)>,
}

impl Track {
    /// Gradient [%] at location s (rising positive).
    pub fn gradient_pct(&self, s: f64) -> f64 {
        self.gradient_pct_near(s, &mut self.gradients.partition_point(|&(from, _)| from <= s))
    }

    /// `gradient_pct`, the row found by walking from `cursor` (the row count at or before the
    /// last location asked; updated): a vehicle moves a few cm per step, so the walk is a
    /// step or none where a search over every row takes some ten.
    #[inline]
    pub fn gradient_pct_near(&self, s: f64, cursor: &mut usize) -> f64 {
        let i = walk(&self.gradients, cursor, |&(from, _)| from <= s);
        if i == 0 {
            0.0
        } else {
            self.gradients[i - 1].1
        }
    }

    /// |curvature| [1/m] at location s.
    pub fn curvature_per_m(&self, s: f64) -> f64 {
        self.curvature_per_m_near(s, &mut self.curves.partition_point(|c| c.start_m <= s))
    }

    /// `curvature_per_m` with a cursor, as `gradient_pct_near`.
    #[inline]
    pub fn curvature_per_m_near(&self, s: f64, cursor: &mut usize) -> f64 {
        let i = walk(&self.curves, cursor, |c| c.start_m <= s);
        if i == 0 {
            return 0.0;
        }
        let c = &self.curves[i - 1];
        let k = 1.0 / c.radius_m.abs();
        if s < c.entry_end_m {
            k * (s - c.start_m) / (c.entry_end_m - c.start_m)
        } else if s <= c.arc_end_m {
            k
        } else if s < c.end_m {
            k * (c.end_m - s) / (c.end_m - c.arc_end_m)
        } else {
            0.0
        }
    }
}

/// `rows.partition_point(before)` (rows sorted so that `before` holds for a prefix), found by
/// walking from `cursor` to it; the cursor is left there.
#[inline]
fn walk<T>(rows: &[T], cursor: &mut usize, before: impl Fn(&T) -> bool) -> usize {
    let mut i = (*cursor).min(rows.len());
    while i < rows.len() && before(&rows[i]) {
        i += 1;
    }
    while i > 0 && !before(&rows[i - 1]) {
        i -= 1;
    }
    *cursor = i;
    i
}

/// The digitised gear of one vehicle end: loading and unloading force against travel.
#[derive(Clone, Debug)]
pub struct GearTable {
    pub travel_mm: Vec<f64>,
    pub loading_kn: Vec<f64>,
    pub unloading_kn: Vec<f64>,
}

#[derive(Clone, Debug)]
pub struct TrainSpec {
    pub number: u32,
    pub vehicles: Vec<Vehicle>,
    /// The lead locomotive's notch command: (from t [s], notch), sorted.
    pub notches: Vec<(f64, i32)>,
    /// Connection numbers (1-based, at the rear of vehicle n) with 10 ms force histories.
    pub output_connections: Vec<usize>,
    pub deflection_connection: usize,
}

impl TrainSpec {
    pub fn connections(&self) -> usize {
        self.vehicles.len() - 1
    }

    /// Whether connection n (1-based) is a slackless drawbar inside a permanently coupled
    /// wagon pair: the first two wagons after each locomotive block form a pair, then the
    /// next two, and so on.
    pub fn is_drawbar(&self, n: usize) -> bool {
        let (front, rear) = (&self.vehicles[n - 1], &self.vehicles[n]);
        if front.kind.is_locomotive() || rear.kind.is_locomotive() {
            return false;
        }
        // Position of the front vehicle within its run of wagons (0-based).
        let run_start = self.vehicles[..n].iter().rposition(|v| v.kind.is_locomotive()).map_or(0, |i| i + 1);
        (n - 1 - run_start).is_multiple_of(2)
    }
}

#[derive(Clone, Debug)]
pub struct Benchmark {
    pub trains: Vec<TrainSpec>,
    pub track: Track,
    pub gear: GearTable,
}

impl Benchmark {
    pub fn load(dir: &Path) -> Result<Benchmark, String> {
        let mut types = BTreeMap::new();
        for r in rows(dir, "vehicles.csv", 8)? {
            let n = |i: usize| num(&r[i], "vehicles.csv");
            let t = VehicleType {
                name: r[0].clone(),
                mass_kg: n(1)? * 1e3,
                axle_load_t: n(2)?,
                length_m: n(3)?,
                te_max_n: n(4)? * 1e3,
                p_max_w: n(5)? * 1e3,
                db_max_n: n(6)? * 1e3,
                p_db_max_w: n(7)? * 1e3,
            };
            if !(t.mass_kg > 0.0 && t.axle_load_t > 0.0 && t.length_m > 0.0) {
                return Err(format!("vehicles.csv: {}: mass, axle load and length must be > 0", t.name));
            }
            types.insert(t.name.clone(), t);
        }
        let mut consists: BTreeMap<u32, Vec<Vehicle>> = BTreeMap::new();
        for r in rows(dir, "trains.csv", 4)? {
            let train = r[0].parse::<u32>().map_err(|_| format!("trains.csv: bad train `{}`", r[0]))?;
            let count = r[1].parse::<usize>().map_err(|_| format!("trains.csv: bad count `{}`", r[1]))?;
            let kind = types.get(&r[2]).ok_or_else(|| format!("trains.csv: unknown vehicle type `{}`", r[2]))?;
            let remote = r[3] == "1";
            consists.entry(train).or_default().extend((0..count).map(|_| Vehicle { kind: kind.clone(), remote }));
        }
        let mut notches: BTreeMap<u32, Vec<(f64, i32)>> = BTreeMap::new();
        for r in rows(dir, "notches_unrolled.csv", 3)? {
            let train = r[0].parse::<u32>().map_err(|_| format!("notches_unrolled.csv: bad train `{}`", r[0]))?;
            let notch = r[2].parse::<i32>().ok().filter(|n| n.abs() <= 8);
            let notch = notch.ok_or_else(|| format!("notches_unrolled.csv: bad notch `{}`", r[2]))?;
            notches.entry(train).or_default().push((num(&r[1], "notches_unrolled.csv")?, notch));
        }
        let mut outputs = BTreeMap::new();
        for r in rows(dir, "outputs.csv", 3)? {
            let train = r[0].parse::<u32>().map_err(|_| format!("outputs.csv: bad train `{}`", r[0]))?;
            let parse = |s: &str| s.parse::<usize>().map_err(|_| format!("outputs.csv: bad connection `{s}`"));
            let list = r[2].split_whitespace().map(parse).collect::<Result<Vec<_>, _>>()?;
            outputs.insert(train, (parse(&r[1])?, list));
        }
        let mut trains = Vec::new();
        for (number, vehicles) in consists {
            let notches = notches.remove(&number).ok_or_else(|| format!("no driving schedule for train {number}"))?;
            if notches.windows(2).any(|w| w[1].0 < w[0].0) {
                return Err(format!("notches_unrolled.csv: train {number}: times not sorted"));
            }
            let (deflection_connection, output_connections) =
                outputs.remove(&number).ok_or_else(|| format!("outputs.csv: no row for train {number}"))?;
            let n_conn = vehicles.len() - 1;
            if let Some(c) = output_connections.iter().chain([&deflection_connection]).find(|&&c| c < 1 || c > n_conn) {
                return Err(format!("outputs.csv: train {number} has no connection {c} (1..{n_conn})"));
            }
            trains.push(TrainSpec { number, vehicles, notches, output_connections, deflection_connection });
        }

        let mut curves = Vec::new();
        for r in rows(dir, "curves.csv", 5)? {
            let n = |i: usize| num(&r[i], "curves.csv");
            let c = TrackCurve { start_m: n(0)?, entry_end_m: n(1)?, arc_end_m: n(2)?, end_m: n(3)?, radius_m: n(4)? };
            if !(c.start_m < c.entry_end_m
                && c.entry_end_m <= c.arc_end_m
                && c.arc_end_m < c.end_m
                && c.radius_m != 0.0)
            {
                return Err(format!("curves.csv: curve at {} m is not ordered or has radius 0", c.start_m));
            }
            curves.push(c);
        }
        curves.sort_by(|a, b| a.start_m.total_cmp(&b.start_m));
        if curves.windows(2).any(|w| w[1].start_m < w[0].end_m) {
            return Err("curves.csv: curves overlap".to_string());
        }
        let gradients = rows(dir, "gradients.csv", 2)?
            .iter()
            .map(|r| Ok((num(&r[0], "gradients.csv")?, num(&r[1], "gradients.csv")?)))
            .collect::<Result<Vec<_>, String>>()?;
        if gradients.windows(2).any(|w| w[1].0 <= w[0].0) {
            return Err("gradients.csv: locations not increasing".to_string());
        }
        let speed_limits = rows(dir, "speed_limits.csv", 3)?
            .iter()
            .map(|r| {
                Ok((num(&r[0], "speed_limits.csv")?, num(&r[1], "speed_limits.csv")?, num(&r[2], "speed_limits.csv")?))
            })
            .collect::<Result<Vec<_>, String>>()?;

        let mut gear = GearTable { travel_mm: vec![], loading_kn: vec![], unloading_kn: vec![] };
        for r in rows(dir, "draft_gear.csv", 3)? {
            gear.travel_mm.push(num(&r[0], "draft_gear.csv")?);
            gear.loading_kn.push(num(&r[1], "draft_gear.csv")?);
            gear.unloading_kn.push(num(&r[2], "draft_gear.csv")?);
        }
        Ok(Benchmark { trains, track: Track { curves, gradients, speed_limits }, gear })
    }

    pub fn train(&self, number: u32) -> Result<&TrainSpec, String> {
        self.trains.iter().find(|t| t.number == number).ok_or_else(|| {
            let known: Vec<u32> = self.trains.iter().map(|t| t.number).collect();
            format!("no train {number} in the data (trains {known:?})")
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bench() -> Benchmark {
        Benchmark::load(&default_data_dir()).expect("data/ltd-benchmark loads")
    }

    #[test]
    fn trains_have_the_printed_masses_lengths_and_drawbars() {
        let b = bench();
        // Printed: vehicles, mass [t], length [m].
        for (n, vehicles, mass_t, length_m) in [
            (1, 52, 6668.0, 795.90),
            (2, 104, 13336.0, 1591.80),
            (3, 243, 38985.0, 2713.05),
            (4, 243, 38985.0, 2713.05),
        ] {
            let t = b.train(n).unwrap();
            assert_eq!(t.vehicles.len(), vehicles, "train {n}");
            let m: f64 = t.vehicles.iter().map(|v| v.kind.mass_kg).sum::<f64>() / 1e3;
            let l: f64 = t.vehicles.iter().map(|v| v.kind.length_m).sum();
            assert!((m - mass_t).abs() < 1e-6, "train {n}: {m} t");
            assert!((l - length_m).abs() < 1e-6, "train {n}: {l} m");
        }
        // The drawbars the data README lists.
        let drawbars = |n: u32| {
            let t = b.train(n).unwrap();
            (1..=t.connections()).filter(|&c| t.is_drawbar(c)).collect::<Vec<_>>()
        };
        assert_eq!(drawbars(1), (3..=51).step_by(2).collect::<Vec<_>>());
        assert_eq!(drawbars(2), (3..=51).step_by(2).chain((55..=103).step_by(2)).collect::<Vec<_>>());
        assert_eq!(drawbars(3), (4..=242).step_by(2).collect::<Vec<_>>());
        assert_eq!(drawbars(4), (3..=121).step_by(2).chain((124..=242).step_by(2)).collect::<Vec<_>>());
        let remote = |n: u32| {
            let t = b.train(n).unwrap();
            (1..=t.vehicles.len()).filter(|&i| t.vehicles[i - 1].remote).collect::<Vec<_>>()
        };
        assert_eq!(remote(2), vec![53, 54]);
        assert_eq!(remote(4), vec![123]);
        assert!(remote(1).is_empty() && remote(3).is_empty());
    }

    #[test]
    fn track_gradient_and_curvature() {
        let b = bench();
        assert_eq!(b.track.gradient_pct(-1.0), 0.0);
        assert_eq!(b.track.gradient_pct(3000.0), -0.91476);
        assert_eq!(b.track.gradient_pct(60000.0), b.track.gradients.last().unwrap().1);
        // Curve 1: 4000-4050 entry, arc to 4350, exit to 4400, R = 1000 m.
        assert_eq!(b.track.curvature_per_m(3999.0), 0.0);
        assert!((b.track.curvature_per_m(4025.0) - 0.5e-3).abs() < 1e-15);
        assert_eq!(b.track.curvature_per_m(4200.0), 1e-3);
        assert!((b.track.curvature_per_m(4375.0) - 0.5e-3).abs() < 1e-15);
        assert_eq!(b.track.curvature_per_m(4400.0), 0.0);
        // A left-hand curve (negative radius) resists the same.
        assert_eq!(b.track.curvature_per_m(28200.0), 1.0 / 200.0);
    }

    /// The cursor walk finds what the search finds, forward (as vehicles move), backward and
    /// by jumps, at and around every row's location.
    #[test]
    fn track_lookups_with_a_cursor_equal_the_search() {
        let t = bench().track;
        let mut at: Vec<f64> = vec![-1.0, 0.0, 1e9];
        for c in &t.curves {
            at.extend([c.start_m, c.entry_end_m, c.arc_end_m, c.end_m]);
        }
        at.extend(t.gradients.iter().map(|g| g.0));
        let mut sweep: Vec<f64> =
            at.iter().flat_map(|&s| [s - 0.01, s, s + 0.01, f64::from_bits(s.to_bits() + 1)]).collect();
        sweep.sort_by(f64::total_cmp);
        let jumps: Vec<f64> = sweep.iter().step_by(7).rev().chain(sweep.iter().step_by(3)).copied().collect();
        for path in [&sweep, &jumps] {
            let (mut cg, mut cc) = (0, usize::MAX);
            for &s in path.iter().chain(path.iter().rev()) {
                assert_eq!(t.gradient_pct_near(s, &mut cg).to_bits(), t.gradient_pct(s).to_bits(), "{s}");
                assert_eq!(t.curvature_per_m_near(s, &mut cc).to_bits(), t.curvature_per_m(s).to_bits(), "{s}");
            }
        }
    }
}
