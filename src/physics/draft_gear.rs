//! Draft gear force law (docs/model.md §2.1): slack, preload ramp, table loading/unloading curves,
//! rigid impact and the rate-saturated hysteresis band; series combination of the two sides.

use super::curve::Curve;
use super::draft_gear_law::LawState;
use super::dual::{Dual, Scalar};

/// One draft gear as the parameter files describe it. Travel s is measured from the end of
/// the slack (s = 0 is the preload point of the table).
#[derive(Clone, Debug, PartialEq)]
pub struct DraftGear {
    /// Table travel s_i \[m\], strictly increasing from 0.
    pub travel_m: Vec<f64>,
    /// Loading curve u_i \[N\], strictly increasing.
    pub loading_n: Vec<f64>,
    /// Unloading curve l_i \[N\], strictly increasing, l_i <= u_i.
    pub unloading_n: Vec<f64>,
    /// Shift velocity e \[m/s\]: the band is fully used once the gear moves faster than e.
    pub shift_velocity_mps: f64,
    /// Rigid-impact stiffness k_r beyond max travel \[N/m\]; the unloading curve uses 2 k_r.
    pub rigid_impact_stiffness_n_per_m: f64,
    /// Preload ramp stiffness k_pre \[N/m\].
    pub preload_ramp_stiffness_n_per_m: f64,
    /// Stick stiffness k_t of the Friction law \[N/m\] (docs/model.md §2.2).
    pub gear_stick_stiffness_n_per_m: f64,
}

/// Default stick stiffness k_t of one gear \[N/m\] (an assumption: as stiff as the preload ramp).
pub const DEFAULT_GEAR_STICK_STIFFNESS_N_PER_M: f64 = 1e9;

impl DraftGear {
    pub fn max_travel_m(&self) -> f64 {
        *self.travel_m.last().expect("validated table")
    }

    /// U(s) = min(k_pre s, u*(s)), u* extended with k_r beyond max travel.
    pub fn loading_curve(&self) -> Curve {
        let table = Curve::new(self.travel_m.clone(), self.loading_n.clone(), self.rigid_impact_stiffness_n_per_m);
        Curve::line(self.preload_ramp_stiffness_n_per_m).min(&table)
    }

    /// L(s) = min(k_pre s, l*(s)), l* = min(u*, l_max + 2 k_r (s - s_max)) beyond max travel.
    pub fn unloading_curve(&self) -> Curve {
        let k_r = self.rigid_impact_stiffness_n_per_m;
        let table = Curve::new(self.travel_m.clone(), self.unloading_n.clone(), 2.0 * k_r);
        let loading_table = Curve::new(self.travel_m.clone(), self.loading_n.clone(), k_r);
        Curve::line(self.preload_ramp_stiffness_n_per_m).min(&table.min(&loading_table))
    }
}

/// The gear force and its by-products at one (x, v), on `f64` or on dual numbers (then each
/// field carries its derivative; see [`SeriesGear::tangent`] for dF/dx and dF/dv).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GearResponse<S = f64> {
    /// F \[N\], buff > 0.
    pub force_n: S,
    /// Power dissipated by the gears \[W\], >= 0.
    pub dissipated_power_w: S,
    /// Travel of each side's gear beyond the slack \[m\], signed like x (buff > 0).
    pub travel_m: [S; 2],
}

impl<S: Scalar> GearResponse<S> {
    /// No force (the slack).
    #[inline]
    pub fn zero() -> Self {
        GearResponse { force_n: S::zero(), dissipated_power_w: S::zero(), travel_m: [S::zero(); 2] }
    }

    /// Each field mapped (e.g. the value or the derivative of a dual response).
    #[inline]
    pub fn map<T>(&self, f: impl Fn(S) -> T) -> GearResponse<T> {
        GearResponse {
            force_n: f(self.force_n),
            dissipated_power_w: f(self.dissipated_power_w),
            travel_m: [f(self.travel_m[0]), f(self.travel_m[1])],
        }
    }
}

