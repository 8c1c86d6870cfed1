"""Studies on Dask (docs/studies.md): the smoke study on a LocalCluster through
scripts/study.sh, the same numbers on a cluster started with the `dask scheduler` /
`dask worker` commands, a worker killed mid-study, resume after an interruption, a failing
case recorded with its error, and the study-file checks."""

import csv
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import ROOT

sys.path.insert(0, str(ROOT / "scenarios"))

import build_hosts  # noqa: E402
from impact import run as impact  # noqa: E402
from study import results, runner, spec  # noqa: E402

PY = sys.executable
BIN = Path(PY).parent
# The smoke test runs scripts/study.sh as a user does; the others run the same runner without
# the FMU build step that the script does first (the session fixture checks the FMU is built).
STUDY_SH = ["bash", str(ROOT / "scripts" / "study.sh")]
STUDY = [PY, "-m", "study"]
STUDY_ENV = {**os.environ, "PYTHONPATH": str(ROOT / "scenarios")}


def _rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _study_file(tmp_path, name, body):
    path = tmp_path / f"{name}.toml"
    path.write_text(f'name = "{name}"\n' + body)
    return path


# Braking cases of a few seconds, long enough to be in flight when a worker is killed.
SHORT_BRAKING = """
scenario = "braking"
[fixed]
case = "DFC_E100"
t_end_s = 2.5
[grid]
irregularity_seed = [1, 2, 3, 4]
"""


@pytest.fixture(scope="module")
def smoke(fmu_path, tmp_path_factory):
    out = tmp_path_factory.mktemp("smoke")
    t0 = time.perf_counter()
    run = subprocess.run(STUDY_SH + [str(ROOT / "studies" / "smoke.toml"), "--out", str(out), "--workers", "2"],
                         capture_output=True, text=True, timeout=900)
    assert run.returncode == 0, run.stdout + run.stderr
    return out, run, time.perf_counter() - t0


def test_smoke_study_runs_every_case_on_a_local_cluster(smoke):
    out, run, wall = smoke
    study = spec.load(ROOT / "studies" / "smoke.toml")
    rows = _rows(out / "results.csv")
    assert sorted(r["case"] for r in rows) == sorted(c.id for c in study.cases())
    assert all(r["status"] == "ok" and r["error"] == "" for r in rows)
    assert all(r["worker"].startswith("tcp://") for r in rows)
    assert "Dask dashboard: http" in run.stdout
    # The wall time is reported, not asserted (speed is measured, never a timed test).
    print(f"smoke study: {len(rows)} cases in {wall:.1f} s wall")
    for y in study.plot_y:
        for x in study.plot_x:
            assert (out / "plots" / f"{y}_vs_{x}.png").stat().st_size > 1000


def test_smoke_numbers_equal_the_scenario_run_in_this_process(smoke, fmu_path):
    # The workers run the shipped copies of the FMUs and of the code: same numbers, bit for bit.
    out, _, _ = smoke
    build_hosts.build()
    study = spec.load(ROOT / "studies" / "smoke.toml")
    by_id = {r["case"]: r for r in _rows(out / "results.csv")}
    for case in study.cases()[:3]:
        s = case.settings
        m = impact.simulate(s["gear"], s["speed_kmh"], step=s["step_s"], mass_kg=s["mass_kg"],
                            coupler_fmu=fmu_path)["metrics"]
        for q in ("peak_force_N", "max_travel_m", "absorbed_energy_J"):
            assert float(by_id[case.id][q]) == m[q], (case.id, q)


def test_smoke_physics_is_monotone_in_speed(smoke):
    # Same gear and mass: a faster impact drives the gear further, with a higher peak force.
    out, _, _ = smoke
    rows = _rows(out / "results.csv")
    for gear in ("QKX100_13A", "DFC_E100"):
        for mass in {r["mass_kg"] for r in rows}:
            pts = sorted((float(r["speed_kmh"]), float(r["peak_force_N"]), float(r["max_travel_m"]))
                         for r in rows if r["gear"] == gear and r["mass_kg"] == mass)
            assert len(pts) == 2
            assert pts[1][1] > pts[0][1] and pts[1][2] > pts[0][2]


