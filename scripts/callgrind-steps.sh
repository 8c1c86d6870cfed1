#!/usr/bin/env bash
# Instructions per connection-step (valgrind --tool=callgrind, independent of the machine's
# load), the comparable figure of docs/benchmarks.md, for both draft-gear laws:
#   - benchmark 5's long train (long_train, 100 connections, default presets), (2 s run - 1 s
#     run) / 100 000 connection-steps;
#   - the LTD benchmark's Train 1 (ltd_benchmark, 51 connections, 164-point gear tables, h =
#     10 ms), (4 s run - 2 s run) / (51 x 200);
# so that loading, instantiation and the master's set-up cancel. About 3 minutes per FMU.
#
#   bash scripts/callgrind-steps.sh [FMU ...]   # default target/fmu/CouplerDraftGear.fmu
#
# The callgrind outputs stay in target/callgrind/<n>_<run>.out (n: the FMU's position in the
# arguments) for callgrind_annotate.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
out=$root/target/callgrind
mkdir -p "$out"
[ $# -gt 0 ] || set -- target/fmu/CouplerDraftGear.fmu

if ! command -v valgrind >/dev/null 2>&1; then
    echo "callgrind-steps.sh: installing valgrind" >&2
    if [ "$(id -u)" -ne 0 ]; then SUDO=sudo; else SUDO=; fi
    $SUDO apt-get -o DPkg::Lock::Timeout=600 update -qq && DEBIAN_FRONTEND=noninteractive $SUDO apt-get -o DPkg::Lock::Timeout=600 install -y -qq valgrind >/dev/null
fi
bash scripts/ensure-libclang.sh
(cd fmu-tests/rust-importer && cargo build -q --release --bin long_train --bin ltd_benchmark)
bin=$root/target/rust-importer/release

# Instructions of one run: count <name> <command...>
count() {
    local name=$1
    shift
    valgrind --tool=callgrind --callgrind-out-file="$out/$name.out" "$@" >/dev/null 2>"$out/$name.log" \
        || { cat "$out/$name.log" >&2; exit 1; }
    grep -o 'Collected : [0-9]*' "$out/$name.log" | grep -o '[0-9]*$'
}

n=0
for fmu in "$@"; do
    n=$((n + 1))
    fmu=$(realpath "$fmu")
    for law in VelocityBand Friction; do
        a=$(COUPLER_FMU=$fmu count "${n}_long_train_${law}_1s" "$bin/long_train" --connections 100 --runs 1 --seconds 1 --law "$law")
        b=$(COUPLER_FMU=$fmu count "${n}_long_train_${law}_2s" "$bin/long_train" --connections 100 --runs 1 --seconds 2 --law "$law")
        echo "$fmu long_train $law: $(((b - a) / 100000)) instructions per connection-step"
    done
    for law in VelocityBand Friction; do
        ltd=(--train 1 --step 0.01 --law "$law" --out "$out/ltd")
        a=$(COUPLER_FMU=$fmu count "${n}_ltd_${law}_2s" "$bin/ltd_benchmark" "${ltd[@]}" --duration 2)
        b=$(COUPLER_FMU=$fmu count "${n}_ltd_${law}_4s" "$bin/ltd_benchmark" "${ltd[@]}" --duration 4)
        echo "$fmu ltd_benchmark Train 1 $law: $(((b - a) / 10200)) instructions per connection-step"
    done
done
