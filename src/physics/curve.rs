//! Piecewise-linear force-travel curves on s >= 0, extended linearly beyond the last point.
//!
//! The draft-gear laws of docs/model.md §2.1 (tables, preload ramp, rigid impact) are all piecewise
//! linear, so they are built once as `Curve`s and evaluated by a binary search. Series
//! combination of two gears adds travel at equal force, which is again piecewise linear.

use super::dual::Scalar;
use std::sync::{Arc, Mutex, PoisonError, Weak};

/// A continuous, strictly increasing piecewise-linear function F(s) for s >= 0.
///
/// Immutable, and shared: curves built with the same bits share one `CurveData` (see
/// `Curve::shared`), so that a train of connections with the same gears reads one copy of
/// each table, which stays in cache, instead of one per connection (docs/benchmarks.md,
/// "cache lines per connection-step"). A clone is a reference.
#[derive(Clone, Debug)]
pub struct Curve(Arc<CurveData>);

impl std::ops::Deref for Curve {
    type Target = CurveData;

    fn deref(&self) -> &CurveData {
        &self.0
    }
}

impl PartialEq for Curve {
    fn eq(&self, other: &Curve) -> bool {
        Arc::ptr_eq(&self.0, &other.0) || *self.0 == *other.0
    }
}

/// What a curve holds.
#[derive(Debug, PartialEq)]
pub struct CurveData {
    /// Breakpoints s_k (strictly increasing, s_0 = 0).
    s: Vec<f64>,
    /// Values F_k at the breakpoints (strictly increasing).
    f: Vec<f64>,
    /// Slope beyond the last breakpoint (> 0).
    tail_slope: f64,
    /// Integral of F from 0 to each breakpoint (exact: trapezoids of a piecewise-linear F).
    area: Vec<f64>,
    /// For a curve with many breakpoints: where a search by s starts and ends.
    grid: Option<Box<Grid>>,
    /// The same over F, for `inverse` (F is strictly increasing too).
    inverse_grid: Option<Box<Grid>>,
}

impl CurveData {
    /// Bit for bit the same (== would merge -0 and +0; the grids follow from s and F).
    fn same_bits(&self, other: &CurveData) -> bool {
        let bits =
            |a: &[f64], b: &[f64]| a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
        self.tail_slope.to_bits() == other.tail_slope.to_bits()
            && bits(&self.s, &other.s)
            && bits(&self.f, &other.f)
            && bits(&self.area, &other.area)
    }
}

/// Curves with fewer breakpoints are searched without a grid (a binary search over up to 128
/// breakpoints costs about what finding the cell does).
const GRID_MIN_POINTS: usize = 128;

/// A uniform grid over the breakpoints' s (or F, for the inverse), about one breakpoint per
/// cell: a search by s looks only at the breakpoints in the cell of s. Cell j holds the
/// breakpoints with cell(s_k) = j, from `first[j]` to `first[j + 1]`, where cell(s) =
/// min(floor(s cells_per_unit), last cell) is non-decreasing in s (so are the product, with
/// cells_per_unit > 0, and the saturating truncation), so every breakpoint in an earlier cell
/// is below s and every one in a later cell above it: the search gives what a search over all
/// breakpoints gives.
#[derive(Clone, Debug, PartialEq)]
struct Grid {
    cells_per_unit: f64,
    /// first[j]: the number of breakpoints in the cells before j; first[cells] = n.
    first: Vec<u32>,
}

impl Grid {
    /// The grid over strictly increasing breakpoints `s` (None: too few, or a last breakpoint
    /// that is not positive).
    fn new(s: &[f64]) -> Option<Box<Grid>> {
        let n = s.len();
        if n < GRID_MIN_POINTS || u32::try_from(n).is_err() {
            return None;
        }
        let cells_per_unit = (n - 1) as f64 / s[n - 1];
        if !(cells_per_unit.is_finite() && cells_per_unit > 0.0) {
            return None;
        }
        let mut grid = Grid { cells_per_unit, first: Vec::with_capacity(n + 1) };
        // Cells 0 to n - 1 (s_last and beyond in the last).
        let mut k = 0;
        for j in 0..n {
            while k < n && grid.cell(s[k], n) < j {
                k += 1;
            }
            grid.first.push(k as u32);
        }
        grid.first.push(n as u32);
        Some(Box::new(grid))
    }

