#!/usr/bin/env bash
# The main job: builds target/fmu/CouplerDraftGear.fmu and runs the paper's scenario on its
# embedded defaults (the braking train of Fig. 6 on the vehicle-dynamics host, the zig-zag chain,
# the Fig. 4 impact; --reduced-hosts: the twelve reduced-host cases), printing
# the comparison with the paper. Results go to target/results/.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=$(bash scripts/python-env.sh)
bash scripts/build-fmu.sh
"$PY" scenarios/main.py "$@"