def test_a_cluster_started_by_hand_gives_the_same_numbers(smoke, tmp_path):
    out_local, _, _ = smoke
    # Scheduler and workers as a user starts them, from the project's venv, in a folder that
    # holds neither the project nor its FMUs: the tasks must bring everything.
    cwd = tmp_path / "elsewhere"
    cwd.mkdir()
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    sched_file = tmp_path / "scheduler.json"
    procs = [subprocess.Popen([str(BIN / "dask"), "scheduler", "--port", "0", "--dashboard-address", ":0",
                               "--scheduler-file", str(sched_file)], cwd=cwd, env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)]
    try:
        deadline = time.time() + 60
        while not sched_file.exists() and time.time() < deadline:
            time.sleep(0.2)
        import json

        address = json.loads(sched_file.read_text())["address"]
        procs.append(subprocess.Popen([str(BIN / "dask"), "worker", address, "--nworkers", "2", "--nthreads", "1"],
                                      cwd=cwd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                      start_new_session=True))
        out = tmp_path / "cluster"
        run = subprocess.run(STUDY + [str(ROOT / "studies" / "smoke.toml"), "--scheduler", address,
                                         "--out", str(out), "--no-plots"], capture_output=True, text=True, timeout=900, env=STUDY_ENV)
        assert run.returncode == 0, run.stdout + run.stderr
    finally:
        for p in procs:
            os.killpg(p.pid, signal.SIGTERM)
        for p in procs:
            p.wait(timeout=30)
    local = {r["case"]: r for r in _rows(out_local / "results.csv")}
    remote = {r["case"]: r for r in _rows(out / "results.csv")}
    assert local.keys() == remote.keys()
    for case, r in remote.items():
        for q in impact.METRICS:
            assert r[q] == local[case][q], (case, q)


def test_a_worker_killed_mid_study_costs_no_case(fmu_path, tmp_path):
    from distributed import Client, LocalCluster

    study = spec.load(_study_file(tmp_path, "killed", SHORT_BRAKING))
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster, \
            Client(cluster) as client:
        killed = []

        def kill_a_busy_worker(n_written):
            if killed:
                return
            busy = [w for w, keys in client.processing().items() if keys]
            assert busy, "no task in flight to lose"
            pid = client.run(os.getpid, workers=[busy[0]])[busy[0]]
            os.kill(pid, signal.SIGKILL)
            killed.append(busy[0])

        written, skipped = runner.run_study(study, tmp_path / "out", client, on_result=kill_a_busy_worker)
        assert killed
    rows = _rows(tmp_path / "out" / "results.csv")
    assert (written, skipped) == (4, 0)
    assert sorted(r["case"] for r in rows) == sorted(c.id for c in study.cases())
    assert all(r["status"] == "ok" for r in rows), rows
    # The killed worker's case ran again elsewhere.
    assert any(r["worker"] != killed[0] for r in rows)


def test_resume_after_an_interruption_recomputes_nothing(fmu_path, tmp_path):
    path = _study_file(tmp_path, "resumed", SHORT_BRAKING.replace("[1, 2, 3, 4]", "[1, 2, 3, 4, 5]"))
    out = tmp_path / "out"
    csv_path = out / "results.csv"
    first = subprocess.Popen(STUDY + [str(path), "--out", str(out), "--workers", "1", "--no-plots"],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
                             env=STUDY_ENV)
    try:
        deadline = time.time() + 240
        while time.time() < deadline and first.poll() is None:
            if csv_path.exists() and len(results.read(csv_path)[0]) >= 2:
                break
            time.sleep(0.1)
        assert first.poll() is None, "the study ended before it could be interrupted"
    finally:
        os.killpg(first.pid, signal.SIGKILL)  # the runner and its cluster, as a crash would
        first.wait(timeout=30)
    before, _ = results.read(csv_path)
    assert 2 <= len(before) < 5
    run = subprocess.run(STUDY + [str(path), "--out", str(out), "--resume", "--workers", "2", "--no-plots"],
                         capture_output=True, text=True, timeout=900, env=STUDY_ENV)
    assert run.returncode == 0, run.stdout + run.stderr
    assert f"{5 - len(before)} cases run, {len(before)} already done" in run.stdout
    after, _ = results.read(csv_path)
    assert after[: len(before)] == before  # finished rows kept as they were (wall_s and worker too)
    assert sorted(r["case"] for r in after) == sorted(c.id for c in spec.load(path).cases())


def test_a_failing_case_is_recorded_and_the_others_go_on(fmu_path, tmp_path):
    path = _study_file(tmp_path, "failing", """
scenario = "impact"
[grid]
gear = ["QKX100_13A"]
"coupler.gap" = [0.010, -0.010, 0.012]
""")
    out = tmp_path / "out"
    run = subprocess.run(STUDY + [str(path), "--out", str(out), "--workers", "2", "--no-plots"],
                         capture_output=True, text=True, timeout=900, env=STUDY_ENV)
    assert run.returncode == 1, run.stdout + run.stderr  # failures are reported by the exit code
    rows = {r["coupler.gap"]: r for r in _rows(out / "results.csv")}
    assert rows["-0.01"]["status"] == "failed"
    assert "coupler.gap" in rows["-0.01"]["error"] or "gap" in rows["-0.01"]["error"]
    assert rows["-0.01"]["peak_force_N"] == ""
    for gap in ("0.01", "0.012"):
        assert rows[gap]["status"] == "ok" and float(rows[gap]["peak_force_N"]) > 1e6
    assert "1 failed" in run.stdout