    /// The cell of s (any s: NaN and s < 0 give 0) among `cells`.
    #[inline]
    fn cell(&self, s: f64, cells: usize) -> usize {
        ((s * self.cells_per_unit) as usize).min(cells - 1)
    }

    /// The breakpoints to search for s: first[cell(s)]..first[cell(s) + 1].
    #[inline]
    fn range(&self, s: f64) -> (usize, usize) {
        let j = self.cell(s, self.first.len() - 1);
        (self.first[j] as usize, self.first[j + 1] as usize)
    }
}

/// The first index in 0..n where `pred` is false, for a predicate true then false (a lower
/// bound, as `slice::partition_point`, on indices: the probe needs both arrays). Written out so
/// that every toolchain probes the same indices.
#[inline]
fn first_index(n: usize, pred: impl Fn(usize) -> bool) -> usize {
    let (mut lo, mut hi) = (0, n);
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        if pred(mid) {
            lo = mid + 1;
        } else {
            hi = mid;
        }
    }
    lo
}

impl Curve {
    /// Builds a curve from breakpoints and a tail slope. The caller guarantees validity
    /// (parameter files are validated before they reach this point).
    pub fn new(s: Vec<f64>, f: Vec<f64>, tail_slope: f64) -> Self {
        debug_assert!(!s.is_empty() && s.len() == f.len() && s[0] == 0.0);
        debug_assert!(s.windows(2).all(|w| w[1] > w[0]));
        let mut area = Vec::with_capacity(s.len());
        area.push(0.0);
        for k in 1..s.len() {
            area.push(area[k - 1] + 0.5 * (f[k - 1] + f[k]) * (s[k] - s[k - 1]));
        }
        let (grid, inverse_grid) = (Grid::new(&s), Grid::new(&f));
        Curve::shared(CurveData { s, f, tail_slope, area, grid, inverse_grid })
    }

    /// The live curve with the same bits as `data` if there is one, else a new one. The
    /// table holds weak references: a curve no connection uses any more is freed.
    fn shared(data: CurveData) -> Curve {
        static LIVE: Mutex<Vec<Weak<CurveData>>> = Mutex::new(Vec::new());
        // The table is only ever pushed to and pruned: a panic elsewhere leaves it usable.
        let mut live = LIVE.lock().unwrap_or_else(PoisonError::into_inner);
        live.retain(|weak| weak.strong_count() > 0);
        if let Some(found) = live.iter().filter_map(Weak::upgrade).find(|c| c.same_bits(&data)) {
            return Curve(found);
        }
        let curve = Arc::new(data);
        live.push(Arc::downgrade(&curve));
        Curve(curve)
    }

    /// The straight line F = k s through the origin.
    pub fn line(slope: f64) -> Self {
        Curve::new(vec![0.0], vec![0.0], slope)
    }

    pub fn breakpoints(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.s.iter().copied().zip(self.f.iter().copied())
    }

    /// Every breakpoint finite and the tail slope finite and positive: false when extreme
    /// parameters (a stiffness near zero, whose reciprocal overflows) leave floating point.
    pub fn is_representable(&self) -> bool {
        self.s.iter().chain(&self.f).chain(&self.area).all(|v| v.is_finite())
            && self.tail_slope.is_finite()
            && self.tail_slope > 0.0
    }

    pub fn last_travel(&self) -> f64 {
        *self.s.last().expect("curve has a point")
    }

    pub fn tail_slope(&self) -> f64 {
        self.tail_slope
    }

    /// The index of the first breakpoint beyond s (s_k > s): s lies on the segment [k-1, k],
    /// or on the tail if k = n.
    #[inline]
    fn segment_end(&self, s: f64) -> usize {
        match &self.grid {
            Some(grid) => self.segment_end_on(grid, s),
            None => self.s.partition_point(|&sk| sk <= s),
        }
    }

