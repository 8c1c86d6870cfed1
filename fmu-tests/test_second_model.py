"""A second model exported as its own FMU from a second crate of this repository, through the
same runtime and FMI 2.0 skin as the coupler (CONTRIBUTING.md, "A new model exported as its own
FMU"): built, packaged and run under fmpy by fmu-tests/second-model/check.py, which asserts
y = gain*u, an FMU-state round trip and the directional derivative."""

import subprocess
import sys

from conftest import ROOT

CRATE = ROOT / "fmu-tests" / "second-model"


def test_a_second_model_is_its_own_fmu_on_the_same_runtime():
    subprocess.run(["cargo", "build", "--quiet"], cwd=CRATE, check=True)
    so = ROOT / "target" / "second-model" / "debug" / "libsecond_model.so"
    # Its exports are the FMI 2.0 functions and nothing of the coupler's.
    symbols = subprocess.run(["nm", "-D", "--defined-only", str(so)], capture_output=True, text=True, check=True)
    names = {line.split()[-1] for line in symbols.stdout.splitlines() if " T " in line}
    fmi2 = {n for n in names if n.startswith("fmi2")}
    assert len(fmi2) == 34 and "fmi2DoStep" in fmi2, sorted(names)
    assert not any("coupler" in n for n in names), sorted(names)
    res = subprocess.run([sys.executable, str(CRATE / "check.py")], capture_output=True, text=True)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "OK: y = gain*u" in res.stdout, res.stdout
