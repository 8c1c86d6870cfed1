"""The braking train of the paper's Fig. 6 through the packaged CouplerDraftGear.fmu.

Four Carbody host FMUs (two 8-axle locomotives, head end), then the 20 000 t Wagon, with four
CouplerDraftGear instances between them (coupler k joins body k-1, its side a, to body k, its
side b; coupler 4 joins the last carbody to the wagon). 60 km/h, straight level track with
the lateral alignment irregularity of the Carbody hosts, couplers slack-centred at t = 0,
dynamic braking of the locomotives ramped from t = 2 s to full at t = 12 s.

    .venv/bin/python scenarios/braking/run.py [--cases ...] [--step 1e-3] [--t-end 40]

Writes target/results/braking/<case>.csv and .png and summary.json and prints the table;
scenarios/main.py runs this together with the convergence check and the impact.

Coupling scheme (one communication step t_n -> t_n + h, see scenarios/README.md): the hosts'
outputs are their states (no direct feedthrough), the couplers' outputs depend directly on
their inputs. In Gauss-Seidel order along that dependency graph: (1) every coupler gets the
two body states at t_n and returns its loads at t_n (same instant, no delay); (2) each
coupler's doStep commits its friction states and integrates its dissipated energy with those
inputs held; (3) every host gets its coupler loads at t_n and does its step (semi-implicit
Euler, loads held), giving the states at t_n + h. No iteration is needed: the only loop,
host -> coupler -> host, is broken by the hosts' state outputs. Each coupler's two loads go
to the two bodies in the same step, so action equals reaction exactly and the couplers
cannot change the train's momentum.
"""

import argparse
import json
import math
import multiprocessing
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

import cosim  # noqa: E402
import plotting  # noqa: E402

RESULTS = cosim.RESULTS / "braking"

SPEED_MPS = 60.0 / 3.6
FULL_BRAKING_FROM_S = 12.0
ONSET_ANGLE_RAD = math.radians(1.0)
ONSET_FORCE_N = 200e3
N_CARBODIES = 4

# The paper's four cases, then the paper's mechanism (docs/model.md §3.1, §3.3, §4.3) on the
# same train: the four with the followers, and the DFC-E100 with the ThroughGear shoulder and
# the 13A with the ElasticSlip friction pair, with fixed pivots and with the followers.
PAPER_CASES = {
    "DFC_E100": {"system": "DFC_E100", "shoulderModel": "Continuous", "frictionModel": "StickSlip"},
    "DFC_E100_AsPrinted": {"system": "DFC_E100", "shoulderModel": "AsPrinted", "frictionModel": "StickSlip"},
    "QKX100_13A": {"system": "QKX100_13A", "shoulderModel": "Continuous", "frictionModel": "StickSlip"},
    "QKX100_13A_AsPrinted": {"system": "QKX100_13A", "shoulderModel": "Continuous", "frictionModel": "AsPrinted"},
}
MECHANISM_CASES = {
    "DFC_E100_ThroughGear": {**PAPER_CASES["DFC_E100"], "shoulderModel": "ThroughGear"},
    "QKX100_13A_ElasticSlip": {**PAPER_CASES["QKX100_13A"], "frictionModel": "ElasticSlip"},
}
CASES = {name: {**cfg, "kinematics": "FixedPivots"} for name, cfg in {**PAPER_CASES, **MECHANISM_CASES}.items()}
CASES.update(
    {f"{name}_Followers": {**cfg, "kinematics": "Followers"} for name, cfg in {**PAPER_CASES, **MECHANISM_CASES}.items()}
)

SUMMARY_KEYS = [
    "coupler4_max_buff_force_N",
    "angling_onset_force_N",
    "max_abs_angle_full_braking_rad",
    "angle_range_full_braking_rad",
    "mean_abs_align_torque_full_braking_Nm",
    "max_friction_force_N",
    # Side b of coupler 4 (the wagon's side).
    "b_max_abs_angle_full_braking_rad",
    "b_max_friction_force_N",
]

