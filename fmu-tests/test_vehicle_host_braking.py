"""scenarios/braking/vehicle_host.py, the braking train of the paper's Fig. 6 on four
LocomotiveSection instances, the Wagon host and four CouplerDraftGear instances: a short run
(the first 4 s: the brake ramp starts at 2 s) goes through without a discard, the couplers close
into buff as the sections brake and the whole train slows; the distribution over seeds (two
seeds, 14 s: through the onset and 2 s of full braking) has the keys of summary.json's contract,
its statistics are consistent, the DFC-E100 coupler angles past both thresholds on the
shoulder while the 13A one does not, and writing it keeps the reduced hosts' keys. The wagon
that follows the sections' track stands on section 4's rails: at the start exactly on its
probes, during the run within micrometres.

The run is a fresh interpreter: an in-process Dask scheduler of an earlier test (the studies')
reloads the scenario modules from its uploaded code archive, where build_hosts cannot read its
own sources."""

import json
import math
import subprocess
import sys

from conftest import ROOT

RUN = """
import json, sys
sys.path[:0] = [sys.argv[1] + "/scenarios", sys.argv[1] + "/scenarios/braking"]
import build_hosts, vehicle_host
build_hosts.build()
r = vehicle_host.simulate("DFC_E100", seed=2, t_end=4.0)
print(json.dumps({"discarded": r["discarded"], "max_buff_force_N": r["max_buff_force_N"],
                  "final_speed_mps": r["final_speed_mps"], "speed_mps": vehicle_host.reduced.SPEED_MPS}))
"""


