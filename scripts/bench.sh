#!/usr/bin/env bash
# The benchmarks of docs/benchmarks.md, all five, in one command; prints
# min/median/max of each figure and whether its target is met. About 2 minutes once built.
#
#   bash scripts/bench.sh               # build both FMUs, run benchmarks 1-5, summarise
#   SKIP_FMU_BUILD=1 bash scripts/bench.sh   # use target/fmu/*.fmu as they are
#   BENCH_CPU=1 bash scripts/bench.sh   # pin to that CPU (default 1 where taskset exists; "" = no pinning)
#
# 1 physics core       cargo bench --bench physics            (criterion, main crate)
# 2 C API in-process   cargo bench --bench c_api              (criterion, main crate)
# 3 packaged .fmu      fmu-tests/rust-importer: cargo bench --bench fmi_step (fmi crate)
# 4 fmpy FMU2Slave     fmu-tests/bench_fmpy.py, against target/fmu/Passthrough.fmu
# 5 long train         fmu-tests/rust-importer: long_train (1000 instances, 10 s at 1 ms), with the
#                      default VelocityBand draft-gear law and again with the Friction law
#
# Raw results: target/criterion, target/rust-importer/criterion, target/bench/*.json and
# *.log, and the summary in target/bench/summary.txt.
set -euo pipefail
cd "$(dirname "$0")/.."
root="$PWD"
out="$root/target/bench"
mkdir -p "$out"

pin=()
cpu="${BENCH_CPU-1}"
if [ -n "$cpu" ] && command -v taskset >/dev/null 2>&1 && [ "$(nproc)" -gt "$cpu" ]; then
    pin=(taskset -c "$cpu")
fi

step() { printf '\n=== %s\n' "$*" >&2; }

if [ "${SKIP_FMU_BUILD:-0}" != 1 ]; then
    step "building target/fmu/CouplerDraftGear.fmu"
    bash scripts/build-fmu.sh
    step "building target/fmu/Passthrough.fmu (the floor of benchmark 4)"
    cargo run -q -p xtask --release -- passthrough-description target/fmu/Passthrough.xml >/dev/null
    (cd fmu-tests/passthrough-fmu && cargo build -q --release \
        && cargo run -q --release --bin package ../../target/fmu/Passthrough.xml >/dev/null)
fi
for f in target/fmu/CouplerDraftGear.fmu target/fmu/Passthrough.fmu; do
    [ -f "$f" ] || { echo "bench.sh: $f missing (run without SKIP_FMU_BUILD)" >&2; exit 1; }
done

# The fmi crate (benchmarks 3 and 5) needs libclang for bindgen; same check as the importer test.
if ! dpkg -s libclang-dev >/dev/null 2>&1 && [ -z "${LIBCLANG_PATH:-}" ] \
    && ! ls /usr/lib/llvm-*/lib/libclang.so >/dev/null 2>&1; then
    step "installing libclang-dev (bindgen, for the fmi crate)"
    apt-get -o DPkg::Lock::Timeout=600 update -qq && DEBIAN_FRONTEND=noninteractive apt-get -o DPkg::Lock::Timeout=600 install -y -qq libclang-dev >/dev/null
fi

# Runs a command with its output in a log; on failure shows the log and stops.
logged() {
    local log="$1"; shift
    if ! "$@" >"$log" 2>&1; then
        cat "$log" >&2
        echo "bench.sh: failed: $*" >&2
        exit 1
    fi
}

step "building the benchmarks"
logged "$out/build-main.log" cargo bench -q --bench physics --bench c_api --no-run
(cd fmu-tests/rust-importer && logged "$out/build-importer.log" cargo bench -q --bench fmi_step --no-run \
    && logged "$out/build-long-train.log" cargo build -q --release --bin long_train)

# Old criterion data would be summarised as if new.
rm -rf target/criterion/physics_* target/criterion/c_api_step target/rust-importer/criterion/fmi_crate_step

load_before="$(cut -d' ' -f1-3 /proc/loadavg)"
step "benchmark 1: physics core; benchmark 2: C API in-process"
logged "$out/bench12.log" "${pin[@]}" cargo bench -q --bench physics --bench c_api
grep -E '^[a-zA-Z0-9_/]+ *$|time:|thrpt:' "$out/bench12.log" >&2 || true

step "benchmark 3: packaged .fmu through the fmi crate"
(cd fmu-tests/rust-importer && logged "$out/bench3.log" "${pin[@]}" cargo bench -q --bench fmi_step)
grep -E '^[a-zA-Z0-9_/]+ *$|time:' "$out/bench3.log" >&2 || true

step "benchmark 4: fmpy FMU2Slave, CouplerDraftGear vs Passthrough"
if [ -f scripts/python-env.sh ]; then
    PY="$(bash scripts/python-env.sh)"
else
    # Until the project has its Python environment: a private venv with fmpy.
    [ -x /tmp/benchvenv/bin/python ] || python3 -m venv /tmp/benchvenv
    /tmp/benchvenv/bin/python -c 'import fmpy' 2>/dev/null || /tmp/benchvenv/bin/python -m pip install -q fmpy
    PY=/tmp/benchvenv/bin/python
