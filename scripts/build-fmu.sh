#!/usr/bin/env bash
# Builds target/fmu/CouplerDraftGear.fmu (release cdylib + model description + resources).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo run -q -p xtask --release -- package
