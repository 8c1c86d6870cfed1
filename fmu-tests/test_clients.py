"""The packaged FMU in FMI clients written elsewhere, installed from PyPI (requirements.txt):
libcosim through libcosimpy's API, the FMU Manipulation Toolbox (`fmutool -check`, and a
container of the coupler and host FMUs) and fmpy's own container (fmpy.container_fmu, with
work-arounds for two of its bugs). fmpy's simulate_fmu and FMU2Slave are in test_fmu.py,
fmpy.ssp and libcosim's SSP loader in test_ssp.py.
"""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import ROOT

sys.path.insert(0, str(ROOT / "scenarios"))
sys.path.insert(0, str(ROOT / "scenarios" / "ssp"))

import build_hosts  # noqa: E402
import build_ssp  # noqa: E402
import cosim  # noqa: E402
import run_ssp  # noqa: E402
from impact import run as impact  # noqa: E402

BIN = Path(sys.executable).parent


def test_libcosim_by_api_reproduces_the_4kmh_impact(fmu_path):
    """An execution built by hand: the 100 t Mass host at 4 km/h into a stop (coupler side a,
    inputs left at their start values: a fixed body at the origin) through the 13A/QKX-100
    gear (b.system = Rigid), choices set as Integer initial values, 0.1 ms step. libcosim's
    exchange delays the load on the mass by one step (0.1 ms of a 0.1 s impact), so the
    figures must agree with the core's within the impact scenario's 1 %."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.WARNING)
    mass_fmu = build_hosts.build()["Mass"]
    step_ns = 100_000
    ex = CosimExecution.from_step_size(step_ns)
    coupler = ex.add_local_slave(CosimLocalSlave(str(fmu_path), "stop"))
    mass = ex.add_local_slave(CosimLocalSlave(str(mass_fmu), "mass"))
    assert coupler >= 0 and mass >= 0
    ref = {i: {v.name.decode(): v.reference for v in ex.slave_variables(i)} for i in (coupler, mass)}
    v0 = 4.0 / 3.6
    codes = [cosim.choice(fmu_path, "a.system", "QKX100_13A"), cosim.choice(fmu_path, "b.system", "Rigid")]
    half_gap = 0.5 * cosim.start(fmu_path, "coupler.gap")
    assert ex.integer_initial_value(coupler, ref[coupler]["a.system"], codes[0])
    assert ex.integer_initial_value(coupler, ref[coupler]["b.system"], codes[1])
    assert ex.real_initial_value(mass, ref[mass]["mass"], 100e3)
    assert ex.real_initial_value(mass, ref[mass]["x0"], -cosim.slack_centred_spacing(fmu_path))
    assert ex.real_initial_value(mass, ref[mass]["v0"], v0)
    for state in ("x", "vx"):
        ex.connect_real_variables(mass, ref[mass][state], coupler, ref[coupler][f"b.{state}"])
    ex.connect_real_variables(coupler, ref[coupler]["b.Fx"], mass, ref[mass]["Fx"])
    observer = CosimObserver.create_last_value()
    ex.add_observer(observer)
    watched = [ref[coupler][n] for n in ("coupler.force", "coupler.compression", "coupler.dissipatedEnergy")]
    peak_force = max_compression = 0.0
    for _ in range(10000):  # until the mass is back in the slack, as in scenarios/impact
        assert ex.step()
        force, compression, dissipated = observer.last_real_values(coupler, watched)
        peak_force = max(peak_force, force)
        max_compression = max(max_compression, compression)
        if max_compression > half_gap and compression < half_gap:
            break
    else:
        pytest.fail("the mass did not come back out of the gear")
    rebound = -observer.last_real_values(mass, [ref[mass]["vx"]])[0]
    expected = impact.EXPECTED_4KMH["QKX100_13A"]
    assert peak_force == pytest.approx(expected["peak_force_N"], rel=impact.TOLERANCE)
    assert max_compression - half_gap == pytest.approx(expected["max_travel_m"], rel=impact.TOLERANCE)
    assert rebound == pytest.approx(expected["rebound_speed_mps"], rel=impact.TOLERANCE)
    assert dissipated == pytest.approx(expected["absorbed_energy_J"], rel=impact.TOLERANCE)
    # The choices as libcosim set them, although it first writes back every start value (1).
    assert observer.last_integer_values(coupler, [ref[coupler]["a.system"], ref[coupler]["b.system"]]) == codes
    # And the 13A/QKX-100 gear is the one in effect: DFC-E100's would peak at 1763 kN.
    assert abs(peak_force - impact.EXPECTED_4KMH["DFC_E100"]["peak_force_N"]) > 0.05 * peak_force


def fmutool_check(fmu):
    res = subprocess.run([str(BIN / "fmutool"), "-input", str(fmu), "-check"], capture_output=True, text=True)
    return res.returncode, res.stdout + res.stderr


def test_fmutool_check_finds_no_error_in_the_coupler_fmu(fmu_path):
    code, out = fmutool_check(fmu_path)
    assert code == 0, out
    assert "compliant with FMI-2.0" in out, out
    assert "No semantic error" in out, out
    assert "ERROR" not in out, out


@pytest.fixture(scope="module", params=[False, True], ids=["reporting", "late-reporting"])
def container(request, fmu_path, tmp_path_factory):
    """The three-car example as an FMU Manipulation Toolbox container (fmucontainer, from the
    JSON description build_ssp.container_json writes); also with carbodies that report their
    states only after initialization (the couplers' initialization then ends with both bodies
    at the origin)."""
    workdir = tmp_path_factory.mktemp("container")
    train = build_ssp.three_car(Path(fmu_path), build_hosts.build(), late_reporting=request.param)
    for fmu in {c.fmu for c in train.components()}:
        shutil.copy(fmu, workdir / fmu.name)
    (workdir / f"{train.name}.json").write_text(json.dumps(build_ssp.container_json(train), indent=1))
    res = subprocess.run([str(BIN / "fmucontainer"), "-container", f"{train.name}.json", "-fmu-directory", "."],
                         cwd=workdir, capture_output=True, text=True)
    fmu = workdir / f"{train.name}.fmu"
    assert res.returncode == 0 and fmu.exists(), res.stdout + res.stderr
    return fmu


def test_fmutool_check_finds_no_error_in_the_container(container):
    code, out = fmutool_check(container)
    assert code == 0, out
    assert "No semantic error" in out, out


CONTAINER_STOP_S = 1.5


@pytest.fixture(scope="module")
def three_car_jacobi(fmu_path, tmp_path_factory):
    """The three-car package in the project's master with the Jacobi exchange."""
    packages = build_ssp.build(tmp_path_factory.mktemp("ssp"), fmu_path)
    system = run_ssp.System(packages["three-car"])
    return run_ssp.run_project(system, CONTAINER_STOP_S, build_ssp.STEP_S, "jacobi")[0]