fi
"${pin[@]}" "$PY" fmu-tests/bench_fmpy.py --json "$out/bench4.json"

step "benchmark 5: long train, 1000 connections of the packaged FMU, 10 s at 1 ms (VelocityBand, then Friction)"
"${pin[@]}" target/rust-importer/release/long_train --runs 3 --json "$out/bench5.json"
"${pin[@]}" target/rust-importer/release/long_train --runs 3 --law Friction --json "$out/bench5_friction.json"

load_after="$(cut -d' ' -f1-3 /proc/loadavg)"
step "summary"
python3 - "$root" "$load_before" "$load_after" "${pin[*]:-}" <<'EOF' | tee "$out/summary.txt"
import glob, json, os, statistics, sys

root = sys.argv[1]

def criterion(dirs):
    """{(group, function): (min, median, max) ns per element} from criterion's raw samples."""
    res = {}
    for d in dirs:
        for bj in glob.glob(os.path.join(root, d, "**/new/benchmark.json"), recursive=True):
            b = json.load(open(bj))
            s = json.load(open(os.path.join(os.path.dirname(bj), "sample.json")))
            per = 1
            tp = b.get("throughput") or {}
            if "Elements" in tp:
                per = tp["Elements"]
            xs = [t / i / per for t, i in zip(s["times"], s["iters"])]
            res[(b["group_id"], b["function_id"])] = (min(xs), statistics.median(xs), max(xs))
    return res

c = criterion(["target/criterion", "target/rust-importer/criterion"])
rows = []
def row(label, t, unit, target, lower_is_better=True, scale=1.0):
    lo, med, hi = (v * scale for v in t)
    met = (med <= target) if lower_is_better else (med >= target)
    rows.append((label, lo, med, hi, unit, ("<= " if lower_is_better else ">= ") + f"{target:g}", "met" if met else "MISSED"))

for (g, f), t in sorted(c.items()):
    if g.startswith("physics/"):
        row(f"1 {g.split('/')[1]} {f} (per evaluation)", t, "ns", 100)
for (g, f), t in sorted(c.items()):
    if g == "c_api_step":
        row(f"2 C API step {f}", t, "ns", 1000)
for (g, f), t in sorted(c.items()):
    if g == "fmi_crate_step":
        rows.append((f"3 fmi crate step {f}", *(v for v in t), "ns", "-", "-"))

b4 = json.load(open(os.path.join(root, "target/bench/bench4.json")))
for key, label in (("coupler_us", "CouplerDraftGear"), ("passthrough_us", "Passthrough")):
    s = b4[key]
    rows.append((f"4 fmpy step {label}", s["min"], s["median"], s["max"], "us", "-", "-"))
pr = b4["ratio_per_round"]
rows.append(("4 fmpy ratio (median/median; per round)", pr["min"], b4["ratio_of_medians"], pr["max"], "x",
             "<= 1.3", "met" if b4["ratio_of_medians"] <= 1.3 else "MISSED"))

b5 = json.load(open(os.path.join(root, "target/bench/bench5.json")))
s = b5["connection_steps_per_s"]
# Benchmark 5's target, either law (docs/benchmarks.md, "Long trains through the FMI boundary").
BENCH5_TARGET = 6e6
rows.append(("5 long train connection-steps/s", s["min"] / 1e6, s["median"] / 1e6, s["max"] / 1e6, "M/s",
             f">= {BENCH5_TARGET / 1e6:g}", "met" if s["median"] >= BENCH5_TARGET else "MISSED"))
s = json.load(open(os.path.join(root, "target/bench/bench5_friction.json")))["connection_steps_per_s"]
rows.append(("5 long train connection-steps/s, Friction law", s["min"] / 1e6, s["median"] / 1e6, s["max"] / 1e6,
             "M/s", f">= {BENCH5_TARGET / 1e6:g}", "met" if s["median"] >= BENCH5_TARGET else "MISSED"))
for key, label in (("heap_bytes_per_instance", "malloc heap per instance (host + FMU)"),
                   ("fmu_heap_bytes_per_instance", "  of which FMU side"),
                   ("rss_bytes_per_instance", "RSS growth per instance (first run)")):
    s = b5[key]
    tgt = key == "heap_bytes_per_instance"
    rows.append((f"5 {label}", s["min"], s["median"], s["max"], "B",
                 "<= 16384" if tgt else "-", ("met" if s["median"] <= 16384 else "MISSED") if tgt else "-"))

w = max(len(r[0]) for r in rows)
clock = "wall clock" if os.environ.get("BENCH_CLOCK") == "wall" else "thread CPU time"
print(f"clock: {clock}; pinned: {sys.argv[4] or 'no'}; load average (1/5/15 min) before {sys.argv[2]}, after {sys.argv[3]}")
print(f"{'benchmark':{w}s} {'min':>10s} {'median':>10s} {'max':>10s} unit  target     result")
for r in rows:
    print(f"{r[0]:{w}s} {r[1]:10.3f} {r[2]:10.3f} {r[3]:10.3f} {r[4]:4s}  {r[5]:10s} {r[6]}")
EOF
