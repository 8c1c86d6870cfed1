"""The SSP packages of scenarios/ssp/build_ssp.py in the masters that read them: the project's
own (scenarios/ssp/run_ssp.py), libcosim (libcosimpy's from_ssp_file) and fmpy.ssp. Short
runs (the three-car example's 5 s, 3 s of the braking train); the 40 s braking train is
`bash scripts/build-ssp.sh --run`.

What is compared with what, and why the tolerances:
- the braking package in the project's Gauss-Seidel master against scenarios/braking/run.py
  (the reduced hosts' master, no SSP): identical, bit for bit; the package binds the same
  parameters and connects the same variables; the vehicle-host package against
  scenarios/braking/vehicle_host.py (the main job's master) to round-off (1e-12: the brake
  source's time is summed differently, an ulp);
- libcosim, fmpy.ssp and the FMU Manipulation Toolbox container (test_clients.py) against
  the project's master with the Jacobi exchange they all use: the same arithmetic, so equal
  to round-off (1e-6 of each output's largest value: libcosim counts time in integer
  nanoseconds and fmpy.ssp by adding the step, so the braking ramp sees times a few ulp
  apart; the stick-slip friction makes such differences grow, measured 1e-10);
- the three-car train with late-reporting carbodies (x = vx = 0 until their
  exitInitializationMode) in libcosim, fmpy.ssp and the project's master against the same
  train with carbodies that report at once: the couplers end their initialization with
  impossible inputs (a Warning), commit their state at the first step, and give the same
  numbers to round-off;
- Jacobi against Gauss-Seidel: the coupling scheme. Jacobi hands the couplers' loads to the
  bodies one step (1 ms) late, which shifts every slack closure and impact by about a step
  (pointwise differences are then as large as the force itself around those instants), but
  not the physics: the quasi-static forces after the braking ramp agree within 0.1 %, the
  peaks within 2 %, and in both the train's momentum changes by exactly the braking impulse.
"""

import sys
import zipfile

import numpy as np
import pytest

from conftest import ROOT

sys.path.insert(0, str(ROOT / "scenarios"))
sys.path.insert(0, str(ROOT / "scenarios" / "ssp"))

import build_ssp  # noqa: E402
import cosim  # noqa: E402
import run_ssp  # noqa: E402
from braking import run as braking  # noqa: E402
from braking import vehicle_host  # noqa: E402

ROUND_OFF = 1e-6
THREE_CAR_S = build_ssp.THREE_CAR_T_END_S
BRAKING_S = 3.0
STEP = build_ssp.STEP_S


@pytest.fixture(scope="module")
def packages(fmu_path, tmp_path_factory):
    return build_ssp.build(tmp_path_factory.mktemp("ssp"), fmu_path)


@pytest.fixture(scope="module")
def three_car(packages):
    return run_ssp.System(packages["three-car"])


@pytest.fixture(scope="module")
def late_three_car(packages):
    return run_ssp.System(packages["three-car-late-reporting"])


@pytest.fixture(scope="module")
def three_car_jacobi(three_car):
    return run_ssp.run_project(three_car, THREE_CAR_S, STEP, "jacobi")[0]


@pytest.fixture(scope="module")
def three_car_gauss_seidel(three_car):
    return run_ssp.run_project(three_car, THREE_CAR_S, STEP, "gauss-seidel")[0]


def assert_round_off_equal(got, ref, keys=None):
    for key in keys or ref:
        scale = max(float(np.max(np.abs(ref[key]))), 1e-12)
        diff = float(np.max(np.abs(got[key][: len(ref[key])] - ref[key])))
        assert diff <= ROUND_OFF * scale, (key, diff, scale)


def test_packages_hold_the_ssd_the_fmus_and_one_parameter_file_per_component(packages):
    assert set(packages) == ({f"braking-{c}" for c in braking.CASES} | {"three-car", "three-car-late-reporting"}
                             | {f"vehicle-braking-{c}" for c in vehicle_host.VEHICLE_CASES})
    for name, path in packages.items():
        system = run_ssp.System(path)  # fmpy.ssp validates the SSD and the .ssv files
        with zipfile.ZipFile(path) as z:
            names = set(z.namelist())
        assert "SystemStructure.ssd" in names
        for c in system.components:
            assert c.source in names
            assert f"resources/{c.name}.ssv" in names
            assert system.parameters[c.name], c.name
        assert system.step == STEP
        assert system.stop_time == (THREE_CAR_S if name.startswith("three-car") else 40.0)