# The paper's values (Xu et al. 2012, section 5) for each row; None where it gives none.
_PAPER_DFC = {
    "coupler4_max_buff_force_N": 1200e3,  # "under bearing a longitudinal buff force of 1 200 kN"
    "angling_onset_force_N": 440.5e3,  # simulation (field test 460 kN, theory 410.97 kN)
    "max_abs_angle_full_braking_rad": math.radians(3.5),  # "confined at the neighbourhood of 3.5 deg"
    "angle_range_full_braking_rad": None,
    "mean_abs_align_torque_full_braking_Nm": 120e3,  # "dynamically stable at around 120 kN m"
    "max_friction_force_N": None,  # no friction pair
    "b_max_abs_angle_full_braking_rad": None,
    "b_max_friction_force_N": None,
}
_PAPER_13A = {
    "coupler4_max_buff_force_N": None,  # Fig. 10 gives no number
    "angling_onset_force_N": None,  # "no distinct coupler angling": never
    "max_abs_angle_full_braking_rad": math.radians(0.05),  # "fluctuates between 0.04 and -0.05 deg"
    "angle_range_full_braking_rad": math.radians(0.09),
    "mean_abs_align_torque_full_braking_Nm": None,
    "max_friction_force_N": 28.8e3,  # "the maximum friction force reaches 28.8 kN"
    "b_max_abs_angle_full_braking_rad": None,  # the paper reports the locomotive side only
    "b_max_friction_force_N": None,
}
PAPER = {case: _PAPER_DFC if cfg["system"] == "DFC_E100" else _PAPER_13A for case, cfg in CASES.items()}
PAPER_STABILISING_ABILITY_N = 410.97e3

# Recorded per coupler (at the record interval); the loads are taken every step.
COUPLER_LOADS = ["a.Fx", "a.Fy", "a.Mz", "b.Fx", "b.Fy", "b.Mz", "coupler.force"]
COUPLER4_EVERY_STEP = ["a.angle", "a.alignTorque", "a.frictionForce", "b.angle", "b.frictionForce"]
COUPLER_RECORD = [
    "coupler.force",
    "coupler.compression",
    "coupler.compressionRate",
    "a.angle",
    "b.angle",
    "a.alignTorque",
    "b.alignTorque",
    "a.frictionForce",
    "b.frictionForce",
    "a.gearTravel",
    "b.gearTravel",
    "coupler.dissipatedEnergy",
]
BODY_STATE = ["x", "y", "yaw", "vx", "vy", "wz"]
HOST_ENERGY = [
    "kineticEnergy",
    "storedEnergy",
    "dissipatedEnergy",
    "brakingWork",
    "brakingImpulse",
    "momentum",
    "brakingForce",
    "guidanceImpulse",
]
CARBODY_RECORD = ["frontBogie.y", "rearBogie.y", "frontBogie.secondaryDeflection",
                  "rearBogie.secondaryDeflection"]


def stabilising_ability_theory_n():
    """The core's carbody-stabilising-coupler ability, StabilityInputs::paper()
    .stabilising_ability_n() in src/physics/stability.rs (corrected Eq. 7), computed by the
    Rust core itself through examples/stability.rs."""
    root = Path(__file__).resolve().parents[2]
    out = subprocess.run(["cargo", "run", "--quiet", "--release", "--example", "stability"], cwd=root,
                          capture_output=True, text=True, check=True).stdout
    return json.loads(out)["stabilising_ability_N"]


def body_names():
    return [f"carbody{i + 1}" for i in range(N_CARBODIES)] + ["wagon"]


def host_model(body):
    """The host FMU (scenarios/build_hosts.py) of a body."""
    return "Wagon" if body == "wagon" else "Carbody"


