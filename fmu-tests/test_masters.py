"""What masters written elsewhere do, through fmpy's FMU2Slave on the packaged .fmu: write
back every declared start value, read the outputs in initialization mode with all inputs 0
(libcosim), step into impossible geometry; and that every log line names the instance. And
that the reasons reach the user at libcosim's default log level."""

import subprocess
import sys
import textwrap

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

import cosim
from conftest import FMU

WARNING, DISCARD = 1, 2


@pytest.fixture(scope="module")
def unpacked(fmu_path, tmp_path_factory):
    d = tmp_path_factory.mktemp("masters")
    return extract(str(fmu_path), str(d)), read_model_description(str(fmu_path))


class Logged:
    """An instance whose log lines are kept: (status, category, message)."""

    def __init__(self, unpacked, name):
        unzipdir, self.md = unpacked
        self.lines = []

        def log(env, instance, status, category, message):
            self.lines.append((status, category.decode(), message.decode()))

        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = fmi2CallbackLoggerTYPE(log)
        self.s = FMU2Slave(guid=self.md.guid, unzipDirectory=unzipdir, modelIdentifier="CouplerDraftGear", instanceName=name)
        self.s.instantiate(callbacks=self.callbacks)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.outputs = [v.valueReference for v in self.md.modelVariables if v.causality == "output"]


def test_writing_back_every_start_value_then_choosing_13a(unpacked):
    f = Logged(unpacked, "writes-back")
    for v in f.md.modelVariables:
        if v.start is None or v.causality not in ("input", "parameter"):
            continue
        if v.type == "Real":
            f.s.setReal([v.valueReference], [float(v.start)])
        elif v.type == "Integer":
            f.s.setInteger([v.valueReference], [int(v.start)])
        else:
            f.s.setString([v.valueReference], [v.start])
    f.s.setInteger([f.vr["a.system"]], [cosim.choice(FMU, "a.system", "QKX100_13A")])
    f.s.setupExperiment(startTime=0.0)
    f.s.enterInitializationMode()
    import math
    a, b = f.s.getReal([f.vr["a.freeAngle"], f.vr["b.freeAngle"]])
    assert math.degrees(a) == pytest.approx(9.0, abs=1e-12)  # the 13A preset's, not a start value
    assert math.degrees(b) == pytest.approx(3.5, abs=1e-12)
    f.s.exitInitializationMode()
    f.s.terminate()
    f.s.freeInstance()


def test_outputs_with_all_inputs_zero_in_initialization_warn_and_are_finite(unpacked):
    f = Logged(unpacked, "libcosim-like")
    inputs = [v.valueReference for v in f.md.modelVariables if v.causality == "input"]
    f.s.setReal(inputs, [0.0] * len(inputs))
    f.s.setupExperiment(startTime=0.0)
    f.s.enterInitializationMode()
    values = f.s.getReal(f.outputs)  # fmpy passes fmi2Warning through
    assert values == [0.0] * len(f.outputs)
    status, category, message = f.lines[-1]
    assert (status, category) == (WARNING, "logStatusWarning")
    assert message.startswith("[libcosim-like] fmi2GetReal: impossible geometry"), message
    f.s.freeInstance()


def test_impossible_geometry_in_step_mode_is_discard_with_the_reason_logged(unpacked):
    """The call returns Discard; its reason goes to the logger with status Warning (libcosim
    shows Warning by default, Discard only at debug level), in the category logStatusDiscard."""
    f = Logged(unpacked, "car 3")  # logging off: the reason must arrive anyway
    f.s.setupExperiment(startTime=0.0)
    f.s.enterInitializationMode()
    f.s.exitInitializationMode()
    f.s.setReal([f.vr["b.x"]], [-100.0])
    for call in (lambda: f.s.getReal(f.outputs), lambda: f.s.doStep(0.0, 1e-3)):
        with pytest.raises(FMICallException) as e:
            call()
        assert e.value.status == DISCARD
    assert [l[0] for l in f.lines] == [WARNING, WARNING]
    for _, category, message in f.lines:
        assert category == "logStatusDiscard" and message.startswith("[car 3] ") and "impossible geometry" in message
    f.s.freeInstance()


def libcosim_alone(fmu_path, name, variable, value):
    """One coupler in libcosim at warning level, `variable` given `value` as an initial value,
    one step; in a fresh process (libcosim's log level is global, and it may abort).
    Returns (return code, everything printed)."""
    script = textwrap.dedent(f"""
        from libcosimpy.CosimExecution import CosimExecution
        from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
        from libcosimpy.CosimSlave import CosimLocalSlave
        log_output_level(CosimLogLevel.WARNING)
        ex = CosimExecution.from_step_size(1_000_000)
        i = ex.add_local_slave(CosimLocalSlave({str(fmu_path)!r}, {name!r}))
        vr = {{v.name.decode(): v.reference for v in ex.slave_variables(i)}}
        assert ex.real_initial_value(i, vr[{variable!r}], {value!r})
        print("step:", ex.step(), flush=True)
    """)
    res = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=60)
    return res.returncode, res.stdout + res.stderr


def test_libcosim_shows_the_reasons_at_warning_level(fmu_path):
    """A coupler alone in libcosim, its initialization ended with the bodies 100 m apart
    (a Warning), then a step into that geometry (Discard: step() is False). libcosimpy by
    default prints every level (down to trace); a user who keeps warnings and errors, as the
    project's scripts do, gets both reasons (libcosim logs a Discard message at debug level,
    so the FMU sends it with status Warning)."""
    code, out = libcosim_alone(fmu_path, "lonely", "b.x", -100.0)
    assert code == 0, out
    assert "step: False" in out, out
    assert "[lonely] fmi2ExitInitializationMode: impossible geometry" in out, out
    assert "[FMI status=warning, category=logStatusDiscard] [lonely] fmi2DoStep: impossible geometry" in out, out


def test_libcosim_aborts_the_process_on_an_initialization_error(fmu_path):
    """The pitfall the README warns of: a bad parameter is an Error at initialization, and
    libcosim then aborts the whole process (SIGABRT), the coupler's reason printed first."""
    code, out = libcosim_alone(fmu_path, "bad", "coupler.length", -5.0)
    assert code == -6, (code, out)
    assert "[bad] fmi2EnterInitializationMode: coupler.length must be > 0" in out, out
    assert "step:" not in out, out
