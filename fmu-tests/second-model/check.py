"""Packages the second model as target/fmu/SecondModel.fmu and checks y = gain*u through fmpy.

Usage (from the repository root, after `cargo build` in fmu-tests/second-model):
    PY=$(bash scripts/python-env.sh) && "$PY" fmu-tests/second-model/check.py [debug|release]
"""

import os
import sys
import zipfile

import numpy as np
from fmpy import simulate_fmu
from fmpy.fmi2 import FMU2Slave
from fmpy.util import fmu_info
from fmpy.validation import validate_fmu

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
profile = sys.argv[1] if len(sys.argv) > 1 else "debug"
so = os.path.join(ROOT, "target", "second-model", profile, "libsecond_model.so")
fmu = os.path.join(ROOT, "target", "fmu", "SecondModel.fmu")
os.makedirs(os.path.dirname(fmu), exist_ok=True)
with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as z:
    z.write(os.path.join(HERE, "modelDescription.xml"), "modelDescription.xml")
    z.write(so, "binaries/linux64/SecondModel.so")
    z.writestr("resources/.keep", "")

problems = validate_fmu(fmu)
assert not problems, problems
print(fmu_info(fmu))

# 1. simulate_fmu: u(t) = t from an input table, gain set as a start value.
signal = np.array([(0.0, 0.0), (1.0, 1.0)], dtype=[("time", np.float64), ("u", np.float64)])
res = simulate_fmu(fmu, stop_time=1.0, output_interval=0.1, start_values={"gain": 3.0}, input=signal,
                   output=["u", "y"])
for t, u, y in zip(res["time"], res["u"], res["y"]):
    print(f"t={t:.1f} u={u:.3f} y={y:.3f}")
assert np.allclose(res["y"], 3.0 * res["u"]), "y != gain*u"
# fmpy records after each doStep the input it set before it: u(t) is the table at t - 0.1.
assert np.isclose(res["u"][-1], 0.9)

# 2. FMU2Slave by hand: set, step, read; FMU state round trip; directional derivative.
from fmpy import extract, read_model_description

md = read_model_description(fmu)
unzipdir = extract(fmu)
s = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier="SecondModel", instanceName="second")
s.instantiate(loggingOn=True)
s.setupExperiment(startTime=0.0)
s.setReal([0], [-1.5])
s.enterInitializationMode()
s.exitInitializationMode()
s.setReal([1], [4.0])
s.doStep(0.0, 0.5)
assert s.getReal([2]) == [-6.0], s.getReal([2])
state = s.serializeFMUstate(s.getFMUstate())
s.setReal([1], [10.0])
assert s.getReal([2]) == [-15.0]
s.setFMUstate(s.deSerializeFMUstate(state))
assert s.getReal([2]) == [-6.0]
assert s.getDirectionalDerivative([2], [1], [1.0]) == [-1.5]
s.terminate()
s.freeInstance()
print("OK: y = gain*u through simulate_fmu and FMU2Slave (state round trip, directional derivative)")