def host_parameters(i, t_end, spacing, irregularity_rms=0.003):
    """Parameters of body i (0 = the head carbody, N_CARBODIES = the wagon): slack-centred
    spacing x_i = -i (C + L0), `spacing` = C + L0 (cosim.slack_centred_spacing), all at the
    train speed; the track long enough."""
    params = {"x0": -i * spacing, "v0": SPEED_MPS}
    # The wagon rides the same track as the carbodies.
    params["irregularityRms"] = irregularity_rms
    params["trackEnd"] = max(1000.0, SPEED_MPS * t_end + 100.0)
    return params


def coupler_parameters(cfg):
    """The coupler FMU's choices for one case, the same on both sides, by item name
    (cosim.Instance.set and scenarios/ssp write the codes the FMU declares); a choice the case
    does not name keeps the FMU's default."""
    params = {}
    for side in "ab":
        for choice in ("system", "shoulderModel", "frictionModel"):
            if choice in cfg:
                params[f"{side}.{choice}"] = cfg[choice]
    if "kinematics" in cfg:
        params["coupler.kinematics"] = cfg["kinematics"]
    return params


def simulate(case, step=1e-3, t_end=40.0, record_interval=0.01, coupler_fmu=None, irregularity_rms=0.003,
             host_dir=None, carbody_params=None, wagon_params=None, coupler_params=None):
    """Runs one case; returns a dict of recorded channels (lists), the summary and checks.
    `carbody_params` and `wagon_params` override Carbody and Wagon parameters, `coupler_params`
    the couplers' parameters (by FMU variable name), for studies; the scenario uses the
    defaults."""
    cfg = CASES[case]
    coupler_fmu = cosim.require_coupler_fmu(coupler_fmu)
    host_dir = Path(host_dir or cosim.HOST_FMU_DIR)
    n_steps = int(round(t_end / step))
    record_every = max(1, int(round(record_interval / step)))
    if abs(n_steps * step - t_end) > 1e-9 * t_end:
        raise ValueError("t_end must be a multiple of the step")

    names = body_names()
    spacing = cosim.slack_centred_spacing(coupler_fmu)
    hosts = []
    for i, name in enumerate(names):
        inst = cosim.Instance(host_dir / f"{host_model(name)}.fmu", name)
        inst.setup(0.0)
        params = host_parameters(i, t_end, spacing, irregularity_rms)
        params.update((wagon_params if name == "wagon" else carbody_params) or {})
        inst.set(params)
        inst.enter_init()
        inst.exit_init()
        hosts.append(inst)

    # Each host's in-plane state outputs; the constant ones are connected once.
    state_vrs = []
    state_fill = []
    for h in hosts:
        vrs = []
        fill = []
        for j, n in enumerate(BODY_STATE):
            if h.is_constant(n):
                fill.append((j, h.start(n)))
            else:
                vrs.append((j, h.vr(n)))
        state_vrs.append(vrs)
        state_fill.append(fill)

    def read_state(k):
        h = hosts[k]
        vals = h.slave.getReal([vr for _, vr in state_vrs[k]])
        s = [0.0] * 6
        for (j, _), v in zip(state_vrs[k], vals):
            s[j] = v
        for j, v in state_fill[k]:
            s[j] = v
        return s

    states = [read_state(k) for k in range(len(hosts))]

    couplers = []
    for k in range(N_CARBODIES):
        c = cosim.Instance(coupler_fmu, f"coupler{k + 1}")
        c.setup(0.0)
        c.set({**coupler_parameters(cfg), **(coupler_params or {})})
        c.enter_init()
        c.slave.setReal(c.vrs([f"a.{n}" for n in BODY_STATE] + [f"b.{n}" for n in BODY_STATE]),
                        states[k] + states[k + 1])
        c.exit_init()
        couplers.append(c)

    c_in = [c.vrs([f"a.{n}" for n in BODY_STATE] + [f"b.{n}" for n in BODY_STATE]) for c in couplers]
    c_out = [c.vrs(COUPLER_LOADS) for c in couplers]
    c_out[-1] = c_out[-1] + couplers[-1].vrs(COUPLER4_EVERY_STEP)
    c_rec = [c.vrs(COUPLER_RECORD) for c in couplers]
    h_in = []
    for i, h in enumerate(hosts):
        names_in = []
        if i > 0:
            names_in += ["front.Fx", "front.Fy", "front.Mz"]
        if i < N_CARBODIES:
            names_in += ["rear.Fx", "rear.Fy", "rear.Mz"]
        h_in.append(h.vrs(names_in))
    h_rec = [h.vrs(HOST_ENERGY + (CARBODY_RECORD if i < N_CARBODIES else [])) for i, h in enumerate(hosts)]

    # Recorded channels.
    columns = ["time"]
    for k in range(N_CARBODIES):
        columns += [f"coupler{k + 1}.{n}" for n in COUPLER_RECORD]
    for i, name in enumerate(names):
        columns += [f"{name}.{n}" for n in BODY_STATE] + [f"{name}.{n}" for n in HOST_ENERGY]
        if i < N_CARBODIES:
            columns += [f"{name}.{n}" for n in CARBODY_RECORD]
    rows = []

    # Per-step statistics of coupler 4 (the summary) and the action-reaction residuals.
    max_force = -math.inf
    onset = None
    max_abs_angle = 0.0
    angle_min = math.inf
    angle_max = -math.inf
    torque_sum = 0.0
    torque_n = 0
    max_friction = 0.0
    max_abs_angle_b = 0.0
    max_friction_b = 0.0
    max_force_residual = 0.0
    max_moment_residual = 0.0
    max_abs_force = 0.0

    slaves_c = [c.slave for c in couplers]
    slaves_h = [h.slave for h in hosts]
    n_c = N_CARBODIES
    n_h = len(hosts)
    last = n_c - 1
    wall0 = time.perf_counter()
    loads = [None] * n_c
    for n in range(n_steps + 1):
        t = n * step
        record = n % record_every == 0 or n == n_steps
        row = [t] if record else None
        for k in range(n_c):
            sc = slaves_c[k]
            sa = states[k]
            sb = states[k + 1]
            sc.setReal(c_in[k], sa + sb)
            out = sc.getReal(c_out[k])
            loads[k] = out
            # Action and reaction: forces opposite, moments about a common point cancel.
            fr = abs(out[0] + out[3]) + abs(out[1] + out[4])
            mr = abs(out[2] + out[5] + (sa[0] - sb[0]) * out[1] - (sa[1] - sb[1]) * out[0])
            if fr > max_force_residual:
                max_force_residual = fr
            if mr > max_moment_residual:
                max_moment_residual = mr
            if abs(out[6]) > max_abs_force:
                max_abs_force = abs(out[6])
            if record:
                row += sc.getReal(c_rec[k])
        f4, angle, torque, friction = loads[last][6], loads[last][7], loads[last][8], loads[last][9]
        angle_b, friction_b = loads[last][10], loads[last][11]
        if f4 > max_force:
            max_force = f4
        if onset is None and abs(angle) > ONSET_ANGLE_RAD and f4 > ONSET_FORCE_N:
            onset = f4
        if t >= FULL_BRAKING_FROM_S - 1e-12:
            a = abs(angle)
            if a > max_abs_angle:
                max_abs_angle = a
            if angle < angle_min:
                angle_min = angle
            if angle > angle_max:
                angle_max = angle
            torque_sum += abs(torque)
            torque_n += 1
            if abs(angle_b) > max_abs_angle_b:
                max_abs_angle_b = abs(angle_b)
        if abs(friction) > max_friction:
            max_friction = abs(friction)
        if abs(friction_b) > max_friction_b:
            max_friction_b = abs(friction_b)
        if record:
            for i in range(n_h):
                row += states[i]
                row += slaves_h[i].getReal(h_rec[i])
            rows.append(row)
        if n == n_steps:
            break
        for k in range(n_c):
            slaves_c[k].doStep(t, step)
        # Host inputs: the loads of coupler k-1 (side b) and coupler k (side a).
        slaves_h[0].setReal(h_in[0], loads[0][0:3])
        for i in range(1, n_c):
            slaves_h[i].setReal(h_in[i], loads[i - 1][3:6] + loads[i][0:3])
        slaves_h[n_c].setReal(h_in[n_c], loads[n_c - 1][3:6])
        for i in range(n_h):
            slaves_h[i].doStep(t, step)
            states[i] = read_state(i)
    wall = time.perf_counter() - wall0

    for inst in couplers + hosts:
        inst.free()

    summary = {
        "coupler4_max_buff_force_N": max_force,
        "angling_onset_force_N": onset,
        "max_abs_angle_full_braking_rad": max_abs_angle,
        "angle_range_full_braking_rad": angle_max - angle_min,
        "mean_abs_align_torque_full_braking_Nm": torque_sum / torque_n if torque_n else None,
        "max_friction_force_N": max_friction,
        "b_max_abs_angle_full_braking_rad": max_abs_angle_b,
        "b_max_friction_force_N": max_friction_b,
    }
    return {
        "case": case,
        "config": cfg,
        "step": step,
        "t_end": t_end,
        "columns": columns,
        "rows": rows,
        "summary": summary,
        "checks": {
            "max_force_residual_N": max_force_residual,
            "max_moment_residual_Nm": max_moment_residual,
            "max_abs_coupler_force_N": max_abs_force,
        },
        "wall_s": wall,
        "steps": n_steps,
    }


