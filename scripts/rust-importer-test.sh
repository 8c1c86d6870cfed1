#!/usr/bin/env bash
# Tests the packaged FMUs (target/fmu/CouplerDraftGear.fmu, FMI 2.0, and
# target/fmu/fmi3/CouplerDraftGear.fmu, FMI 3.0) through the `fmi` crate, an
# independent importer, against the physics core in-process and (FMI 3.0) against the FMI 2.0 FMU.
#
# fmu-tests/rust-importer is a cargo project of its own (not a member of the main workspace):
# the fmi crate generates its FFI bindings with bindgen at build time, which needs libclang.
# scripts/ensure-libclang.sh installs it from Debian when missing, so the main build never needs it.
#
#   bash scripts/rust-importer-test.sh            # build the FMU if missing, run the tests
#   REBUILD_FMU=1 bash scripts/rust-importer-test.sh   # repackage the FMU first
#   extra arguments go to `cargo test` (e.g. -- --nocapture)
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/ensure-libclang.sh

if [ "${REBUILD_FMU:-0}" = 1 ] || [ ! -f target/fmu/CouplerDraftGear.fmu ] || [ ! -f target/fmu/fmi3/CouplerDraftGear.fmu ]; then
    bash scripts/build-fmu.sh
fi

cd fmu-tests/rust-importer
# Its own lints too (warnings are errors, as for the main crate).
cargo clippy --all-targets -- -D warnings
cargo test --tests "$@"