// Only for f64, so that `GearResponse::default()` needs no type annotation.
impl Default for GearResponse<f64> {
    #[inline]
    fn default() -> Self {
        GearResponse::zero()
    }
}

/// Both sides' gears in series behind the slack: the connection's longitudinal law.
#[derive(Clone, Debug, PartialEq)]
pub struct SeriesGear {
    /// Half the total free play g \[m\].
    half_gap_m: f64,
    /// Combined shift velocity e_a + e_b \[m/s\].
    shift_velocity_mps: f64,
    /// Combined loading and unloading curves against total travel beyond the slack.
    loading: Curve,
    unloading: Curve,
    /// Each side's own loading/unloading curve (None = Rigid), to split the travel (only
    /// side a's are read: side b has the rest).
    sides: [Option<(Curve, Curve)>; 2],
    /// Both sides the same gear: at equal force each takes half the travel, no inversion.
    equal_sides: bool,
}

#[inline]
pub fn sat<S: Scalar>(z: S) -> S {
    z.clamp(-1.0, 1.0)
}

impl SeriesGear {
    /// `gap_m` is the total free play; `rigid_stiffness` is used only when both sides are
    /// Rigid (a stiff bar behind the slack, no hysteresis).
    pub fn new(gap_m: f64, a: Option<&DraftGear>, b: Option<&DraftGear>, rigid_stiffness_n_per_m: f64) -> SeriesGear {
        let side = |g: Option<&DraftGear>| g.map(|g| (g.loading_curve(), g.unloading_curve()));
        let sides = [side(a), side(b)];
        let loading = Curve::series(sides[0].as_ref().map(|c| &c.0), sides[1].as_ref().map(|c| &c.0));
        let unloading = Curve::series(sides[0].as_ref().map(|c| &c.1), sides[1].as_ref().map(|c| &c.1));
        let bar = Curve::line(rigid_stiffness_n_per_m);
        let shift = a.map_or(0.0, |g| g.shift_velocity_mps) + b.map_or(0.0, |g| g.shift_velocity_mps);
        SeriesGear {
            half_gap_m: gap_m / 2.0,
            // Both Rigid: no band; any positive e keeps the formula finite.
            shift_velocity_mps: if shift > 0.0 { shift } else { 1.0 },
            loading: loading.unwrap_or_else(|| bar.clone()),
            unloading: unloading.unwrap_or(bar),
            equal_sides: sides[0].is_some() && sides[0] == sides[1],
            sides,
        }
    }

    /// Every curve of the combination representable (see [`Curve::is_representable`]).
    pub fn is_representable(&self) -> bool {
        let own = self.sides.iter().flatten().flat_map(|(l, u)| [l, u]);
        [&self.loading, &self.unloading].into_iter().chain(own).all(Curve::is_representable)
    }

    pub fn half_gap_m(&self) -> f64 {
        self.half_gap_m
    }

    pub fn loading(&self) -> &Curve {
        &self.loading
    }

    pub fn unloading(&self) -> &Curve {
        &self.unloading
    }

    /// Both sides have the same gear (then each takes half the travel at equal force).
    pub fn equal_sides(&self) -> bool {
        self.equal_sides
    }

    /// Side i's own (loading, unloading) curves; None: a Rigid side.
    pub fn side_curves(&self, side: usize) -> Option<&(Curve, Curve)> {
        self.sides[side].as_ref()
    }

    /// Total travel beyond the slack at which the combination reaches its last table point
    /// (the start of the rigid-impact zone for the softer side).
    pub fn max_travel_m(&self) -> f64 {
        self.loading.last_travel()
    }