def column(result, name):
    i = result["columns"].index(name)
    return [r[i] for r in result["rows"]]


def _gear_table(system):
    """(travel [m], loading [N], unloading [N], k_r, k_pre) of one gear, from the preset file
    the FMU embeds (resources/presets/<system>.json)."""
    d = json.loads((cosim.ROOT / "resources" / "presets" / f"{system}.json").read_text())["draftGear"]
    return (
        [v * 1e-3 for v in d["travel_mm"]],
        [v * 1e3 for v in d["loading_kN"]],
        [v * 1e3 for v in d["unloading_kN"]],
        d["rigidImpactStiffness_N_per_m"],
        d["preloadRampStiffness_N_per_m"],
    )


def gear_elastic_energy(system, travel):
    """Energy stored in one gear at its travel beyond the slack [J]: the integral of the mean
    curve (U + L)/2 of docs/model.md §2.1 (the hysteresis band is the dissipative part,
    counted in coupler.dissipatedEnergy). From the gear's own travel (a.gearTravel,
    b.gearTravel), so the ThroughGear bumps' share of the compression is included."""
    import numpy as np

    travel_m, u, l, kr, kpre = _gear_table(system)
    s_end = abs(travel)
    if s_end <= 0.0:
        return 0.0
    s = np.linspace(0.0, s_end, 20001)
    smax = travel_m[-1]
    us = np.where(s <= smax, np.interp(s, travel_m, u), u[-1] + kr * (s - smax))
    ls = np.where(s <= smax, np.interp(s, travel_m, l), np.minimum(us, l[-1] + 2.0 * kr * (s - smax)))
    mean = 0.5 * (np.minimum(kpre * s, us) + np.minimum(kpre * s, ls))
    return float(np.sum(0.5 * (mean[1:] + mean[:-1]) * np.diff(s)))