    #[inline]
    fn segment_end_on(&self, grid: &Grid, s: f64) -> usize {
        let (from, to) = grid.range(s);
        from + self.s[from..to].partition_point(|&sk| sk <= s)
    }

    /// F on the segment [k-1, k]: f0 + (f1 - f0) (s - s0) / (s1 - s0), operands commuted.
    #[inline]
    fn on_segment<S: Scalar>(&self, k: usize, s: S) -> S {
        let (s0, s1, f0, f1) = (self.s[k - 1], self.s[k], self.f[k - 1], self.f[k]);
        (s - s0) * (f1 - f0) / (s1 - s0) + f0
    }

    /// F on the tail: f_last + k (s - s_last), operands commuted.
    #[inline]
    fn on_tail<S: Scalar>(&self, s: S) -> S {
        let n = self.s.len();
        (s - self.s[n - 1]) * self.tail_slope + self.f[n - 1]
    }

    /// F on the segment [k-1, k], or on the tail for k = n.
    #[inline]
    fn segment_value(&self, k: usize, s: f64) -> f64 {
        if k == self.s.len() {
            self.on_tail(s)
        } else {
            self.on_segment(k, s)
        }
    }

    /// F(s) for s >= 0 (s < 0 is clamped to 0). Generic over the scalar: the segment is found
    /// from the value, and F = f0 + slope (s - s0) is then exact for a dual number too (its
    /// derivative is the segment's slope, the right-hand one on a breakpoint).
    #[inline]
    pub fn eval<S: Scalar>(&self, s: S) -> S {
        // NaN in, NaN out (the geometry check then refuses it): never an index out of range.
        if s.re().is_nan() {
            return s;
        }
        let s = s.max(S::zero());
        if s.re() >= self.last_travel() {
            return self.on_tail(s);
        }
        match &self.grid {
            None => self.on_segment(self.s.partition_point(|&sk| sk <= s.re()), s),
            // A call in tail position: the search without a grid keeps a lean frame.
            Some(grid) => self.on_grid_segment(grid, s),
        }
    }

    #[inline(never)]
    fn on_grid_segment<S: Scalar>(&self, grid: &Grid, s: S) -> S {
        self.on_segment(self.segment_end_on(grid, s.re()), s)
    }

    /// Local slope dF/ds at s (right-hand slope on a breakpoint).
    #[inline]
    pub fn slope(&self, s: f64) -> f64 {
        self.value_and_slope(s).1
    }

    /// (F(s), dF/ds at s) as `eval` and `slope` give them, from one search.
    #[inline]
    pub fn value_and_slope(&self, s: f64) -> (f64, f64) {
        if s.is_nan() {
            return (s, s);
        }
        let s = s.max(0.0);
        let k = if s >= self.last_travel() { self.s.len() } else { self.segment_end(s) };
        (self.segment_value(k, s), self.segment_slope(k))
    }

    /// The slope of the segment [k-1, k], or the tail's for k = n.
    #[inline]
    fn segment_slope(&self, k: usize) -> f64 {
        if k == self.s.len() {
            return self.tail_slope;
        }
        (self.f[k] - self.f[k - 1]) / (self.s[k] - self.s[k - 1])
    }

    /// The inverse s(F) for F >= 0 (F below F(0) maps to 0). Generic like `eval`.
    #[inline]
    pub fn inverse<S: Scalar>(&self, force: S) -> S {
        let n = self.f.len();
        let fv = force.re();
        if fv.is_nan() {
            return force;
        }
        if fv <= self.f[0] {
            return S::zero();
        }
        if fv >= self.f[n - 1] {
            // s_last + (F - f_last) / k, operands commuted.
            return (force - self.f[n - 1]) / self.tail_slope + self.s[n - 1];
        }
        let k = match &self.inverse_grid {
            Some(grid) => {
                let (from, to) = grid.range(fv);
                from + self.f[from..to].partition_point(|&fk| fk <= fv)
            }
            None => self.f.partition_point(|&fk| fk <= fv),
        };
        let (s0, s1, f0, f1) = (self.s[k - 1], self.s[k], self.f[k - 1], self.f[k]);
        // s0 + (s1 - s0) (F - f0) / (f1 - f0), operands commuted.
        (force - f0) * (s1 - s0) / (f1 - f0) + s0
    }