def test_container_in_fmpy_runs_as_the_jacobi_master(container, three_car_jacobi):
    """fmpy's simulate_fmu on the container (1 ms steps) gives the project's Jacobi master's
    numbers to round-off: the container steps every FMU with the values of the previous step.
    Late-reporting carbodies change nothing."""
    from fmpy import simulate_fmu

    stop, ref = CONTAINER_STOP_S, three_car_jacobi
    keys = [("coupler1", "coupler.force"), ("coupler2", "coupler.force"), ("coupler2", "a.frictionForce"),
            ("car3", "x"), ("car2", "yaw")]
    res = simulate_fmu(str(container), stop_time=stop, step_size=build_ssp.STEP_S,
                       output_interval=build_ssp.STEP_S, output=[f"{c}.{o}" for c, o in keys])
    n = len(ref[keys[0]])
    for key in keys:
        got = np.asarray(res[f"{key[0]}.{key[1]}"][1 : n + 1])
        scale = float(np.max(np.abs(ref[key])))
        assert float(np.max(np.abs(got - ref[key]))) <= 1e-9 * scale, key
    assert np.max(ref[("coupler2", "coupler.force")]) > 100e3


def fmpy_impact_container(fmu_path, workdir):
    """fmpy's own container (fmpy.container_fmu) of the Mass host and the coupler, the 4 km/h
    impact with the 13A/QKX-100 gear; returns the .fmu as create_container_fmu writes it.

    Two bugs of fmpy 0.3.32's container_fmu, worked around here and in `fix_fmpy_container`:
    - create_container_fmu numbers the container's variables from 0, while its runtime keeps
      value reference 0 for time: unless the first variable is `time` (independent), every
      value reference is off by one (fmi2SetReal on the first input fails);
    - it writes the connections' type as the FMI 2 name "Real" where its runtime expects
      "Float64": such a container fails to instantiate (fixed in resources/container.json)."""
    from fmpy import read_model_description
    from fmpy.container_fmu.cli import create_container_fmu
    from fmpy.container_fmu.config import Component, Configuration, Connection
    from fmpy.model_description import CoSimulation, DefaultExperiment, ModelDescription, ModelVariable

    components, var = {}, {}
    for name, path in (("stop", Path(fmu_path)), ("mass", build_hosts.build()["Mass"])):
        md = read_model_description(str(path))
        components[name] = Component(name=name, filename=path, modelDescription=md)
        var[name] = {v.name: v for v in md.modelVariables}
    coupler, mass = components["stop"], components["mass"]

    def exposed(name, causality, start=None, kind="Real"):
        if causality == "parameter":
            return ModelVariable(type=kind, variability="fixed", causality=causality, initial="exact", name=name,
                                 start=start)
        return ModelVariable(type=kind, variability="continuous", causality=causality, initial="calculated", name=name)

    mapping = {
        exposed("x0", "parameter", repr(-cosim.slack_centred_spacing(fmu_path))): ("mass", "x0"),
        exposed("v0", "parameter", repr(4.0 / 3.6)): ("mass", "v0"),
        exposed("a.system", "parameter", str(cosim.choice(fmu_path, "a.system", "QKX100_13A")), "Integer"):
            ("stop", "a.system"),
        exposed("b.system", "parameter", str(cosim.choice(fmu_path, "b.system", "Rigid")), "Integer"):
            ("stop", "b.system"),
        exposed("force", "output"): ("stop", "coupler.force"),
        exposed("compression", "output"): ("stop", "coupler.compression"),
    }
    time_variable = ModelVariable(type="Real", variability="continuous", causality="independent", name="time")
    description = ModelDescription(
        fmiVersion="2.0", modelName="Impact", instantiationToken="{5e1f0a3c-3c0e-4a4e-9d6b-2a1c00000413}",
        defaultExperiment=DefaultExperiment(stopTime="0.3", stepSize="0.0001"),
        coSimulation=CoSimulation(fixedInternalStepSize=0.0001),
        modelVariables=[time_variable, *mapping])
    connections = [Connection(mass, [var["mass"][s]], coupler, [var["stop"][f"b.{s}"]]) for s in ("x", "vx")]
    connections.append(Connection(coupler, [var["stop"]["b.Fx"]], mass, [var["mass"]["Fx"]]))
    config = Configuration(
        parallelDoStep=False, modelDescription=description, components=[mass, coupler], connections=connections,
        variableMappings={v: [(components[c], var[c][n])] for v, (c, n) in mapping.items()})
    (workdir / "unzip").mkdir()
    out = workdir / "Impact.fmu"
    create_container_fmu(config, workdir / "unzip", out)
    return out