def bookkeeping(result):
    """Momentum and energy balance of the whole train between the first and the last record.

    momentum: change of the train's momentum against the braking impulse (and the tiny
    longitudinal impulse of the rail guidance forces); energy: kinetic energy lost against
    braking work + coupler.dissipatedEnergy + host damper and creep losses + change of the
    stored energy (host springs and the draft gears' elastic energy)."""
    first, last = result["rows"][0], result["rows"][-1]
    idx = {n: i for i, n in enumerate(result["columns"])}

    def total(name, row):
        return sum(row[idx[f"{b}.{name}"]] for b in body_names() if f"{b}.{name}" in idx)

    def delta(name):
        return total(name, last) - total(name, first)

    system = result["config"]["system"]
    gear_stored = [
        sum(
            gear_elastic_energy(system, row[idx[f"coupler{k + 1}.{side}.gearTravel"]])
            for k in range(N_CARBODIES)
            for side in "ab"
        )
        for row in (first, last)
    ]
    coupler_dissipated = sum(
        last[idx[f"coupler{k + 1}.coupler.dissipatedEnergy"]] - first[idx[f"coupler{k + 1}.coupler.dissipatedEnergy"]]
        for k in range(N_CARBODIES)
    )
    braking_impulse = delta("brakingImpulse")
    guidance_impulse = delta("guidanceImpulse")
    momentum_change = delta("momentum")
    ke_lost = -delta("kineticEnergy")
    braking_work = delta("brakingWork")
    host_dissipated = delta("dissipatedEnergy")
    host_stored_change = delta("storedEnergy")
    gear_stored_change = gear_stored[1] - gear_stored[0]
    accounted = braking_work + coupler_dissipated + host_dissipated + host_stored_change + gear_stored_change
    residual = ke_lost - accounted
    return {
        "momentum_change_Ns": momentum_change,
        "braking_impulse_Ns": braking_impulse,
        "guidance_impulse_Ns": guidance_impulse,
        "momentum_error_rel": (momentum_change + braking_impulse) / braking_impulse if braking_impulse else None,
        "momentum_error_with_guidance_rel": (momentum_change + braking_impulse - guidance_impulse) / braking_impulse
        if braking_impulse
        else None,
        "kinetic_energy_lost_J": ke_lost,
        "braking_work_J": braking_work,
        "coupler_dissipated_J": coupler_dissipated,
        "host_dissipated_J": host_dissipated,
        "host_stored_change_J": host_stored_change,
        "gear_stored_change_J": gear_stored_change,
        "energy_residual_J": residual,
        "energy_error_rel": residual / ke_lost if ke_lost else None,
        # The same residual against the terms other than braking (a far stricter measure).
        "energy_error_rel_non_braking": residual
        / (abs(coupler_dissipated) + abs(host_dissipated) + abs(host_stored_change) + abs(gear_stored_change)),
    }