def test_the_braking_train_runs_on_the_vehicle_host():
    out = subprocess.run([sys.executable, "-c", RUN, str(ROOT)], capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    r = json.loads(out.stdout.strip().splitlines()[-1])
    assert r["discarded"] is None, r["discarded"]
    assert r["max_buff_force_N"] > 50e3, r["max_buff_force_N"]
    assert r["final_speed_mps"] < r["speed_mps"] - 0.01, r["final_speed_mps"]


DISTRIBUTION = """
import json, sys
sys.path[:0] = [sys.argv[1] + "/scenarios", sys.argv[1] + "/scenarios/braking"]
import build_hosts, vehicle_host
build_hosts.build()
summary, runs = vehicle_host.distribution(seeds=[2, 3], workers=1, slow_ramp=False, t_end=14.0)
out = sys.argv[2]
with open(out + "/summary.json", "w") as f:
    json.dump({"DFC_E100": {"reduced": True}}, f)
vehicle_host.write_distribution(summary, runs, out_dir=out)
print(vehicle_host.format_distribution(summary))
"""


def test_the_distribution_over_seeds_has_the_contract_keys_and_consistent_physics(tmp_path):
    out = subprocess.run([sys.executable, "-c", DISTRIBUTION, str(ROOT), str(tmp_path)], capture_output=True,
                         text=True, cwd=ROOT, timeout=600)
    assert out.returncode == 0, out.stderr
    written = json.loads((tmp_path / "summary.json").read_text())
    assert written["DFC_E100"] == {"reduced": True}, "the reduced hosts' keys are kept"
    vh = written["vehicle_host"]
    runs = json.loads((tmp_path / "vehicle_host_runs.json").read_text())
    assert len(runs) == 6 and (tmp_path / "vehicle_host_onsets.png").stat().st_size > 1000
    for case in ("DFC_E100", "QKX100_13A", "QKX100_13A_wagon_on_track"):
        e = vh[case]
        assert e["seeds"] == 2 and e["discarded_runs"] == []
        for key in ("engaged_torque_Nm", "engaged_fraction", "mean_abs_torque_Nm", "angle_range_rad",
                    "max_friction_force_N", "max_buff_force_N"):
            s = e[key]
            if s is not None:
                assert s["min"] <= s["median"] <= s["max"], (case, key, s)
        assert set(e["onset_N"]) == {"0.5deg", "1deg"} and set(e["onset_slow_ramp_N"]) == {"0.5deg", "1deg"}
        # The paper's full braking: about 1200 kN on coupler 4.
        assert 1.0e6 < e["max_buff_force_N"]["median"] < 1.4e6, e["max_buff_force_N"]
    dfc, qkx, on_track = vh["DFC_E100"], vh["QKX100_13A"], vh["QKX100_13A_wagon_on_track"]
    for r in runs:
        if r["case"] == "DFC_E100":
            assert r["onset_N"]["0.5deg"] <= r["onset_N"]["1deg"], r["onset_N"]
            # Angled to the shoulder: past the free angle (3.5 deg), below the stop (19 deg).
            assert 3.5 < math.degrees(r["max_abs_angle_full_braking_rad"]) < 19.0, r
        else:
            assert r["onset_N"] == {"0.5deg": None, "1deg": None}, r["onset_N"]
    assert dfc["engaged_fraction"]["min"] > 0.5 and qkx["engaged_fraction"]["max"] == 0.0
    assert dfc["mean_abs_torque_Nm"]["max"] <= dfc["engaged_torque_Nm"]["max"] * (1 + 1e-12)
    assert qkx["max_friction_force_N"]["min"] > 0.0 and qkx["engaged_torque_Nm"] is None
    # On the sections' track the wagon's lateral position jumps by micrometres per step (its
    # track points are one step old), against millimetres of alignment.
    assert 0.0 < on_track["wagon_track_jump_max_m"]["max"] < 1e-5, on_track["wagon_track_jump_max_m"]
    assert "wagon_track_jump_max_m" not in qkx
    assert "440.5 kN" in out.stdout and "28.8 kN" in out.stdout


ON_TRACK = """
import json, math, sys
sys.path[:0] = [sys.argv[1] + "/scenarios", sys.argv[1] + "/scenarios/braking"]
import build_hosts, cosim, vehicle_host
build_hosts.build()
wagon = cosim.Instance(cosim.HOST_FMU_DIR / "Wagon.fmu", "wagon")
wagon.setup(0.0)
wagon.set({"x0": -40.0, "trackFromInputs": 1})
section = cosim.Instance(vehicle_host.SECTION_FMU, "section")
section.setup(0.0)
section.set({"initial.x": -20.0, "track.irregularityAmplitude": 1.0, "track.seed": 5.0,
             **vehicle_host.WagonAxles(wagon).probe_offsets(20.0)})
section.enter_init()
section.exit_init()
probes = section.get(vehicle_host.SECTION_PROBE_OUTPUTS)
wagon.enter_init()
wagon.slave.setReal(wagon.vrs(vehicle_host.WAGON_TRACK_INPUTS), probes)
wagon.exit_init()
lb, la = (float(wagon.variables[n].start) for n in ("bogieHalfBase", "axleHalfBase"))
print(json.dumps({"probes": probes, "wagon": wagon.get(["x", "y", "yaw", "vx", "vy", "wz"]), "lb": lb, "la": la,
                  "centre": vehicle_host.simulate("QKX100_13A", seed=2, t_end=0.5)["wagon_track_jump_max_m"]}))
"""


def test_the_wagon_stands_on_the_probes_of_the_section_ahead():
    out = subprocess.run([sys.executable, "-c", ON_TRACK, str(ROOT)], capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    r = json.loads(out.stdout.strip().splitlines()[-1])
    p = r["probes"]
    x, y, yaw, vx, vy, wz = r["wagon"]
    xs, ys, headings = p[0::3], p[1::3], p[2::3]
    lb, la = r["lb"], r["la"]
    # The probes sit under the wagon's axles, front to rear, on the section's irregular rails.
    axles = [x + lb + la, x + lb - la, x - lb + la, x - lb - la]
    assert max(abs(a - b) for a, b in zip(xs, axles)) < 1e-12, (xs, axles)
    assert max(abs(v) for v in ys) > 1e-4, ys
    # Each bogie the mean of its axles, the wagon their mean and the yaw of the line through them.
    front, rear = 0.5 * (ys[0] + ys[1]), 0.5 * (ys[2] + ys[3])
    assert abs(y - 0.5 * (front + rear)) < 1e-15, (y, ys)
    assert abs(yaw - math.asin((front - rear) / (2 * lb))) < 1e-15, (yaw, ys)
    # Moving along the track: the lateral velocity is the rails' slope times the speed.
    slope = sum(math.tan(h) for h in headings) / 4
    assert abs(vy - slope * vx) < 1e-15 and vx > 0, (vy, slope, vx)
    # The wagon on the centre line (the default) reports no track under it to jump.
    assert r["centre"] is None
