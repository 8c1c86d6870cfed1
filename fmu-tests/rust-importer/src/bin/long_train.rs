//! Benchmark 5 (docs/benchmarks.md): a long train in Rust. 1000 connections, each an instance of the
//! packaged CouplerDraftGear.fmu loaded by the `fmi` crate, between 1001 carbodies driven by a
//! simple longitudinal host for 10 s at 1 ms steps, on one thread.
//!
//! Host step (every 1 ms): for each connection set a.x, a.vx, b.x, b.vx (the longitudinal
//! inputs; the others keep their start values), get a.Fx and b.Fx, fmi2DoStep; then every body
//! integrates m dv/dt = sum of its coupler forces (+ traction on the locomotive) with
//! symplectic Euler. The train starts at 10 m/s with the couplers spread over the slack; the
//! locomotive's traction ramps to 400 kN over 2 s, then it brakes with 300 kN from 6 s on, so
//! a draft wave and then a buff wave run down the train.
//!
//! Figures: connection-steps per second (1000 x 10 000 per run, host included; one
//! connection-step = 4 inputs set + 2 outputs got + doStep), min/median/max over the runs;
//! memory per instance from the growth of the resident set (/proc/self/statm) and of glibc's
//! malloc heap (mallinfo2, which the FMU and the host share) while 1000 instances are
//! instantiated and initialized, after one warm-up instance has loaded the shared library; the
//! host's own share of the heap (the fmi crate's Instance and bindings) is counted by a
//! counting global allocator in this binary and reported apart.
//!
//!     long_train [--runs 3] [--connections 1000] [--seconds 10] [--law VelocityBand|Friction] [--json out.json]
//!
//! `--law` sets coupler.draftGearModel (default VelocityBand, the FMU's default).

use rust_importer::ltd::{self, Law};
use rust_importer::*;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicIsize, Ordering};
use std::time::Instant;

/// Counts the bytes this binary's Rust code (the host and the fmi crate) holds on the heap.
/// The FMU's Rust code lives in its own shared object with its own allocator (also malloc),
/// so it is not counted here.
struct Counting;
static HOST_BYTES: AtomicIsize = AtomicIsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        HOST_BYTES.fetch_add(l.size() as isize, Ordering::Relaxed);
        System.alloc(l)
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        HOST_BYTES.fetch_sub(l.size() as isize, Ordering::Relaxed);
        System.dealloc(p, l)
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new: usize) -> *mut u8 {
        HOST_BYTES.fetch_add(new as isize - l.size() as isize, Ordering::Relaxed);
        System.realloc(p, l, new)
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

const H: f64 = 1e-3;
const SPACING: f64 = 17.312; // C + L0: slack-centred reference-point spacing
const CAR_MASS: f64 = 80e3;
const LOCO_MASS: f64 = 150e3;

struct Args {
    runs: usize,
    connections: usize,
    seconds: f64,
    /// coupler.draftGearModel.
    law: Law,
    json: Option<String>,
}

fn args() -> Args {
    let mut a = Args { runs: 3, connections: 1000, seconds: 10.0, law: Law::default(), json: None };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().unwrap_or_else(|| panic!("{flag} needs a value"));
        match flag.as_str() {
            "--runs" => a.runs = value().parse().expect("--runs N"),
            "--connections" => a.connections = value().parse().expect("--connections N"),
            "--seconds" => a.seconds = value().parse().expect("--seconds S"),
            "--law" => a.law = ltd::parse_law(&value()).unwrap_or_else(|e| panic!("--law: {e}")),
            "--json" => a.json = Some(value()),
            other => panic!("unknown argument {other}"),
        }
    }
    a
}

fn traction(t: f64) -> f64 {
    if t < 6.0 {
        400e3 * (t / 2.0).min(1.0)
    } else {
        -300e3
    }
}

struct RunResult {
    /// By the clock BENCH_CLOCK selects (thread CPU time by default).
    steps_per_s: f64,
    wall_steps_per_s: f64,
    cpu_steps_per_s: f64,
    rss_per_instance: f64,
    heap_per_instance: f64,
    host_heap_per_instance: f64,
    max_draft_kn: f64,
    max_buff_kn: f64,
}