def plot_case(result, path):
    plt = plotting.pyplot()
    t = column(result, "time")
    f = [v / 1e3 for v in column(result, "coupler4.coupler.force")]
    ang = [math.degrees(v) for v in column(result, "coupler4.a.angle")]
    tq = [v / 1e3 for v in column(result, "coupler4.a.alignTorque")]
    fr = [v / 1e3 for v in column(result, "coupler4.a.frictionForce")]
    fig, ax = plt.subplots(4, 1, figsize=(8, 10), sharex=True)
    case = result["case"]
    fig.suptitle(f"{case}: coupler 4 (last carbody to wagon), locomotive side\n"
                 f"step {result['step'] * 1e3:g} ms; like the paper's Figs. 7/10 (force, angle), 9 (torque), 11 (friction)")
    ax[0].plot(t, f, lw=0.8)
    ax[0].set_ylabel("coupler force [kN]\n(buff > 0)")
    ax[1].plot(t, ang, lw=0.8, color="C1")
    ax[1].set_ylabel("coupler angle [deg]")
    if CASES[case]["system"] == "DFC_E100":
        for s in (-1, 1):
            ax[1].axhline(s * 3.5, color="grey", ls=":", lw=0.8)
    ax[2].plot(t, tq, lw=0.8, color="C2")
    ax[2].set_ylabel("aligning torque [kN m]")
    ax[3].plot(t, fr, lw=0.8, color="C3")
    ax[3].set_ylabel("tail friction force [kN]")
    ax[3].set_xlabel("time [s]")
    for a in ax:
        a.grid(True, lw=0.3)
    plotting.save(fig, path)


