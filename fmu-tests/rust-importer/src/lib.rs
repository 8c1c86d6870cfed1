//! Helpers for driving the packaged `CouplerDraftGear.fmu` through the `fmi` crate (an
//! independent FMI 2.0 importer): loading, value references looked up by name in the model
//! description the importer parsed, and a small stderr logger for the FMU's messages.
//!
//! Used by the tests in `tests/` (which compare against the physics core in-process) and by
//! the benchmark binaries in `src/bin/` (benchmarks 3 and 5, docs/benchmarks.md).
// `!(x <= bound)`, as in the main crate: a NaN fails the check.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use fmi::fmi2::import::Fmi2Import;
use fmi::traits::FmiImport;
use std::path::{Path, PathBuf};

pub use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};

/// Start value of b.x: a straight, slack-centred train (b.x = -(C + L0)).
pub const B_X_START: f64 = -17.312;

/// Repository root (this crate sits in fmu-tests/rust-importer).
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().expect("repository root")
}

/// The packaged FMU: `$COUPLER_FMU` or target/fmu/CouplerDraftGear.fmu.
pub fn fmu_path() -> PathBuf {
    match std::env::var_os("COUPLER_FMU") {
        Some(p) => PathBuf::from(p),
        None => repo_root().join("target/fmu/CouplerDraftGear.fmu"),
    }
}

/// Unzips and parses an FMU with the fmi crate (panics with the reason).
pub fn load(path: &Path) -> Fmi2Import {
    assert!(path.exists(), "{} does not exist: run `bash scripts/build-fmu.sh` first", path.display());
    fmi::import::from_path::<Fmi2Import>(path)
        .unwrap_or_else(|e| panic!("fmi crate cannot import {}: {e}", path.display()))
}

/// The value reference of a variable, from the model description the importer parsed.
pub fn vr(import: &Fmi2Import, name: &str) -> u32 {
    import
        .model_description()
        .model_variable_by_name(name)
        .unwrap_or_else(|e| panic!("variable `{name}`: {e}"))
        .value_reference
}

/// Value references of a list of names.
pub fn vrs<const N: usize>(import: &Fmi2Import, names: &[&str; N]) -> [u32; N] {
    names.map(|n| vr(import, n))
}

/// The names of the variables of one causality ("input", "output"), by value reference, from
/// the model description (generated from variables.toml): the inputs are then side a's body
/// state and b's (x y z roll pitch yaw vx vy vz wx wy wz each), the outputs the core's order.
pub fn names(import: &Fmi2Import, causality: fmi::schema::fmi2::Causality) -> Vec<String> {
    let mut vars: Vec<(u32, String)> = import
        .model_description()
        .model_variables
        .variables
        .iter()
        .filter(|v| v.causality == causality)
        .map(|v| (v.value_reference, v.name.clone()))
        .collect();
    vars.sort();
    vars.into_iter().map(|(_, name)| name).collect()
}

/// Value references of the variables of one causality, in `names` order.
pub fn vrs_of(import: &Fmi2Import, causality: fmi::schema::fmi2::Causality) -> Vec<u32> {
    names(import, causality).iter().map(|n| vr(import, n)).collect()
}

/// Prints the FMU's log messages (the fmi crate forwards them to the `log` facade).
struct StderrLogger;

impl log::Log for StderrLogger {
    fn enabled(&self, metadata: &log::Metadata) -> bool {
        metadata.level() <= log::Level::Warn
    }
    fn log(&self, record: &log::Record) {
        if self.enabled(record.metadata()) {
            eprintln!("[{} {}] {}", record.level(), record.target(), record.args());
        }
    }
    fn flush(&self) {}
}

static LOGGER: StderrLogger = StderrLogger;

/// Installs the stderr logger once (warnings and errors only).
pub fn init_logging() {
    if log::set_logger(&LOGGER).is_ok() {
        log::set_max_level(log::LevelFilter::Warn);
    }
}

/// Instantiates, sets Integer parameters and start inputs, and initializes one instance.
pub fn start_instance(
    import: &Fmi2Import,
    name: &str,
    integers: &[(u32, i32)],
    inputs: (&[u32], &[f64]),
    stop_time: Option<f64>,
) -> InstanceCS {
    let mut inst = import.instantiate_cs(name, false, false).unwrap_or_else(|e| panic!("fmi2Instantiate({name}): {e}"));
    for &(vr, value) in integers {
        inst.set_integer(&[vr], &[value]).unwrap_or_else(|e| panic!("fmi2SetInteger(vr {vr} = {value}): {e}"));
    }
    inst.set_real(inputs.0, inputs.1).unwrap_or_else(|e| panic!("fmi2SetReal of the start inputs: {e}"));
    inst.setup_experiment(None, 0.0, stop_time).unwrap_or_else(|e| panic!("fmi2SetupExperiment: {e}"));
    Common::enter_initialization_mode(&mut inst).unwrap_or_else(|e| panic!("fmi2EnterInitializationMode: {e}"));
    Common::exit_initialization_mode(&mut inst).unwrap_or_else(|e| panic!("fmi2ExitInitializationMode: {e}"));
    inst
}

/// Resident set size of this process [bytes] (from /proc/self/statm).
pub fn rss_bytes() -> usize {
    let statm = std::fs::read_to_string("/proc/self/statm").expect("/proc/self/statm");
    let pages: usize = statm.split_whitespace().nth(1).and_then(|s| s.parse().ok()).expect("resident pages");
    pages * page_size()
}

fn page_size() -> usize {
    // SAFETY: sysconf has no preconditions.
    unsafe { libc::sysconf(libc::_SC_PAGESIZE) as usize }
}

/// Bytes in use in glibc's malloc heap (mallinfo2().uordblks + hblkhd): the FMU's allocations
/// and the host's alike (both use malloc).
pub fn malloc_in_use() -> usize {
    // SAFETY: mallinfo2 only reads the allocator's statistics.
    let m = unsafe { libc::mallinfo2() };
    m.uordblks + m.hblkhd
}

/// CPU time consumed by the calling thread [s] (robust to preemption on a shared machine).
pub fn thread_cpu_seconds() -> f64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime writes the timespec we own.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_THREAD_CPUTIME_ID)");
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

/// Whether figures use the wall clock (BENCH_CLOCK=wall) instead of the thread's CPU time.
pub fn wall_clock() -> bool {
    std::env::var("BENCH_CLOCK").is_ok_and(|v| v == "wall")
}

/// Min, median and max of a sample.
pub fn min_median_max(samples: &[f64]) -> (f64, f64, f64) {
    let mut s = samples.to_vec();
    s.sort_by(|a, b| a.partial_cmp(b).expect("no NaN"));
    let n = s.len();
    let median = if n % 2 == 1 { s[n / 2] } else { 0.5 * (s[n / 2 - 1] + s[n / 2]) };
    (s[0], median, s[n - 1])
}

pub mod ltd;