def bound(system, component):
    c = next(c for c in system.components if c.name == component)
    return {p.name: (p.type, p.value) for b in c.parameterBindings for s in b.parameterValues for p in s.parameters}


def test_choices_are_bound_as_integer_codes(packages, fmu_path):
    def code(name, item):
        return ("Integer", str(cosim.choice(fmu_path, name, item)))

    three_car = run_ssp.System(packages["three-car"])
    assert bound(three_car, "coupler1")["a.system"] == code("a.system", "DFC_E100")
    assert bound(three_car, "coupler2")["b.system"] == code("b.system", "QKX100_13A")
    assert bound(three_car, "coupler2")["b.frictionModel"] == code("b.frictionModel", "StickSlip")
    shoulder = bound(run_ssp.System(packages["braking-DFC_E100_AsPrinted"]), "coupler4")
    assert shoulder["a.shoulderModel"] == shoulder["b.shoulderModel"] == code("a.shoulderModel", "AsPrinted")
    friction = bound(run_ssp.System(packages["braking-QKX100_13A_AsPrinted"]), "coupler1")
    assert friction["a.frictionModel"] == friction["b.frictionModel"] == code("a.frictionModel", "AsPrinted")
    assert friction["a.system"] == code("a.system", "QKX100_13A")
    # The hosts: slack-centred spacing C + L0 = 17.312 m, all at 60 km/h.
    wagon = bound(run_ssp.System(packages["braking-DFC_E100"]), "wagon")
    assert float(wagon["x0"][1]) == pytest.approx(-4 * 17.312) and float(wagon["v0"][1]) == pytest.approx(60 / 3.6)


def test_braking_package_is_the_main_jobs_system_bit_for_bit(packages, fmu_path):
    case = "QKX100_13A"
    system = run_ssp.System(packages[f"braking-{case}"])
    got, _ = run_ssp.run_project(system, BRAKING_S, STEP, "gauss-seidel")
    ref = braking.simulate(case, step=STEP, t_end=BRAKING_S, record_interval=STEP, coupler_fmu=fmu_path)
    # braking.simulate records at t_0 .. t_N, the SSP master after each step (t_1 .. t_N).
    for k in range(1, braking.N_CARBODIES + 1):
        for out in ("coupler.force", "a.angle", "a.frictionForce"):
            np.testing.assert_array_equal(got[(f"coupler{k}", out)],
                                          np.array(braking.column(ref, f"coupler{k}.{out}"))[:-1])
    for body in braking.body_names():
        np.testing.assert_array_equal(got[(body, "x")], np.array(braking.column(ref, f"{body}.x"))[1:])
    assert np.max(np.abs(got[("coupler4", "coupler.force")])) > 50e3, "the braking has begun"


@pytest.mark.parametrize("case", ["DFC_E100", "QKX100_13A_wagon_on_track"])
def test_the_vehicle_host_package_is_the_main_jobs_system(packages, fmu_path, case):
    """vehicle-braking-<case>.ssp (four LocomotiveSection, the Wagon, four couplers, the
    BrakeRamp source; in the variant section 4's track probes drive the wagon's track) in the
    project's Gauss-Seidel master against vehicle_host.simulate, the main job's master without
    SSP: equal to round-off (the ramp's time is (k h + h) + h/2 in the source, (k + 1) h + h/2
    in the main job's master: an ulp apart)."""
    system = run_ssp.System(packages[f"vehicle-braking-{case}"])
    got, _ = run_ssp.run_project(system, BRAKING_S + STEP, STEP, "gauss-seidel")
    ref = vehicle_host.simulate(case, seed=2, t_end=BRAKING_S, coupler_fmu=fmu_path)
    assert ref["discarded"] is None
    # simulate's maximum runs over t_0 .. t_N, the recorded forces over t_0 .. t_N as well.
    peak = float(np.max(got[("coupler4", "coupler.force")]))
    assert peak == pytest.approx(ref["max_buff_force_N"], rel=1e-12) and peak > 50e3
    assert float(got[("section1", "vx")][-1]) < vehicle_host.reduced.SPEED_MPS - 0.01, "the sections brake"
    # The wagon's coupler height is bound on coupler 4's side b (the Wagon is planar).
    assert float(bound(system, "coupler4")["b.z"][1]) > 0.5
    probes = {(src, out) for src, out, dst, _ in system.connections if dst == "wagon" and out.startswith("trackProbe")}
    assert len(probes) == (12 if case.endswith("wagon_on_track") else 0), probes