def plot_angles(results, path):
    plt = plotting.pyplot()
    fig, ax = plt.subplots(len(results), 1, figsize=(8, 2.2 * len(results) + 0.6), sharex=True)
    if len(results) == 1:
        ax = [ax]
    for a, r in zip(ax, results):
        a.plot(column(r, "time"), [math.degrees(v) for v in column(r, "coupler4.a.angle")], lw=0.8)
        a.set_ylabel("angle [deg]")
        a.set_title(r["case"], fontsize=9)
        a.grid(True, lw=0.3)
    ax[-1].set_xlabel("time [s]")
    fig.suptitle("coupler 4, locomotive-side angle, all cases")
    plotting.save(fig, path)


def _fmt(key, v):
    if v is None:
        return "never" if key == "angling_onset_force_N" else "-"
    if key.endswith("_rad"):
        return f"{math.degrees(v):.3f} deg"
    if key.endswith("_Nm"):
        return f"{v / 1e3:.1f} kN m"
    return f"{v / 1e3:.1f} kN"


def comparison_rows(summary):
    rows = []
    for case in CASES:
        if case not in summary:
            continue
        for key in SUMMARY_KEYS:
            ours = summary[case][key]
            paper = PAPER[case][key]
            if paper is None or ours is None:
                rel = "-"
            else:
                rel = f"{(ours - paper) / paper * 100:+.1f} %"
            rows.append((case, key, _fmt(key, ours), _fmt(key, paper), rel))
    theory = summary["stabilising_ability_theory_N"]
    rows.append(("(theory)", "stabilising_ability_theory_N", _fmt("", theory), _fmt("", PAPER_STABILISING_ABILITY_N),
                 f"{(theory - PAPER_STABILISING_ABILITY_N) / PAPER_STABILISING_ABILITY_N * 100:+.1f} %"))
    return rows


def format_table(summary):
    rows = [("case", "quantity", "ours", "paper", "rel. diff")] + comparison_rows(summary)
    widths = [max(len(r[i]) for r in rows) for i in range(5)]
    lines = []
    for j, r in enumerate(rows):
        lines.append("  ".join(r[i].ljust(widths[i]) if i < 2 else r[i].rjust(widths[i]) for i in range(5)))
        if j == 0:
            lines.append("  ".join("-" * w for w in widths))
    return "\n".join(lines)


# The paper's mechanism side by side with the paper's cases (scenarios/README.md).
SIDE_BY_SIDE = [
    ["DFC_E100", "DFC_E100_Followers", "DFC_E100_ThroughGear", "DFC_E100_ThroughGear_Followers"],
    ["DFC_E100_AsPrinted", "DFC_E100_AsPrinted_Followers"],
    ["QKX100_13A", "QKX100_13A_Followers", "QKX100_13A_ElasticSlip", "QKX100_13A_ElasticSlip_Followers"],
    ["QKX100_13A_AsPrinted", "QKX100_13A_AsPrinted_Followers"],
]


def side_by_side_table(summary):
    """One block per paper case: a row per quantity, a column per variant that was run."""
    lines = []
    for group in SIDE_BY_SIDE:
        cases = [c for c in group if c in summary]
        if not cases:
            continue
        labels = [cases[0]] + [c[len(cases[0]) + 1:] if c.startswith(cases[0]) else c for c in cases[1:]]
        lines.append(f"{'quantity':<38}" + "".join(f"{lab:>24}" for lab in labels))
        for key in SUMMARY_KEYS:
            lines.append(f"{key:<38}" + "".join(f"{_fmt(key, summary[c][key]):>24}" for c in cases))
        lines.append("")
    return "\n".join(lines)


