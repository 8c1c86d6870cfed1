#!/usr/bin/env bash
# Builds the SSP 1.0 packages of the scenarios into target/ssp/ (scenarios/ssp/build_ssp.py):
# braking-<case>.ssp (the paper's braking train on the reduced hosts, every case), three-car.ssp,
# three-car-late-reporting.ssp and vehicle-braking-<case>.ssp (the main job's train on four
# LocomotiveSection.fmu), from the coupler and section FMUs (built here if missing) and the
# pythonfmu host FMUs (built if out of date).
#
#   bash scripts/build-ssp.sh                 # build the packages
#   bash scripts/build-ssp.sh --run           # and run the braking train (DFC_E100, 40 s) on
#                                             # both hosts in the project master, libcosim and
#                                             # fmpy.ssp
#
# The Python it runs, first found of:
#   PYTHON=/path/to/python bash scripts/build-ssp.sh   # that interpreter, as it is
#   an activated virtual environment ($VIRTUAL_ENV)     # its python, as it is
#   otherwise                                           # the project's .venv (scripts/python-env.sh)
# (scripts/python-env.sh reads PYTHON as the base interpreter of the .venv it makes; here it
# is the interpreter that runs.) A Python of your own needs the packages of requirements.txt
# (fmpy and pythonfmu to build; numpy and libcosimpy too for --run); nothing is installed
# into it.
set -euo pipefail
cd "$(dirname "$0")/.."
run=0
args=()
for a in "$@"; do
    if [ "$a" = --run ]; then run=1; else args+=("$a"); fi
done
if [ -n "${PYTHON:-}" ]; then
    PY=$PYTHON
    from="PYTHON=$PYTHON"
elif [ -n "${VIRTUAL_ENV:-}" ]; then
    PY=$VIRTUAL_ENV/bin/python
    from="the activated virtual environment $VIRTUAL_ENV"
else
    PY=$(bash scripts/python-env.sh)
    from="the project's .venv"
fi
modules="fmpy, pythonfmu"
[ "$run" = 1 ] && modules="$modules, numpy, libcosimpy"
if ! "$PY" -c "import $modules" 2>/dev/null; then
    echo "build-ssp.sh: $from cannot import $modules: pip install -r requirements.txt into it," >&2
    echo "or unset PYTHON (and deactivate) to use the project's .venv" >&2
    exit 1
fi
[ -f target/fmu/CouplerDraftGear.fmu ] && [ -f target/fmu/LocomotiveSection.fmu ] || bash scripts/build-fmu.sh
"$PY" scenarios/ssp/build_ssp.py "${args[@]}"
if [ "$run" = 1 ]; then
    "$PY" scenarios/ssp/run_ssp.py target/ssp/braking-DFC_E100.ssp
    "$PY" scenarios/ssp/run_ssp.py target/ssp/vehicle-braking-DFC_E100.ssp
fi