    /// (F(s), the integral of F from 0 to s) as `eval` and `integral` give them, from one
    /// search: both read the segment `segment_end` finds (`eval`'s search finds the same).
    #[inline]
    pub fn value_and_integral(&self, s: f64) -> (f64, f64) {
        if s.is_nan() {
            return (s, s);
        }
        let s = s.max(0.0);
        let end = self.segment_end(s);
        let k = end - 1;
        let value = self.segment_value(end, s);
        (value, self.area[k] + 0.5 * (self.f[k] + value) * (s - self.s[k]))
    }

    /// The integral of F from 0 to s (s < 0 is clamped to 0), exact for the piecewise-linear F.
    pub fn integral(&self, s: f64) -> f64 {
        if s.is_nan() {
            return s;
        }
        let s = s.max(0.0);
        let end = self.segment_end(s);
        let k = end - 1;
        // F(s) as `eval` gives it, on the segment just found.
        self.area[k] + 0.5 * (self.f[k] + self.segment_value(end, s)) * (s - self.s[k])
    }

    /// A root in [lo, hi] of h(s) = c + k s - F(s), for a line of slope k no flatter than the
    /// curve there (h is then non-decreasing): lo if h(lo) >= 0, hi if h(hi) <= 0. Where h is
    /// zero over an interval (the line runs along the curve) any point of it is returned.
    pub fn meet_line(&self, c: f64, k: f64, lo: f64, hi: f64) -> f64 {
        let h = |s: f64| c + k * s - self.eval(s);
        if h(lo) >= 0.0 {
            return lo;
        }
        if h(hi) <= 0.0 {
            return hi;
        }
        // First breakpoint beyond lo where h >= 0 (or hi): the root lies in the segment before
        // it. At a breakpoint F(s_k) = F_k exactly (what `eval` gives there, without its search).
        let idx = first_index(self.s.len(), |i| {
            let sk = self.s[i];
            sk <= lo || (sk < hi && c + k * sk - self.f[i] < 0.0)
        });
        let p = if idx > 0 { self.s[idx - 1].max(lo) } else { lo };
        let q = self.s.get(idx).map_or(hi, |&sk| sk.min(hi));
        // s_{idx-1} <= p < s_idx (or p on the tail, idx = n): F(p) and the slope there are those
        // of the segment ending at idx, found without a search (as `value_and_slope` clamps p).
        let (at_p, slope) = if idx > 0 {
            (self.segment_value(idx, p.max(0.0)), self.segment_slope(idx))
        } else {
            self.value_and_slope(p)
        };
        let relative_slope = k - slope;
        if relative_slope <= 0.0 {
            return p;
        }
        (p - (c + k * p - at_p) / relative_slope).clamp(p, q)
    }

    /// Pointwise minimum of two curves, exact: crossings inside segments become breakpoints.
    pub fn min(&self, other: &Curve) -> Curve {
        let mut grid: Vec<f64> = self.s.iter().chain(other.s.iter()).copied().collect();
        grid.sort_by(|p, q| p.partial_cmp(q).expect("finite breakpoints"));
        grid.dedup();
        let diff = |s: f64| self.eval(s) - other.eval(s);
        let mut s_out = Vec::with_capacity(grid.len() + 2);
        let mut push = |s: f64| {
            if s_out.last().map_or(true, |&last: &f64| s > last) {
                s_out.push(s);
            }
        };
        for w in grid.windows(2) {
            push(w[0]);
            let (d0, d1) = (diff(w[0]), diff(w[1]));
            if d0 * d1 < 0.0 {
                push(w[0] + (w[1] - w[0]) * d0 / (d0 - d1));
            }
        }
        let last = *grid.last().expect("non-empty grid");
        push(last);
        // A crossing of the two tails beyond the last breakpoint.
        let d_last = diff(last);
        let dslope = self.tail_slope - other.tail_slope;
        if d_last * dslope < 0.0 {
            push(last - d_last / dslope);
        }
        let f_out = s_out.iter().map(|&s| self.eval(s).min(other.eval(s))).collect();
        let end = *s_out.last().expect("non-empty");
        let tail = if self.eval(end + 1.0) <= other.eval(end + 1.0) { self.tail_slope } else { other.tail_slope };
        Curve::new(s_out, f_out, tail).without_collinear_points()
    }

