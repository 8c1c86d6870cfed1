#!/usr/bin/env bash
# Makes the project's Python environment: creates .venv in the repository root if it is
# missing (python3 -m venv) and installs requirements.txt into it. Idempotent and quiet: pip
# runs only when requirements.txt (or the interpreter) changed since the last install, as
# recorded in .venv/.requirements.stamp. On success it prints one line, the path of the venv's
# python, so that callers can do:  PY=$(bash scripts/python-env.sh) && "$PY" scenarios/main.py
# Errors go to stderr with the pip log. PYTHON=... selects the base interpreter (python3).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="$root/.venv"
req="$root/requirements.txt"
base="${PYTHON:-python3}"

if ! command -v "$base" >/dev/null 2>&1; then
    echo "python-env.sh: $base not found" >&2
    exit 1
fi
# pythonfmu's FMU binaries resolve the CPython C API from the importing process, and
# pythonfmu itself wants a shared libpython: refuse a static build with a clear message.
if [ "$("$base" -c 'import sysconfig; print(sysconfig.get_config_var("Py_ENABLE_SHARED") or 0)')" != "1" ]; then
    echo "python-env.sh: $base is not built with --enable-shared (pythonfmu needs libpython)" >&2
    exit 1
fi
if [ ! -x "$venv/bin/python" ]; then
    if ! out="$("$base" -m venv "$venv" 2>&1)"; then
        echo "python-env.sh: '$base -m venv $venv' failed:" >&2
        echo "$out" >&2
        exit 1
    fi
fi
stamp="$venv/.requirements.stamp"
want="$(sha256sum "$req" | cut -d' ' -f1) $("$venv/bin/python" -c 'import sys; print(sys.version.split()[0])')"
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ]; then
    log="$venv/pip-install.log"
    if ! "$venv/bin/python" -m pip install --disable-pip-version-check --no-input -q -r "$req" >"$log" 2>&1; then
        echo "python-env.sh: pip install -r requirements.txt failed (log: $log):" >&2
        tail -n 30 "$log" >&2
        exit 1
    fi
    echo "$want" >"$stamp"
fi
echo "$venv/bin/python"