    /// The force law at compression x and compression rate v (on `f64`, or on dual numbers
    /// for its derivative along a direction of (x, v)).
    #[inline]
    pub fn response<S: Scalar>(&self, x: S, v: S) -> GearResponse<S> {
        let g = self.half_gap_m;
        if x.re().abs() <= g {
            return GearResponse::zero();
        }
        let sigma = if x.re() > 0.0 { 1.0 } else { -1.0 };
        // Products with sigma and 0.5 are written with the constant on the right: the same
        // floating-point results as sigma * x etc.
        let s = x * sigma - g;
        let w = v * sigma;
        let e = self.shift_velocity_mps;
        let u = self.loading.eval(s);
        // L <= U holds exactly; min() removes the round-off where the two tails coincide.
        let l = self.unloading.eval(s).min(u);
        let band = sat(w / e);
        let half_width = (u - l) * 0.5;
        let force = ((u + l) * 0.5 + half_width * band) * sigma;
        let dissipated_power_w = half_width * band * w;
        // Side a's own travel at the current force, blended like the force (lambda: share of
        // the loading curve); side b takes the rest, so the two always sum to s.
        let travel_a = match &self.sides {
            _ if self.equal_sides => s * 0.5,
            [None, _] => S::zero(),
            [Some(_), None] => s,
            [Some((su, sl)), Some(_)] => {
                let lambda = (band + 1.0) * 0.5;
                lambda * su.inverse(u) + (S::from_f64(1.0) - lambda) * sl.inverse(l)
            }
        };
        GearResponse { force_n: force, dissipated_power_w, travel_m: [travel_a * sigma, (s - travel_a) * sigma] }
    }

    /// Whether either side has a gear (both Rigid: the bar, no follower to move).
    pub fn has_gears(&self) -> bool {
        self.sides.iter().any(Option::is_some)
    }

    /// The followers' shares of a travel beyond the slack (docs/model.md §4.3): how far each
    /// side's pivot moves, [a, b], summing to `travel` (signed like it) when a side has a gear,
    /// both zero when neither has. The split is the band centre's (w = 0): it depends on the
    /// travel only, so the pivots are a function of the body positions. Identical gears share
    /// equally. Also returns d(share_a)/d(travel), constant on each piece (the curves are
    /// piecewise linear).
    #[inline]
    pub fn follower_shares<S: Scalar>(&self, travel: S) -> ([S; 2], f64) {
        match &self.sides {
            [None, None] => ([S::zero(), S::zero()], 0.0),
            [Some(_), None] => ([travel, S::zero()], 1.0),
            [None, Some(_)] => ([S::zero(), travel], 0.0),
            // Identical gears: exactly half each (the curves' inverses would give it only to
            // the rounding).
            _ if self.equal_sides => {
                let a = travel * 0.5;
                ([a, travel - a], 0.5)
            }
            [Some((su, sl)), Some(_)] => {
                // One dual evaluation: the share's value (the f64 evaluation's, bit for bit)
                // and its slope, which carries a dual travel's derivative too.
                let share = self.share_a(su, sl, Dual::new(travel.re(), 1.0));
                let a = travel.along(share.re, share.eps);
                ([a, travel - a], share.eps)
            }
        }
    }

    /// Side a's band-centre share: the mean of its loading and unloading travel at the
    /// connection's loading and unloading force.
    #[inline]
    fn share_a<S: Scalar>(&self, su: &Curve, sl: &Curve, travel: S) -> S {
        let sigma = if travel.re() >= 0.0 { 1.0 } else { -1.0 };
        let s = travel * sigma;
        let u = self.loading.eval(s);
        let l = self.unloading.eval(s).min(u);
        (su.inverse(u) * 0.5 + sl.inverse(l) * 0.5) * sigma
    }

    /// The tangent (dF/dx, dF/dv) at (x, v): the local stiffness and damping of the gear
    /// (one-sided on a kink: the side the value's branch takes), by two dual evaluations.
    pub fn tangent(&self, x: f64, v: f64) -> (f64, f64) {
        let dx = self.response(Dual::new(x, 1.0), Dual::new(v, 0.0)).force_n.eps;
        let dv = self.response(Dual::new(x, 0.0), Dual::new(v, 1.0)).force_n.eps;
        (dx, dv)
    }
}