@pytest.mark.parametrize("case", ["DFC_E100", "QKX100_13A_wagon_on_track"])
def test_libcosim_and_fmpy_ssp_run_the_vehicle_host_package_as_the_jacobi_master(packages, case):
    system = run_ssp.System(packages[f"vehicle-braking-{case}"])
    ref, _ = run_ssp.run_project(system, BRAKING_S, STEP, "jacobi")
    assert_round_off_equal(run_ssp.run_libcosim(system, BRAKING_S)[0], ref)
    fmpy_ssp = run_ssp.simulate_fmpy_ssp(system, BRAKING_S, STEP)[0]
    if case.endswith("wagon_on_track"):
        # fmpy.ssp's first sample of coupler 4 holds the loads for the wagon's state before
        # the wagon had its track points (straight, y = 0: the coupler's angle 0); from the
        # next sample on every value is the Jacobi master's, so both initialized alike.
        assert fmpy_ssp[("coupler4", "a.angle")][0] == 0.0 != ref[("coupler4", "a.angle")][0]
        fmpy_ssp, ref = ({k: v[1:] for k, v in r.items()} for r in (fmpy_ssp, ref))
    assert_round_off_equal(fmpy_ssp, ref)
    assert np.max(ref[("coupler4", "coupler.force")]) > 50e3


def test_libcosim_runs_the_three_car_package_as_the_jacobi_master(three_car, three_car_jacobi):
    got, _ = run_ssp.run_libcosim(three_car, THREE_CAR_S)
    assert_round_off_equal(got, three_car_jacobi)
    assert np.max(got[("coupler1", "coupler.force")]) > 150e3


def test_libcosim_runs_the_braking_package_as_the_jacobi_master(packages):
    system = run_ssp.System(packages["braking-DFC_E100"])
    got, _ = run_ssp.run_libcosim(system, BRAKING_S)
    ref, _ = run_ssp.run_project(system, BRAKING_S, STEP, "jacobi")
    assert_round_off_equal(got, ref)


def test_libcosim_applies_the_bound_choices(three_car, fmu_path):
    """The Integer choices as libcosim set them from the parameter files (read back through
    its observer), and their effect: only coupler 2, the 13A/QKX-100 one, has a friction pair
    that carries a force. (libcosim's observers report calculated parameters as 0.0, so the
    preset values in effect are not readable there; their write-back safety is tested with
    FMU2Slave in test_masters.py.)"""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver

    ex = CosimExecution.from_ssp_file(str(three_car.ssp))
    observer = CosimObserver.create_last_value()
    ex.add_observer(observer)
    index = {s.name.decode(): s.index for s in ex.slave_infos()}
    refs = {c: {v.name.decode(): v.reference for v in ex.slave_variables(index[c])} for c in ("coupler1", "coupler2")}
    largest_friction = {"coupler1": 0.0, "coupler2": 0.0}
    for _ in range(int(round(3.0 / STEP))):
        assert ex.step()
        for c in largest_friction:
            f = observer.last_real_values(index[c], [refs[c]["a.frictionForce"]])[0]
            largest_friction[c] = max(largest_friction[c], abs(f))
    names = ["a.system", "b.system", "a.frictionModel", "b.frictionModel"]
    for k, case in enumerate(build_ssp.THREE_CAR_CASES):  # DFC_E100, then QKX100_13A; StickSlip
        c = f"coupler{k + 1}"
        items = braking.coupler_parameters(braking.CASES[case])
        codes = [cosim.choice(fmu_path, n, items[n]) for n in names]
        assert observer.last_integer_values(index[c], [refs[c][n] for n in names]) == codes, c
    assert largest_friction["coupler1"] == 0.0
    assert largest_friction["coupler2"] > 10e3