    /// Series combination: travel adds at equal force. `None` stands for a rigid side,
    /// which adds no travel.
    pub fn series(a: Option<&Curve>, b: Option<&Curve>) -> Option<Curve> {
        match (a, b) {
            (None, None) => None,
            (Some(c), None) | (None, Some(c)) => Some(c.clone()),
            (Some(a), Some(b)) => {
                let mut forces: Vec<f64> = a.f.iter().chain(b.f.iter()).copied().collect();
                forces.sort_by(|p, q| p.partial_cmp(q).expect("finite forces"));
                forces.dedup();
                // Two forces a rounding apart can give the same travel (a very stiff segment,
                // e.g. a large preload-ramp override): keep one point per travel, so that the
                // curve stays strictly increasing (found by fuzz/serialized_state).
                let (mut s, mut f) = (Vec::with_capacity(forces.len()), Vec::with_capacity(forces.len()));
                for force in forces {
                    let travel = a.inverse(force) + b.inverse(force);
                    if s.last().map_or(true, |&last| travel > last) {
                        s.push(travel);
                        f.push(force);
                    }
                }
                let tail = 1.0 / (1.0 / a.tail_slope + 1.0 / b.tail_slope);
                Some(Curve::new(s, f, tail))
            }
        }
    }

    /// Drops interior points that lie on the line through their neighbours, so that
    /// evaluation searches as few points as possible.
    fn without_collinear_points(self) -> Curve {
        let n = self.s.len();
        if n < 3 {
            return self;
        }
        let mut s = vec![self.s[0]];
        let mut f = vec![self.f[0]];
        for k in 1..n {
            let slope_in = (self.f[k] - f[f.len() - 1]) / (self.s[k] - s[s.len() - 1]);
            let slope_out =
                if k + 1 < n { (self.f[k + 1] - self.f[k]) / (self.s[k + 1] - self.s[k]) } else { self.tail_slope };
            if (slope_in - slope_out).abs() > 1e-12 * slope_in.abs().max(slope_out.abs()) {
                s.push(self.s[k]);
                f.push(self.f[k]);
            }
        }
        Curve::new(s, f, self.tail_slope)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Curves of the same bits share one copy (numbers no other test uses, so that no other
    /// curve holds it); -0 and +0 are not the same bits; the copy is freed with its last curve.
    #[test]
    fn curves_with_the_same_bits_share_one_copy() {
        let build = |f0: f64| Curve::new(vec![0.0, 0.125, 2.375], vec![f0, 3.0625, 4.8125], 7.4375);
        let (a, b, c) = (build(0.0), build(0.0), build(-0.0));
        assert!(Arc::ptr_eq(&a.0, &b.0));
        assert!(!Arc::ptr_eq(&a.0, &c.0), "-0 is kept apart");
        assert_eq!(a, c, "equal as values");
        assert_eq!(a.eval(1.0).to_bits(), c.eval(1.0).to_bits());
        let copy = Arc::downgrade(&a.0);
        drop((a, b));
        assert!(copy.upgrade().is_none(), "freed with the last curve holding it");
        assert!(!Arc::ptr_eq(&c.0, &build(0.0).0), "rebuilt after it was freed");
    }

    fn sample() -> Curve {
        Curve::new(vec![0.0, 1.0, 3.0], vec![10.0, 20.0, 60.0], 5.0)
    }

    #[test]
    fn eval_interpolates_and_extends() {
        let c = sample();
        assert_eq!(c.eval(0.0), 10.0);
        assert_eq!(c.eval(0.5), 15.0);
        assert_eq!(c.eval(2.0), 40.0);
        assert_eq!(c.eval(4.0), 65.0);
        assert_eq!(c.slope(2.0), 20.0);
        assert_eq!(c.slope(10.0), 5.0);
    }

    /// A NaN (from an overflowing extrapolation, say) comes back out instead of panicking on an
    /// index: the connection's geometry check turns it into an error (found by fuzzing).
    #[test]
    fn nan_comes_back_out_of_every_lookup() {
        let c = sample();
        assert!(c.eval(f64::NAN).is_nan());
        assert!(c.inverse(f64::NAN).is_nan());
        assert!(c.slope(f64::NAN).is_nan());
        assert!(c.integral(f64::NAN).is_nan());
        assert!(c.eval(crate::physics::dual::Dual::new(f64::NAN, 1.0)).re.is_nan());
        assert_eq!(c.inverse(f64::INFINITY), f64::INFINITY);
    }

    #[test]
    fn inverse_undoes_eval() {
        let c = sample();
        for k in 0..100 {
            let s = k as f64 * 0.05;
            assert!((c.inverse(c.eval(s)) - s).abs() < 1e-12);
        }
    }

    #[test]
    fn min_with_preload_ramp_inserts_the_crossing() {
        let ramp = Curve::line(1000.0);
        let m = ramp.min(&sample());
        // ramp meets 10 + 10 s at s = 10/990
        let sp = 10.0 / 990.0;
        assert!((m.eval(sp) - 1000.0 * sp).abs() < 1e-9);
        assert!((m.eval(sp / 2.0) - 500.0 * sp).abs() < 1e-9);
        assert!((m.eval(2.0) - 40.0).abs() < 1e-12);
        assert_eq!(m.eval(0.0), 0.0);
    }

    #[test]
    fn integral_sums_trapezoids_and_the_tail() {
        let c = sample();
        // 0..1: (10 + 20) / 2; 1..3: (20 + 60) / 2 * 2; 3..4: (60 + 65) / 2.
        assert!((c.integral(1.0) - 15.0).abs() < 1e-12);
        assert!((c.integral(4.0) - (15.0 + 80.0 + 62.5)).abs() < 1e-12);
        assert!((c.integral(0.5) - 0.5 * (10.0 + 15.0) * 0.5).abs() < 1e-12);
        assert_eq!(c.integral(-1.0), 0.0);
    }

    #[test]
    fn meet_line_finds_the_crossing_in_each_segment() {
        let c = sample();
        // 5 + 30 s = 10 + 10 s at s = 0.25; -40 + 30 s = 20 + 20 (s - 1) at s = 4 (tail:
        // 60 + 5 (s - 3) gives 25 s = 85, s = 3.4).
        assert!((c.meet_line(5.0, 30.0, 0.0, 10.0) - 0.25).abs() < 1e-12);
        assert!((c.meet_line(-40.0, 30.0, 0.0, 10.0) - 3.4).abs() < 1e-12);
        assert_eq!(c.meet_line(-40.0, 30.0, 0.0, 2.0), 2.0);
        assert_eq!(c.meet_line(20.0, 30.0, 0.0, 2.0), 0.0);
    }

    /// Curves with many breakpoints (searched through the grid): uniform as the LTD tables,
    /// uneven, and a minimum with a preload ramp (crossings near 0).
    fn many_points() -> Vec<Curve> {
        use crate::physics::test_rng::Rng;
        let mut rng = Rng::new(3);
        let uniform: Vec<f64> = (0..164).map(|k| k as f64 * 5e-4).collect();
        let mut uneven = vec![0.0];
        for _ in 0..300 {
            let gap = if rng.uniform(0.0, 1.0) < 0.2 { rng.uniform(1e-9, 1e-6) } else { rng.uniform(1e-4, 3e-3) };
            uneven.push(uneven[uneven.len() - 1] + gap);
        }
        let forces = |s: &[f64]| -> Vec<f64> { s.iter().map(|&x| 2e4 + 3e6 * x + 8e8 * x * x).collect() };
        let a = Curve::new(uniform.clone(), forces(&uniform), 1e9);
        let b = Curve::new(uneven.clone(), forces(&uneven), 1e9);
        let ramp = Curve::line(1e10).min(&a);
        assert!([&a, &b, &ramp].iter().all(|c| c.grid.is_some()));
        vec![a, b, ramp]
    }

    /// The grid finds the segment a search over all breakpoints finds, for any s (breakpoints,
    /// their neighbours, beyond the ends, NaN), so F and the slope are the same bit for bit.
    #[test]
    fn the_grid_finds_the_segment_a_search_over_all_breakpoints_finds() {
        use crate::physics::test_rng::Rng;
        let mut rng = Rng::new(8);
        for c in many_points() {
            let full = |s: f64| c.s.partition_point(|&sk| sk <= s);
            let mut probes = vec![-1.0, -0.0, 0.0, f64::NAN, f64::INFINITY, 1e300, f64::MIN_POSITIVE];
            for &sk in &c.s {
                // s_k, the floating-point numbers either side of it (s_k >= 0) and a little above.
                let down = if sk > 0.0 { f64::from_bits(sk.to_bits() - 1) } else { -f64::MIN_POSITIVE };
                probes.extend([sk, f64::from_bits(sk.to_bits() + 1), down, sk * (1.0 + 1e-12)]);
            }
            let last = c.last_travel();
            probes.extend((0..2000).map(|_| rng.uniform(-0.01, 1.2) * last));
            // F and the slope by a search over all breakpoints, as first written.
            let plain = |s: f64| -> (f64, f64) {
                if s.is_nan() {
                    return (s, s);
                }
                let s = s.max(0.0);
                let (s_last, f_last) = (c.last_travel(), c.f[c.f.len() - 1]);
                if s >= s_last {
                    return ((s - s_last) * c.tail_slope + f_last, c.tail_slope);
                }
                let k = full(s);
                let (s0, s1, f0, f1) = (c.s[k - 1], c.s[k], c.f[k - 1], c.f[k]);
                ((s - s0) * (f1 - f0) / (s1 - s0) + f0, (f1 - f0) / (s1 - s0))
            };
            let bits = |(v, d): (f64, f64)| (v.to_bits(), d.to_bits());
            for s in probes {
                assert_eq!(c.segment_end(s), full(s), "s = {s}");
                assert_eq!(bits((c.eval(s), c.slope(s))), bits(plain(s)), "s = {s}");
                assert_eq!(bits(c.value_and_slope(s)), bits(plain(s)), "s = {s}");
            }
            // The inverse through its grid over F, against its search over all breakpoints.
            assert!(c.inverse_grid.is_some());
            let plain_inverse = |force: f64| -> f64 {
                let n = c.f.len();
                if force.is_nan() || force <= c.f[0] {
                    return if force.is_nan() { force } else { 0.0 };
                }
                if force >= c.f[n - 1] {
                    return (force - c.f[n - 1]) / c.tail_slope + c.s[n - 1];
                }
                let k = c.f.partition_point(|&fk| fk <= force);
                let (s0, s1, f0, f1) = (c.s[k - 1], c.s[k], c.f[k - 1], c.f[k]);
                (force - f0) * (s1 - s0) / (f1 - f0) + s0
            };
            let mut forces = vec![-1.0, 0.0, f64::NAN, f64::INFINITY, 1e300];
            for &fk in &c.f {
                // F_k and the floating-point numbers either side of it (F_k >= 0).
                let down = if fk > 0.0 { f64::from_bits(fk.to_bits() - 1) } else { -f64::MIN_POSITIVE };
                forces.extend([fk, f64::from_bits(fk.to_bits() + 1), down]);
            }
            let f_last = c.f[c.f.len() - 1];
            forces.extend((0..2000).map(|_| rng.uniform(-0.01, 1.2) * f_last));
            for force in forces {
                assert_eq!(c.inverse(force).to_bits(), plain_inverse(force).to_bits(), "F = {force}");
            }
        }
    }

    /// `meet_line` and `integral` as they were written first, evaluating the curve with `eval`
    /// at every breakpoint probed and at s: bit for bit the same results.
    #[test]
    fn meet_line_and_integral_equal_their_plain_forms() {
        use crate::physics::test_rng::Rng;
        fn meet_line(c: &Curve, off: f64, k: f64, lo: f64, hi: f64) -> f64 {
            let h = |s: f64| off + k * s - c.eval(s);
            if h(lo) >= 0.0 {
                return lo;
            }
            if h(hi) <= 0.0 {
                return hi;
            }
            let s: Vec<f64> = c.breakpoints().map(|p| p.0).collect();
            let idx = s.partition_point(|&sk| sk <= lo || (sk < hi && h(sk) < 0.0));
            let p = if idx > 0 { s[idx - 1].max(lo) } else { lo };
            let q = s.get(idx).map_or(hi, |&sk| sk.min(hi));
            let relative_slope = k - c.slope(p);
            if relative_slope <= 0.0 {
                return p;
            }
            (p - h(p) / relative_slope).clamp(p, q)
        }
        fn integral(c: &Curve, s: f64) -> f64 {
            if s.is_nan() {
                return s;
            }
            let s = s.max(0.0);
            let k = c.s.partition_point(|&sk| sk <= s) - 1;
            c.area[k] + 0.5 * (c.f[k] + c.eval(s)) * (s - c.s[k])
        }
        let mut rng = Rng::new(21);
        let mut curves = many_points();
        curves.push(sample());
        for c in &curves {
            let last = c.last_travel();
            for _ in 0..3000 {
                // A stick line through a point near the curve, steeper than the curve.
                let x = rng.uniform(0.0, 1.1) * last;
                let f = c.eval(x) * rng.uniform(0.5, 1.5);
                let k = 2e10 * rng.uniform(0.9, 1.1);
                // Below x, above it, and above it onto the tail.
                let (lo, hi) = match (rng.uniform(0.0, 3.0)) as u32 {
                    0 => (0.0, x),
                    1 => (x, last),
                    _ => (x, 1.2 * last),
                };
                let got = c.meet_line(f - k * x, k, lo, hi);
                assert_eq!(got.to_bits(), meet_line(c, f - k * x, k, lo, hi).to_bits(), "x = {x}, f = {f}");
                assert_eq!(c.integral(x).to_bits(), integral(c, x).to_bits(), "x = {x}");
            }
            for &sk in &c.s {
                assert_eq!(c.integral(sk).to_bits(), integral(c, sk).to_bits());
            }
        }
    }

    /// `value_and_integral` is `eval` and `integral` bit for bit: at, between and around every
    /// breakpoint, beyond the last, below 0 and NaN, on curves with and without a grid.
    #[test]
    fn value_and_integral_equals_eval_and_integral() {
        use crate::physics::test_rng::Rng;
        let mut rng = Rng::new(5);
        let mut curves = many_points();
        curves.push(sample());
        for c in &curves {
            let last = c.last_travel();
            let mut at: Vec<f64> = vec![-1.0, -0.0, 0.0, f64::NAN, last, 1.5 * last];
            for &sk in &c.s {
                at.extend([sk, f64::from_bits(sk.to_bits() + 1), sk - 1e-9 * last]);
            }
            at.extend((0..2000).map(|_| rng.uniform(0.0, 1.2) * last));
            for x in at {
                let (value, area) = c.value_and_integral(x);
                assert_eq!(value.to_bits(), c.eval(x).to_bits(), "x = {x}");
                assert_eq!(area.to_bits(), c.integral(x).to_bits(), "x = {x}");
            }
        }
    }

    #[test]
    fn series_of_identical_curves_halves_the_travel() {
        let c = Curve::line(1000.0).min(&sample());
        let both = Curve::series(Some(&c), Some(&c)).unwrap();
        for k in 0..200 {
            let s = k as f64 * 0.037;
            let expected = c.eval(s / 2.0);
            assert!((both.eval(s) - expected).abs() <= 1e-12 * expected.max(1.0));
        }
    }
}