/// The VelocityBand draft-gear law (docs/model.md §2.1, the paper's): the series gear's mean
/// curve plus a rate-saturated hysteresis band. It has no state: the force is a function of
/// (x, v), and a step integrates its dissipated power over time (docs/model.md §6).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct VelocityBand;

impl VelocityBand {
    /// F at compression x and rate v: the series gear's band law.
    #[inline(always)]
    pub fn response<S: Scalar>(&self, series: &SeriesGear, x: S, v: S) -> GearResponse<S> {
        series.response(x, v)
    }
}

/// The VelocityBand law's committed state: none (no values).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct VelocityBandState;

impl LawState for VelocityBandState {
    const VALUE_NAMES: &'static [&'static str] = &[];

    fn to_values(&self) -> Vec<f64> {
        Vec::new()
    }

    fn from_values(_: &[f64]) -> Result<Self, String> {
        Ok(VelocityBandState)
    }

    #[inline]
    fn is_finite(&self) -> bool {
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::presets::Preset;

    fn gear(name: &str) -> DraftGear {
        Preset::builtin(name).unwrap().draft_gear.unwrap()
    }

    fn series(a: &str, b: Option<&str>) -> SeriesGear {
        let ga = gear(a);
        let gb = b.map(gear);
        SeriesGear::new(0.010, Some(&ga), gb.as_ref(), 1e8)
    }

    /// The formula of docs/model.md §2.1 for n identical gears, written out independently.
    fn spec_force(g: &DraftGear, n: f64, gap: f64, x: f64, v: f64) -> (f64, f64) {
        let half = gap / 2.0;
        if x.abs() <= half {
            return (0.0, 0.0);
        }
        let (s, w, sigma) = if x > half { ((x - half) / n, v / n, 1.0) } else { ((-x - half) / n, -v / n, -1.0) };
        let interp = |t: &[f64], y: &[f64], s: f64| {
            let k = t.iter().rposition(|&tk| tk <= s).unwrap().min(t.len() - 2);
            y[k] + (y[k + 1] - y[k]) * (s - t[k]) / (t[k + 1] - t[k])
        };
        let smax = g.max_travel_m();
        let kr = g.rigid_impact_stiffness_n_per_m;
        let umax = *g.loading_n.last().unwrap();
        let lmax = *g.unloading_n.last().unwrap();
        let (us, ls) = if s <= smax {
            (interp(&g.travel_m, &g.loading_n, s), interp(&g.travel_m, &g.unloading_n, s))
        } else {
            let us = umax + kr * (s - smax);
            (us, us.min(lmax + 2.0 * kr * (s - smax)))
        };
        let kp = g.preload_ramp_stiffness_n_per_m;
        let (u, l) = ((kp * s).min(us), (kp * s).min(ls));
        let band = sat(w / g.shift_velocity_mps);
        let f = sigma * ((u + l) / 2.0 + (u - l) / 2.0 * band);
        (f, n * (u - l) / 2.0 * band * w)
    }

    #[test]
    fn matches_the_spec_formula_for_one_and_two_identical_gears() {
        for name in ["DFC_E100", "QKX100_13A"] {
            let g = gear(name);
            for (n, sg) in [(1.0, series(name, None)), (2.0, series(name, Some(name)))] {
                for i in -400..=400 {
                    let x = i as f64 * 0.0006;
                    for v in [-0.3, -0.1, -0.05, 0.0, 0.02, 0.1, 0.25] {
                        let r = sg.response(x, v);
                        let (f, p) = spec_force(&g, n, 0.010, x, v);
                        assert!(
                            (r.force_n - f).abs() <= 1e-9 * f.abs().max(1.0),
                            "{name} n={n} x={x} v={v}: {} vs {f}",
                            r.force_n
                        );
                        assert!((r.dissipated_power_w - p).abs() <= 1e-9 * p.abs().max(1.0));
                    }
                }
            }
        }
    }

    #[test]
    fn continuity_across_every_edge() {
        // Fine sweeps in x at fixed v, and in v at fixed x; the largest step change is bounded
        // by the local slope times the step (plus the slope change across a kink).
        for sg in
            [series("DFC_E100", Some("DFC_E100")), series("QKX100_13A", None), series("DFC_E100", Some("QKX100_13A"))]
        {
            let g = sg.half_gap_m();
            let smax = sg.max_travel_m();
            let dx = 1e-7;
            for &x0 in &[g, g + 1e-4, g + smax, g + smax + 0.0175, -g, -g - 1e-4, -g - smax] {
                for &v in &[-0.2, -0.05, 0.0, 0.05, 0.2] {
                    let mut prev = sg.response(x0 - 2000.0 * dx, v).force_n;
                    for k in -1999..=2000 {
                        let x = x0 + k as f64 * dx;
                        let r = sg.response(x, v);
                        let bound = (sg.tangent(x - dx, v).0.abs() + sg.tangent(x, v).0.abs()) * dx * 1.01 + 1e-6;
                        assert!((r.force_n - prev).abs() <= bound, "jump at x={x} v={v}: {} vs {prev}", r.force_n);
                        prev = r.force_n;
                    }
                }
            }
            // w = 0 and w = +/- e: sweep v finely at fixed x.
            let dv = 1e-6;
            for &x in &[g + 0.01, g + 0.05, -g - 0.03] {
                let mut prev = sg.response(x, -0.3).force_n;
                let mut k = 1;
                while -0.3 + k as f64 * dv <= 0.3 {
                    let v = -0.3 + k as f64 * dv;
                    let r = sg.response(x, v);
                    let bound = sg.tangent(x, v).1.max(sg.tangent(x, v - dv).1) * dv * 1.01 + 1e-6;
                    assert!((r.force_n - prev).abs() <= bound, "jump in v at x={x} v={v}");
                    prev = r.force_n;
                    k += 1;
                }
            }
        }
    }

    #[test]
    fn passivity_at_random_points_and_over_random_cycles() {
        let mut rng = crate::physics::test_rng::Rng::new(7);
        for sg in
            [series("DFC_E100", Some("DFC_E100")), series("QKX100_13A", None), series("DFC_E100", Some("QKX100_13A"))]
        {
            for _ in 0..20_000 {
                let x = rng.uniform(-0.3, 0.3);
                let v = rng.uniform(-1.0, 1.0);
                assert!(sg.response(x, v).dissipated_power_w >= 0.0);
            }
            // Closed x-cycles: random waypoints, back to the start; work done on the gear
            // (integral of F dx) must be >= 0.
            for _ in 0..200 {
                let mut pts: Vec<f64> = (0..6).map(|_| rng.uniform(-0.25, 0.25)).collect();
                pts.push(pts[0]);
                let dt = 1e-4;
                let mut work = 0.0;
                for w in pts.windows(2) {
                    let speed = rng.uniform(0.01, 0.5);
                    let steps = ((w[1] - w[0]).abs() / (speed * dt)).ceil().max(1.0) as usize;
                    let v = (w[1] - w[0]) / (steps as f64 * dt);
                    for k in 0..steps {
                        let xm = w[0] + (k as f64 + 0.5) * v * dt;
                        work += sg.response(xm, v).force_n * v * dt;
                    }
                }
                assert!(work >= -1e-6 * 1e3, "energy created over a cycle: {work}");
            }
        }
    }

    #[test]
    fn absorptivity_of_a_full_travel_cycle() {
        // Prescribed (inertia-free) triangle cycle of one gear over its full travel, faster
        // than the shift velocity so the full band is used: loading on u, unloading on l.
        for (name, expected) in [("DFC_E100", 0.80), ("QKX100_13A", 0.70)] {
            let sg = series(name, None);
            let g = sg.half_gap_m();
            let xmax = g + sg.max_travel_m();
            let (speed, n) = (1.0, 200_000);
            let dx = xmax / n as f64;
            let (mut loading_work, mut dissipated) = (0.0, 0.0);
            for dir in [1.0, -1.0] {
                for k in 0..n {
                    let x = if dir > 0.0 { (k as f64 + 0.5) * dx } else { xmax - (k as f64 + 0.5) * dx };
                    let r = sg.response(x, dir * speed);
                    if dir > 0.0 {
                        loading_work += r.force_n * dx;
                    }
                    dissipated += r.dissipated_power_w * dx / speed;
                }
            }
            let ratio = dissipated / loading_work;
            assert!((ratio - expected).abs() <= 0.005 * expected, "{name}: {ratio}");
        }
    }

    #[test]
    fn travel_splits_between_the_sides_and_sums_to_the_total() {
        let sg = series("DFC_E100", Some("QKX100_13A"));
        let g = sg.half_gap_m();
        for i in 1..200 {
            let x = g + i as f64 * 0.001;
            for v in [-0.2, 0.0, 0.03, 0.2] {
                let r = sg.response(x, v);
                assert!((r.travel_m[0] + r.travel_m[1] - (x - g)).abs() < 1e-12);
                assert!(r.travel_m[0] >= 0.0 && r.travel_m[1] >= 0.0);
                let rd = sg.response(-x, -v);
                assert!((rd.force_n + r.force_n).abs() < 1e-6);
                assert!((rd.travel_m[0] + r.travel_m[0]).abs() < 1e-12);
            }
        }
        // Two equal gears share the travel equally, whatever the rate.
        let equal = series("DFC_E100", Some("DFC_E100"));
        let one = gear("DFC_E100");
        for v in [-1.0, -0.01, 0.0, 0.01, 1.0] {
            let r = equal.response(g + 0.1, v);
            assert!(r.travel_m.iter().all(|t| (t - 0.05).abs() < 1e-15), "{:?}", r.travel_m);
            let band = (one.loading_curve().eval(0.05), one.unloading_curve().eval(0.05));
            assert!(r.force_n <= band.0 * (1.0 + 1e-12) && r.force_n >= band.1 * (1.0 - 1e-12));
        }
        // Equal force on both sides: each side's travel sits on its own curve at F (v >> e).
        let r = sg.response(g + 0.1, 1.0);
        let ga = gear("DFC_E100");
        assert!((ga.loading_curve().eval(r.travel_m[0]) - r.force_n).abs() < 1e-6 * r.force_n);
        let gb = gear("QKX100_13A");
        assert!((gb.loading_curve().eval(r.travel_m[1]) - r.force_n).abs() < 1e-6 * r.force_n);
    }

    #[test]
    fn derivatives_match_finite_differences_away_from_kinks() {
        let sg = series("DFC_E100", Some("QKX100_13A"));
        for &(x, v) in &[(0.03, 0.05), (0.08, -0.02), (-0.06, 0.07), (0.12, 0.3)] {
            let (stiffness, damping) = sg.tangent(x, v);
            let h = 1e-8;
            let kx = (sg.response(x + h, v).force_n - sg.response(x - h, v).force_n) / (2.0 * h);
            let cv = (sg.response(x, v + h).force_n - sg.response(x, v - h).force_n) / (2.0 * h);
            assert!((kx - stiffness).abs() <= 1e-5 * kx.abs().max(1.0), "{kx} {stiffness}");
            assert!((cv - damping).abs() <= 1e-5 * cv.abs().max(1.0), "{cv} {damping}");
        }
    }
}