def fix_fmpy_container(fmu, out):
    """The container's connections with the runtime's type names (see fmpy_impact_container)."""
    import zipfile

    with zipfile.ZipFile(fmu) as z:
        entries = [(i, z.read(i.filename)) for i in z.infolist()]
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
        for info, data in entries:
            if info.filename == "resources/container.json":
                config = json.loads(data)
                for c in config["connections"]:
                    c["variableType"] = {"Real": "Float64", "Integer": "Int32"}.get(c["variableType"], c["variableType"])
                data = json.dumps(config, indent=1).encode()
            z.writestr(info, data)
    return out


def test_fmpy_container_with_the_work_arounds_reproduces_the_4kmh_impact(fmu_path, tmp_path):
    from fmpy import simulate_fmu

    written = fmpy_impact_container(fmu_path, tmp_path)
    with pytest.raises(Exception, match="instantiate"):
        simulate_fmu(str(written), stop_time=0.01)  # "Real" connections: the bug is still there
    fixed = fix_fmpy_container(written, tmp_path / "ImpactFixed.fmu")
    expected = impact.EXPECTED_4KMH
    half_gap = 0.5 * cosim.start(fmu_path, "coupler.gap")
    for start, gear in (({}, "QKX100_13A"), ({"a.system": cosim.choice(fmu_path, "a.system", "DFC_E100")}, "DFC_E100")):
        res = simulate_fmu(str(fixed), stop_time=0.3, output_interval=1e-4, output=["force", "compression"],
                           start_values=start)
        assert res["force"].max() == pytest.approx(expected[gear]["peak_force_N"], rel=impact.TOLERANCE), gear
        travel = res["compression"].max() - half_gap
        assert travel == pytest.approx(expected[gear]["max_travel_m"], rel=impact.TOLERANCE), gear
