//! One train of the international LTD benchmark through the packaged FMU (one instance per
//! connection, loaded by the `fmi` crate). Prints the train's summary as one JSON object on
//! stdout; asserts action = reaction and the energy balance, and with --half-step-check also
//! runs the train at half the step (on a second thread) and asserts that no table quantity
//! changes by more than 1 % (exit status 1 if a check fails, after printing; 2 if the run
//! cannot be made). docs/ltd-benchmark.md describes the model and every option.
//!
//!     ltd_benchmark --train N [--duration 5000] [--step 0.01] [--law Friction|VelocityBand]
//!                   [--notch-rate 1 | inf] [--stick-stiffness 1.2e9] [--lockup-stiffness 1e9]
//!                   [--shift-velocity 0.1] [--drawbar gears|rigid] [--fmu PATH] [--data DIR]
//!                   [--out DIR] [--histories] [--half-step-check] [--energy-tolerance 0.001]
//!                   [--half-step-tolerance 0.01]

use rust_importer::ltd::{self, data::Benchmark, Config, Drawbar, Law};
use rust_importer::{fmu_path, init_logging};
use std::path::PathBuf;
use std::process::ExitCode;

const USAGE: &str = "usage: ltd_benchmark --train N [--duration S] [--step H] [--law Friction|VelocityBand] \
[--notch-rate R|inf] [--stick-stiffness K] [--lockup-stiffness K] [--shift-velocity E] [--drawbar gears|rigid] \
[--fmu PATH] [--data DIR] [--out DIR] [--histories] [--half-step-check] [--energy-tolerance T] \
[--half-step-tolerance T]";

struct Options {
    cfg: Config,
    energy_tolerance: f64,
    half_step: Option<f64>,
}

fn parse() -> Result<Options, String> {
    let mut cfg = Config {
        train: 0,
        duration_s: 5000.0,
        step_s: ltd::DEFAULT_STEP_S,
        law: Law::Friction,
        notch_rate_per_s: ltd::DEFAULT_NOTCH_RATE_PER_S,
        stick_stiffness_n_per_m: ltd::DEFAULT_STICK_STIFFNESS_N_PER_M,
        lockup_stiffness_n_per_m: ltd::DEFAULT_LOCKUP_STIFFNESS_N_PER_M,
        shift_velocity_mps: ltd::DEFAULT_SHIFT_VELOCITY_MPS,
        drawbar: Drawbar::Gears,
        fmu: fmu_path(),
        data: ltd::data::default_data_dir(),
        out: PathBuf::from("target/results/ltd"),
        histories: false,
    };
    let mut energy_tolerance = 1e-3;
    let (mut half_step, mut half_step_tolerance) = (false, 1e-2);
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        if flag == "--histories" {
            cfg.histories = true;
            continue;
        }
        if flag == "--half-step-check" {
            half_step = true;
            continue;
        }
        if flag == "--help" || flag == "-h" {
            return Err(USAGE.to_string());
        }
        let value = it.next().ok_or_else(|| format!("{flag} needs a value\n{USAGE}"))?;
        let number = || value.parse::<f64>().map_err(|_| format!("{flag}: `{value}` is not a number"));
        match flag.as_str() {
            "--train" => cfg.train = value.parse().map_err(|_| format!("--train: `{value}` is not a train number"))?,
            "--duration" => cfg.duration_s = number()?,
            "--step" => cfg.step_s = number()?,
            "--law" => cfg.law = ltd::parse_law(&value)?,
            "--notch-rate" => cfg.notch_rate_per_s = number()?,
            "--stick-stiffness" => cfg.stick_stiffness_n_per_m = number()?,
            "--lockup-stiffness" => cfg.lockup_stiffness_n_per_m = number()?,
            "--shift-velocity" => cfg.shift_velocity_mps = number()?,
            "--drawbar" => cfg.drawbar = Drawbar::parse(&value)?,
            "--fmu" => cfg.fmu = PathBuf::from(value),
            "--data" => cfg.data = PathBuf::from(value),
            "--out" => cfg.out = PathBuf::from(value),
            "--energy-tolerance" => energy_tolerance = number()?,
            "--half-step-tolerance" => half_step_tolerance = number()?,
            other => return Err(format!("unknown argument {other}\n{USAGE}")),
        }
    }
    if cfg.train == 0 {
        return Err(format!("--train is required\n{USAGE}"));
    }
    Ok(Options { cfg, energy_tolerance, half_step: half_step.then_some(half_step_tolerance) })
}

/// Imports the FMU and runs one configuration.
fn run(bench: &Benchmark, cfg: &Config) -> Result<ltd::TrainResult, String> {
    if !cfg.fmu.exists() {
        return Err(format!("{} does not exist: run `bash scripts/build-fmu.sh` first", cfg.fmu.display()));
    }
    let import = fmi::import::from_path::<fmi::fmi2::import::Fmi2Import>(&cfg.fmu)
        .map_err(|e| format!("cannot import {}: {e}", cfg.fmu.display()))?;
    ltd::run(bench, &import, cfg)
}

fn main() -> ExitCode {
    let opts = match parse() {
        Ok(o) => o,
        Err(e) => {
            eprintln!("ltd_benchmark: {e}");
            return ExitCode::from(2);
        }
    };
    let cfg = &opts.cfg;
    init_logging();
    let bench = match Benchmark::load(&cfg.data) {
        Ok(b) => b,
        Err(e) => {
            eprintln!("ltd_benchmark: {e}");
            return ExitCode::from(2);
        }
    };
    // The half-step run goes on a second thread with its own import, without histories.
    let half_cfg = Config { step_s: cfg.step_s / 2.0, histories: false, ..cfg.clone() };
    let (base, half) = std::thread::scope(|scope| {
        let half = opts.half_step.map(|_| scope.spawn(|| run(&bench, &half_cfg)));
        let base = run(&bench, cfg);
        (base, half.map(|h| h.join().unwrap_or_else(|_| Err("the half-step run panicked".to_string()))))
    });
    let fail = |e: String| {
        eprintln!("ltd_benchmark: train {} ({}): {e}", cfg.train, cfg.law.name());
        ExitCode::from(2)
    };
    let base = match base {
        Ok(r) => r,
        Err(e) => return fail(e),
    };
    let mut extra = Vec::new();
    let mut failures = Vec::new();
    if let Err(e) = ltd::check(&base, opts.energy_tolerance) {
        failures.push(e);
    }
    if let (Some(tolerance), Some(half)) = (opts.half_step, half) {
        let half = match half {
            Ok(r) => r,
            Err(e) => return fail(format!("half-step run: {e}")),
        };
        let changes = ltd::half_step_changes(&base, &half);
        extra.push(("half_step", ltd::half_step_json(half_cfg.step_s, &half, &changes)));
        if let Err(e) = ltd::check(&half, opts.energy_tolerance) {
            failures.push(format!("half-step run: {e}"));
        }
        if let Err(e) = ltd::check_half_step(&changes, tolerance) {
            failures.push(e);
        }
    }
    println!("{}", base.to_json(cfg, &extra));
    if failures.is_empty() {
        ExitCode::SUCCESS
    } else {
        for e in failures {
            eprintln!("ltd_benchmark: train {} ({}): check failed: {e}", cfg.train, cfg.law.name());
        }
        ExitCode::from(1)
    }
}