@pytest.mark.parametrize("body, message", [
    ('scenario = "impact"\nbogus = 1\n', "unknown keys ['bogus']"),
    ('scenario = "nothing"\n', "scenario 'nothing' is not one of"),
    ('scenario = "impact"\n[grid]\nspeed = [1.0]\n', "`speed` is not a setting of scenario 'impact'"),
    ('scenario = "impact"\n[grid]\nspeed_kmh = []\n', "needs a non-empty list"),
    ('scenario = "impact"\n[random]\nseed = 1\nsamples = 2\n[random.params]\nmass_kg = { kind = "normal" }\n',
     "needs kind = one of"),
    ('scenario = "impact"\n[fixed]\ngear = "Rigid"\n', "is not one of DFC_E100, QKX100_13A"),
    ('scenario = "impact"\n[fixed]\nspeed_kmh = 4.0\n[grid]\nspeed_kmh = [1.0]\n', "given more than once"),
])
def test_bad_study_files_are_refused_with_the_reason(tmp_path, body, message):
    path = _study_file(tmp_path, "bad", body)
    with pytest.raises(spec.StudyError, match=None) as e:
        spec.load(path)
    assert message in str(e.value) and str(path) in str(e.value)


def test_the_expansion_is_deterministic(tmp_path):
    body = ('scenario = "impact"\n[grid]\nspeed_kmh = [2.0, 4.0]\n[random]\nseed = 3\nsamples = 3\n'
            '[random.params]\nmass_kg = { kind = "uniform", low = 1e4, high = 2e4 }\n')
    a = spec.load(_study_file(tmp_path, "det", body)).cases()
    b = spec.load(_study_file(tmp_path, "det", body)).cases()
    assert a == b and len(a) == 6 and len({c.id for c in a}) == 6
    masses = [c.params["mass_kg"] for c in a]
    assert masses[:3] == masses[3:]  # each grid point gets the same samples
    assert all(1e4 <= m <= 2e4 for m in masses) and len(set(masses)) == 3


def test_several_grids_add_up_one_factor_at_a_time(tmp_path):
    body = ('scenario = "impact"\n[fixed]\ngear = "DFC_E100"\n[[grid]]\nspeed_kmh = [2.0, 3.0]\n'
            '[[grid]]\nmass_kg = [5e4, 8e4, 9e4]\n')
    study = spec.load(_study_file(tmp_path, "oat", body))
    params = [c.params for c in study.cases()]
    assert params == [{"speed_kmh": 2.0}, {"speed_kmh": 3.0}, {"mass_kg": 5e4}, {"mass_kg": 8e4}, {"mass_kg": 9e4}]
    assert study.swept == ["speed_kmh", "mass_kg"]
    # The other factors stay at the fixed settings and the scenario's defaults.
    assert all(c.settings["gear"] == "DFC_E100" for c in study.cases())


def test_every_shipped_study_file_loads():
    files = sorted((ROOT / "studies").glob("*.toml"))
    assert len(files) >= 5
    for path in files:
        study = spec.load(path)
        assert study.cases(), path


def test_the_braking_train_on_the_vehicle_host_runs_as_a_study(fmu_path, tmp_path):
    """The vehicle_braking scenario (the LocomotiveSection FMU shipped to the workers): two
    seeds of the first 4 s, each row ok with the train in buff, the two tracks different."""
    path = _study_file(tmp_path, "vehicle", """
scenario = "vehicle_braking"
[fixed]
t_end_s = 4.0
[grid]
seed = [2, 3]
""")
    out = tmp_path / "out"
    run = subprocess.run(STUDY + [str(path), "--out", str(out), "--workers", "2", "--no-plots"],
                         capture_output=True, text=True, timeout=900, env=STUDY_ENV)
    assert run.returncode == 0, run.stdout + run.stderr
    rows = {r["seed"]: r for r in _rows(out / "results.csv")}
    assert set(rows) == {"2", "3"} and all(r["status"] == "ok" for r in rows.values()), rows
    forces = [float(r["max_buff_force_N"]) for r in rows.values()]
    assert all(f > 50e3 for f in forces) and forces[0] != forces[1], forces
    assert all(float(r["final_speed_mps"]) < 60 / 3.6 for r in rows.values())