fn run(import: &fmi::fmi2::import::Fmi2Import, n_conn: usize, seconds: f64, law: Law) -> RunResult {
    let n_bodies = n_conn + 1;
    let in_vrs = vrs(import, &["a.x", "a.vx", "b.x", "b.vx"]);
    let out_vrs = vrs(import, &["a.Fx", "b.Fx"]);
    let all_in = vrs_of(import, fmi::schema::fmi2::Causality::Input);
    let integers = [(vr(import, "coupler.draftGearModel"), law.code())];

    // Train state: couplers spread over the slack (|x| <= 4 mm), speeds around 10 m/s.
    let mut x: Vec<f64> = (0..n_bodies).map(|i| -(i as f64) * SPACING + 0.004 * (i as f64 * 0.37).sin()).collect();
    let mut v: Vec<f64> = (0..n_bodies).map(|i| 10.0 + 0.02 * (i as f64 * 1.7).sin()).collect();
    let mass: Vec<f64> = (0..n_bodies).map(|i| if i == 0 { LOCO_MASS } else { CAR_MASS }).collect();

    let start_inputs = |i: usize| {
        let mut u = [0.0; 24];
        u[0] = x[i];
        u[6] = v[i];
        u[12] = x[i + 1];
        u[18] = v[i + 1];
        u
    };
    let stop = (seconds / H).round() * H;

    let rss0 = rss_bytes();
    let heap0 = malloc_in_use();
    let host0 = HOST_BYTES.load(Ordering::Relaxed);
    let mut conns: Vec<InstanceCS> = (0..n_conn)
        .map(|i| {
            let u = start_inputs(i);
            start_instance(import, &format!("c{i}"), &integers, (&all_in, &u), Some(stop))
        })
        .collect();
    let rss1 = rss_bytes();
    let heap1 = malloc_in_use();
    let host1 = HOST_BYTES.load(Ordering::Relaxed);

    let n_steps = (seconds / H).round() as usize;
    let mut force = vec![0.0; n_bodies];
    let (mut max_draft, mut max_buff) = (0.0f64, 0.0f64);
    let mut y = [0.0; 2];
    let t0 = Instant::now();
    let cpu0 = thread_cpu_seconds();
    for k in 0..n_steps {
        let t = k as f64 * H;
        force.iter_mut().for_each(|f| *f = 0.0);
        for (i, inst) in conns.iter_mut().enumerate() {
            let u = [x[i], v[i], x[i + 1], v[i + 1]];
            inst.set_real(&in_vrs, &u).unwrap_or_else(|e| panic!("t={t} connection {i}: fmi2SetReal: {e}"));
            inst.get_real(&out_vrs, &mut y).unwrap_or_else(|e| panic!("t={t} connection {i}: fmi2GetReal: {e}"));
            inst.do_step(t, H, true).unwrap_or_else(|e| panic!("t={t} connection {i}: fmi2DoStep: {e}"));
            force[i] += y[0];
            force[i + 1] += y[1];
            // a.Fx < 0 pulls the front body back: draft.
            max_draft = max_draft.max(-y[0]);
            max_buff = max_buff.max(y[0]);
        }
        force[0] += traction(t);
        for i in 0..n_bodies {
            v[i] += force[i] / mass[i] * H;
            x[i] += v[i] * H;
        }
    }
    let elapsed = t0.elapsed().as_secs_f64();
    let cpu = thread_cpu_seconds() - cpu0;
    drop(conns);
    let steps = (n_conn * n_steps) as f64;
    let per = |a: usize, b: usize| (b as f64 - a as f64) / n_conn as f64;
    RunResult {
        steps_per_s: steps / if wall_clock() { elapsed } else { cpu },
        wall_steps_per_s: steps / elapsed,
        cpu_steps_per_s: steps / cpu,
        rss_per_instance: per(rss0, rss1),
        heap_per_instance: per(heap0, heap1),
        host_heap_per_instance: (host1 - host0) as f64 / n_conn as f64,
        max_draft_kn: max_draft / 1e3,
        max_buff_kn: max_buff / 1e3,
    }
}