def _job(item):
    label, case, kwargs = item
    try:
        return simulate(case, **kwargs)
    except Exception as e:  # fmpy's exceptions do not pickle: pass the message on
        raise RuntimeError(f"{label}: {type(e).__name__}: {e}") from None


def job(case, label=None, **kwargs):
    """A job for run_jobs: simulate(case, **kwargs), named `label` in its error (default: the
    case, and the step if given)."""
    if label is None:
        label = f"{case} at step {kwargs['step']} s" if "step" in kwargs else case
    return (label, case, kwargs)


def run_jobs(jobs, workers=2):
    """Runs jobs (see `job`), `workers` processes at a time; returns simulate's results in order."""
    if workers <= 1 or len(jobs) == 1:
        return [_job(j) for j in jobs]
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as ex:
        return list(ex.map(_job, jobs))


def write_results(results, out_dir=RESULTS):
    """CSV and PNG per case, the angle overview, and summary.json; returns the summary."""
    out_dir.mkdir(parents=True, exist_ok=True)
    summary = {}
    for r in results:
        cosim.write_csv(out_dir / f"{r['case']}.csv", r["columns"], r["rows"])
        plot_case(r, out_dir / f"{r['case']}.png")
        summary[r["case"]] = r["summary"]
    plot_angles(results, out_dir / "angles.png")
    summary["stabilising_ability_theory_N"] = stabilising_ability_theory_n()
    path = out_dir / "summary.json"
    # The vehicle host's results (vehicle_host.write_distribution) stay beside these.
    previous = json.loads(path.read_text()) if path.is_file() else {}
    kept = {"vehicle_host": previous["vehicle_host"]} if "vehicle_host" in previous else {}
    path.write_text(json.dumps({**kept, **summary}, indent=2) + "\n")
    return summary


def convergence(fine, coarse):
    """Relative change of every summary quantity from the coarse to the fine step, and the
    largest differences of the coupler-4 force and angle histories (at the common record
    times, every 10 ms)."""
    out = {}
    for key in SUMMARY_KEYS:
        a = coarse["summary"][key]
        b = fine["summary"][key]
        if a is None or b is None:
            out[key] = {"coarse": a, "fine": b, "rel_change": None}
        else:
            scale = max(abs(b), 1e-300)
            out[key] = {"coarse": a, "fine": b, "rel_change": (a - b) / scale}
    fa = column(coarse, "coupler4.coupler.force")
    fb = column(fine, "coupler4.coupler.force")
    n = min(len(fa), len(fb))
    out["coupler4_force_history_max_abs_diff_N"] = max(abs(x - y) for x, y in zip(fa[:n], fb[:n]))
    aa = column(coarse, "coupler4.a.angle")
    ab = column(fine, "coupler4.a.angle")
    out["coupler4_angle_history_max_abs_diff_rad"] = max(abs(x - y) for x, y in zip(aa[:n], ab[:n]))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cases", nargs="*", default=list(CASES), choices=list(CASES))
    ap.add_argument("--step", type=float, default=1e-3)
    ap.add_argument("--t-end", type=float, default=40.0)
    ap.add_argument("--coupler-fmu", default=None, help="default target/fmu/CouplerDraftGear.fmu")
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args(argv)
    sys.path.insert(0, str(HERE.parent))
    import build_hosts

    build_hosts.build()
    t0 = time.perf_counter()
    results = run_jobs([job(c, step=args.step, t_end=args.t_end, coupler_fmu=args.coupler_fmu) for c in args.cases],
                       args.workers)
    summary = write_results(results)
    for r in results:
        print(f"{r['case']}: {r['steps']} steps in {r['wall_s']:.1f} s")
    print(format_table(summary))
    print(f"total {time.perf_counter() - t0:.1f} s; results in {RESULTS.relative_to(cosim.ROOT)}")


if __name__ == "__main__":
    main()