def test_late_reporting_carbodies_change_nothing_in_the_project_master(late_three_car, three_car_jacobi,
                                                                     three_car_gauss_seidel):
    assert bound(late_three_car, "car2")["lateReporting"] == ("Integer", "1")
    got, _ = run_ssp.run_project(late_three_car, THREE_CAR_S, STEP, "jacobi")
    assert_round_off_equal(got, three_car_jacobi)
    got, _ = run_ssp.run_project(late_three_car, THREE_CAR_S, STEP, "gauss-seidel")
    assert_round_off_equal(got, three_car_gauss_seidel)


def test_libcosim_runs_late_reporting_carbodies_to_the_end_with_the_same_forces(late_three_car, three_car_jacobi,
                                                                              capfd):
    got, _ = run_ssp.run_libcosim(late_three_car, THREE_CAR_S)
    assert_round_off_equal(got, three_car_jacobi)
    assert np.max(got[("coupler1", "coupler.force")]) > 150e3
    # The couplers said why their initialization ended with a warning (libcosim's log).
    printed = capfd.readouterr()
    text = printed.out + printed.err
    assert "[coupler1] fmi2ExitInitializationMode: impossible geometry" in text, text


def test_fmpy_ssp_runs_late_reporting_carbodies_as_the_jacobi_master(late_three_car, three_car_jacobi):
    stop = 3.0
    got, _ = run_ssp.simulate_fmpy_ssp(late_three_car, stop, STEP)
    n = int(round(stop / STEP))
    assert_round_off_equal(got, {k: v[:n] for k, v in three_car_jacobi.items()})


def test_fmpy_ssp_with_the_two_work_arounds_runs_as_the_jacobi_master(three_car, three_car_jacobi):
    stop = 3.0
    got, _ = run_ssp.simulate_fmpy_ssp(three_car, stop, STEP)
    n = int(round(stop / STEP))
    assert_round_off_equal(got, {k: v[:n] for k, v in three_car_jacobi.items()})


def test_fmpy_ssp_as_it_is_stops_in_the_first_step_and_says_why(three_car, capsys):
    """fmpy.ssp starts every connector at 0.0: in its first step each coupler gets both bodies
    at the origin. The coupler answers Discard, fmpy stops, and the reason, naming the
    instance, reaches fmpy's logger (printed) although logging is off. (Only the parameter
    work-around: fmpy.ssp applies no bound parameter by itself.)"""
    from fmpy.fmi1 import FMICallException

    with pytest.raises(FMICallException, match="discard"):
        run_ssp.simulate_fmpy_ssp(three_car, 0.01, STEP, prime_initial_values=False)
    printed = capsys.readouterr().out
    assert "[coupler1]" in printed and "impossible geometry" in printed, printed


def test_the_coupling_scheme_changes_timing_not_physics(three_car, three_car_jacobi, three_car_gauss_seidel):
    last_second = int(round(1.0 / STEP))
    for coupler in ("coupler1", "coupler2"):
        key = (coupler, "coupler.force")
        gs, ja = three_car_gauss_seidel[key], three_car_jacobi[key]
        assert np.mean(ja[-last_second:]) == pytest.approx(np.mean(gs[-last_second:]), rel=1e-3)
        assert np.max(ja) == pytest.approx(np.max(gs), rel=0.02)
    # Quasi-static, after the ramp: coupler k pushes the cars behind it at the train's
    # deceleration (the head car's braking over the three cars' 140 t each).
    decel = 4 * 75e3 / (3 * 140e3)
    for coupler, behind in (("coupler1", 2), ("coupler2", 1)):
        f = np.mean(three_car_gauss_seidel[(coupler, "coupler.force")][-last_second:])
        assert f == pytest.approx(behind * 140e3 * decel, rel=0.01)
    for result in (three_car_jacobi, three_car_gauss_seidel):
        momentum_change = sum(result[(car, "momentum")][-1] for car in ("car1", "car2", "car3")) - 3 * 140e3 * braking.SPEED_MPS
        # The head car's braking impulse over the run (its ramp 0.5-2.5 s, then full to 5 s),
        # and the tiny longitudinal impulse of the rail guidance forces: the couplers are
        # internal in both schemes (each coupler's two loads reach the cars in one step).
        impulse = result[("car1", "brakingImpulse")][-1]
        assert impulse == pytest.approx(300e3 * (1.0 + 2.5), rel=1e-9)
        guidance = sum(result[(car, "guidanceImpulse")][-1] for car in ("car1", "car2", "car3"))
        assert momentum_change == pytest.approx(guidance - impulse, rel=1e-9)