fn main() {
    let a = args();
    init_logging();
    let import = load(&fmu_path());
    // Warm-up: the first instance loads the shared library and touches its pages. It lives
    // to the end, so the library stays loaded (each fmi-crate instance holds a dlopen handle).
    let all_in = vrs_of(&import, fmi::schema::fmi2::Causality::Input);
    let mut u = [0.0; 24];
    u[12] = B_X_START;
    let warm_up = start_instance(&import, "warm-up", &[], (&all_in, &u), None);
    warm_up.do_step(0.0, H, true).expect("warm-up step");
    let mut results = Vec::new();
    for r in 0..a.runs {
        let res = run(&import, a.connections, a.seconds, a.law);
        eprintln!(
            "long_train run {}: {:.3} M connection-steps/s (wall clock {:.3} M, thread CPU time {:.3} M), RSS {:.0} B/instance, malloc heap {:.0} B/instance (host side {:.0} B), max draft {:.0} kN, max buff {:.0} kN",
            r + 1,
            res.steps_per_s / 1e6,
            res.wall_steps_per_s / 1e6,
            res.cpu_steps_per_s / 1e6,
            res.rss_per_instance,
            res.heap_per_instance,
            res.host_heap_per_instance,
            res.max_draft_kn,
            res.max_buff_kn
        );
        results.push(res);
    }
    let col = |f: &dyn Fn(&RunResult) -> f64| -> (f64, f64, f64) {
        min_median_max(&results.iter().map(f).collect::<Vec<_>>())
    };
    let sps = col(&|r| r.steps_per_s);
    let wall = col(&|r| r.wall_steps_per_s);
    let cpu = col(&|r| r.cpu_steps_per_s);
    // RSS grows only while the heap is fresh: later runs reuse the pages the previous run's
    // instances freed, so only the first run's RSS growth means anything.
    let rss1 = results[0].rss_per_instance;
    let rss = (rss1, rss1, rss1);
    let heap = col(&|r| r.heap_per_instance);
    let host = col(&|r| r.host_heap_per_instance);
    let fmu_heap = col(&|r| r.heap_per_instance - r.host_heap_per_instance);
    println!(
        "bench5 long train ({} connections, {} s at 1 ms, {}, {} runs, {}): connection-steps/s min {:.3} M  median {:.3} M  max {:.3} M  (wall clock median {:.3} M, thread CPU median {:.3} M)",
        a.connections,
        a.seconds,
        a.law.name(),
        a.runs,
        if wall_clock() { "wall clock" } else { "thread CPU time" },
        sps.0 / 1e6,
        sps.1 / 1e6,
        sps.2 / 1e6,
        wall.1 / 1e6,
        cpu.1 / 1e6
    );
    println!(
        "bench5 memory per instance: RSS growth (first run, fresh heap) {:.0} B; malloc heap growth min {:.0} median {:.0} max {:.0} B, of which host side (fmi crate) median {:.0} B, FMU side median {:.0} B  (target <= 16384 B)",
        rss.0, heap.0, heap.1, heap.2, host.1, fmu_heap.1
    );
    if let Some(path) = a.json {
        let triple = |t: (f64, f64, f64)| format!("{{\"min\": {}, \"median\": {}, \"max\": {}}}", t.0, t.1, t.2);
        let json = format!(
            "{{\n  \"connections\": {},\n  \"seconds\": {},\n  \"law\": \"{}\",\n  \"runs\": {},\n  \"clock\": \"{}\",\n  \"connection_steps_per_s\": {},\n  \"wall_connection_steps_per_s\": {},\n  \"cpu_connection_steps_per_s\": {},\n  \"rss_bytes_per_instance\": {},\n  \"heap_bytes_per_instance\": {},\n  \"host_heap_bytes_per_instance\": {},\n  \"fmu_heap_bytes_per_instance\": {}\n}}\n",
            a.connections,
            a.seconds,
            a.law.name(),
            a.runs,
            if wall_clock() { "wall" } else { "thread-cpu" },
            triple(sps),
            triple(wall),
            triple(cpu),
            triple(rss),
            triple(heap),
            triple(host),
            triple(fmu_heap)
        );
        std::fs::write(&path, json).expect("write --json");
    }
    drop(warm_up);
}
