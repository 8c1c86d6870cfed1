"""The braking train of the paper's Fig. 6 on the vehicle-dynamics host: four
LocomotiveSection.fmu instances (two 8-axle locomotives; docs/vehicle-host.md), the 20 000 t
Wagon host of the reduced train (scenarios/braking/hosts/wagon.py, a pythonfmu FMU) and four
CouplerDraftGear.fmu instances, 60 km/h, the sections' dynamic (electric) braking ramped from
2 s to full at 12 s (75 kN per axle, the paper's), 1 ms communication step.

    .venv/bin/python scenarios/braking/vehicle_host.py [--case DFC_E100] [--seed 2] [--t-end 40]
        [--ramp 10]
    .venv/bin/python scenarios/braking/vehicle_host.py --distribution [--seeds 10] [--workers 2]

One run prints coupler 4's angling onset (its coupler force when |a.angle| first passes
0.5 deg and 1 deg, above 200 kN as run.py counts it), its maximum buff force, the aligning
torque while the shoulder is engaged, the 13A quantities and the section's wheel-rail forces
at full braking, and writes target/results/braking/vehicle_host_<case>_seed<seed>.json.
`--distribution` runs every case over the seeds with the paper's ramp and a slow one
(`distribution()`), and writes the `vehicle_host` key of target/results/braking/summary.json
(the quantities' median, min and max over the seeds) and vehicle_host_onsets.png.

Choices, each a documented departure from a section default:
- `wheel.adhesion` = 0.55 (Polach 2005's dry rail, docs/vehicle-host.md §7-§8): with the
  paper's 75 kN per axle and the default 0.36 the wheelsets slide (no wheel-slide protection
  is modelled) and the brake force on the rails collapses.
- the sections ride irregular track (`track.irregularityAmplitude` = 1, `track.seed` = the
  seed; all four sections on the same track, each at its own distance). The wagon rides the
  ideal centre line (the paper's "single longitudinal freedom"; its host's own planar track is
  not the sections'), or, in the cases marked `"wagon": "track"`, follows the sections' track:
  section 4's four track probes sit under the wagon's axles (docs/vehicle-host.md §4.3) and the
  wagon takes them as its track (`trackFromInputs`).
- the wagon host is planar (its z, roll, pitch and their rates are constant 0): the master
  gives the coupler the sections' coupler height (the last section's z at t = 0) as the
  wagon's z, so that coupler 4's rod starts level.

Coupling as run.py (Gauss-Seidel along the dependency graph): couplers get the body states at
t_n and return their loads; couplers step; bodies get the loads and step.
"""

import argparse
import json
import math
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

import cosim  # noqa: E402
from braking import run as reduced  # noqa: E402

SECTION_FMU = cosim.ROOT / "target" / "fmu" / "LocomotiveSection.fmu"
CARBODY = cosim.BODY_STATE
LOADS = cosim.LOADS
WAGON_LOADS = ["front.Fx", "front.Fy", "front.Mz"]
N_SECTIONS = 4
BRAKE_PER_AXLE_N = 75e3
AXLES = 4
BRAKE_START_S = 2.0
# The paper's ramp (2 s to full at 12 s) and a slow one, for the onset's dependence on it.
PAPER_RAMP_S, SLOW_RAMP_S = 10.0, 100.0
# The quantities "at full braking" over the last 28 s of a run, as run.py's t >= 12 s of 40 s.
FULL_BRAKING_WINDOW_S = 28.0
ADHESION = 0.55
THRESHOLDS_DEG = (0.5, 1.0)
# The cases on this host: the system, every other choice the FMU's default (the paper's
# mechanism: Followers, ThroughGear, ElasticSlip; docs/model.md §3.4).
# `"wagon": "track"`: the wagon follows the sections' track (module docstring), printed as a
# variant with the paper's ramp only.
VEHICLE_CASES = {"DFC_E100": {"system": "DFC_E100"}, "QKX100_13A": {"system": "QKX100_13A"},
                 "QKX100_13A_wagon_on_track": {"system": "QKX100_13A", "wagon": "track"}}
# Cases whose onset is also measured on the slow ramp (the variant's 13A never angles).
SLOW_RAMP_CASES = ("DFC_E100", "QKX100_13A")
# Section 4's probes under the wagon's axles, front to rear, and the Wagon's track inputs they
# drive (hosts/wagon.py), value by value.
WAGON_TRACK_POINTS = ("1", "2", "3", "4")
SECTION_PROBE_OUTPUTS = [f"trackProbe{n}.{q}" for n in WAGON_TRACK_POINTS for q in ("x", "y", "heading")]
WAGON_TRACK_INPUTS = [f"track{n}.{q}" for n in WAGON_TRACK_POINTS for q in ("x", "y", "heading")]


def brake_force(t, ramp_s=PAPER_RAMP_S):
    full = BRAKE_PER_AXLE_N * AXLES
    if t <= BRAKE_START_S:
        return 0.0
    return full * min(1.0, (t - BRAKE_START_S) / ramp_s)


def section_parameters(i, spacing, seed, irregularity=1.0, section_params=None):
    """Section i's (0 = the head) parameters: slack-centred spacing, the train speed, the
    irregular track of `seed` and the adhesion of the module docstring."""
    return {"initial.x": -i * spacing, "initial.speed": reduced.SPEED_MPS, "track.irregularityAmplitude": irregularity,
            "track.seed": float(seed), "wheel.adhesion": ADHESION, **(section_params or {})}


def wagon_on_track(case):
    """Whether the case's wagon follows the sections' track (VEHICLE_CASES' `"wagon": "track"`)."""
    return case_config(case).get("wagon") == "track"


def wagon_parameters(case, t_end, spacing):
    """The Wagon's parameters: one spacing behind section 4, on the centre line (its own planar
    track off) or on the track of its inputs (module docstring)."""
    return {**reduced.host_parameters(N_SECTIONS, t_end, spacing, irregularity_rms=0.0),
            "trackFromInputs": int(wagon_on_track(case))}


class WagonAxles:
    """The wagon's axles at +/-bogieHalfBase +/-axleHalfBase from its reference point (the
    Wagon's parameters as the master leaves them: `wagon` an Instance or an SSP component)."""

    def __init__(self, wagon):
        self.lb, self.la = (float(wagon.variables[n].start) for n in ("bogieHalfBase", "axleHalfBase"))
        # The host's own code for the master's check (hosts/ is not a package).
        hosts = str(HERE / "hosts")
        if hosts not in sys.path:
            sys.path.insert(0, hosts)
        from track import under_bogies
        from wagon import ProbedTrack

        self._under_bogies, self._probed_track = under_bogies, ProbedTrack

    def probe_offsets(self, spacing):
        """Section 4's probe offsets under the axles at the start, front to rear: the wagon's
        reference point one spacing behind the section's."""
        at = (self.lb + self.la, self.lb - self.la, -self.lb + self.la, -self.lb - self.la)
        return {f"trackProbe{n}.offset": -spacing + a for n, a in zip(WAGON_TRACK_POINTS, at)}

    def lateral(self, x, points):
        """The wagon's y at x on the track of the points (x, y, heading flattened), as the
        Wagon host computes it (hosts/wagon.py): the master's check of the jump per step."""
        track = self._probed_track([tuple(points[3 * i:3 * i + 3]) for i in range(len(points) // 3)])
        ys, _ = self._under_bogies(track, x, self.lb, self.la)
        return 0.5 * (ys[0] + ys[1])


def case_config(case):
    """The coupler choices of a case: this host's (the FMU's defaults, the paper's mechanism)
    or any of run.py's."""
    if case in VEHICLE_CASES:
        return VEHICLE_CASES[case]
    return reduced.CASES[case]


def simulate(case="DFC_E100", seed=2, t_end=None, step=1e-3, irregularity=1.0, coupler_fmu=None, host_dir=None,
             ramp_s=PAPER_RAMP_S, stop_after_onset=False, section_fmu=None, coupler_params=None,
             section_params=None):
    """One braking run; returns its measurements (see the module docstring). `t_end` defaults
    to the ramp's end plus the full-braking window; `stop_after_onset` ends the run once both
    thresholds' onsets are found (the slow-ramp runs, which report only the onset);
    `coupler_params` and `section_params` set FMU variables on every coupler and section
    (studies, the diagnostic runs of docs/model.md §9)."""
    cfg = case_config(case)
    coupler_fmu = cosim.require_coupler_fmu(coupler_fmu)
    section_fmu = Path(section_fmu or SECTION_FMU)
    if not section_fmu.is_file():
        raise FileNotFoundError(f"{section_fmu} is missing: bash scripts/build-fmu.sh")
    host_dir = Path(host_dir or cosim.HOST_FMU_DIR)
    full_from = BRAKE_START_S + ramp_s
    if t_end is None:
        t_end = full_from + FULL_BRAKING_WINDOW_S
    spacing = cosim.slack_centred_spacing(coupler_fmu)
    n_steps = int(round(t_end / step))
    last = N_SECTIONS - 1

    wagon = cosim.Instance(host_dir / "Wagon.fmu", "wagon")
    wagon.setup(0.0)
    follow_track = wagon_on_track(case)
    wagon.set(wagon_parameters(case, t_end, spacing))
    sections = []
    for i in range(N_SECTIONS):
        s = cosim.Instance(section_fmu, f"section{i + 1}")
        s.setup(0.0)
        params = section_parameters(i, spacing, seed, irregularity, section_params)
        if follow_track and i == last:
            params.update(WagonAxles(wagon).probe_offsets(spacing))
        s.set(params)
        s.enter_init()
        s.exit_init()
        sections.append(s)
    probe_vr = sections[last].vrs(SECTION_PROBE_OUTPUTS)
    w_in = wagon.vrs(WAGON_LOADS + (WAGON_TRACK_INPUTS if follow_track else []))

    def wagon_inputs(loads):
        return list(loads) + (list(sections[last].slave.getReal(probe_vr)) if follow_track else [])

    wagon.enter_init()
    wagon.slave.setReal(w_in, wagon_inputs([0.0, 0.0, 0.0]))
    wagon.exit_init()
    axles = WagonAxles(wagon)
    track_jump_max = 0.0

    s_out = [s.vrs(CARBODY) for s in sections]
    s_in = [s.vrs([f"front.{n}" for n in LOADS] + [f"rear.{n}" for n in LOADS] + ["brakeForce"]) for s in sections]
    # Section 4 (coupler 4's side a): its wheel-rail forces and secondary stops.
    vd_names = ([f"wheelset{w}.H" for w in range(1, 5)] + [f"wheel{w}{s}.YQ" for w in range(1, 5) for s in "LR"]
                + ["bogie1.stopForce", "bogie2.stopForce"])
    vd_vr = sections[last].vrs(vd_names)
    coupler_height = sections[-1].slave.getReal(sections[-1].vrs(["z"]))[0]
    w_vr = wagon.vrs(["x", "y", "yaw", "vx", "vy", "wz"])

    def wagon_state():
        x, y, yaw, vx, vy, wz = wagon.slave.getReal(w_vr)
        return [x, y, coupler_height, 0.0, 0.0, yaw, vx, vy, 0.0, 0.0, 0.0, wz]

    def body_states():
        return [list(s.slave.getReal(vr)) for s, vr in zip(sections, s_out)] + [wagon_state()]

    states = body_states()
    couplers = []
    for k in range(N_SECTIONS):
        c = cosim.Instance(coupler_fmu, f"coupler{k + 1}")
        c.setup(0.0)
        c.set({**reduced.coupler_parameters(cfg), **(coupler_params or {})})
        c.enter_init()
        c.slave.setReal(c.vrs([f"a.{n}" for n in CARBODY] + [f"b.{n}" for n in CARBODY]), states[k] + states[k + 1])
        c.exit_init()
        couplers.append(c)
    c_in = [c.vrs([f"a.{n}" for n in CARBODY] + [f"b.{n}" for n in CARBODY]) for c in couplers]
    # 0-11 the loads, 12 F, 13-14 the angles, 15 T_a, 16 side a's tail friction force.
    c_out = [c.vrs([f"a.{n}" for n in LOADS] + [f"b.{n}" for n in LOADS]
                   + ["coupler.force", "a.angle", "b.angle", "a.alignTorque", "a.frictionForce"])
             for c in couplers]
    thresholds_rad = {th: math.radians(th) for th in THRESHOLDS_DEG}

    onset = {th: None for th in THRESHOLDS_DEG}
    onset_k = {th: None for th in THRESHOLDS_DEG}
    first_angled = {th: None for th in THRESHOLDS_DEG}
    max_force = -math.inf
    full = {"steps": 0, "engaged": 0, "engaged_torque": 0.0, "abs_torque": 0.0, "angle_min": math.inf,
            "angle_max": -math.inf, "max_friction": 0.0, "max_h": 0.0, "max_yq": 0.0,
            "max_stop": 0.0, "stop_steps": 0, "wagon_yaw": 0.0}
    discarded = None
    wall0 = time.perf_counter()
    for n in range(n_steps + 1):
        t = n * step
        res = []
        for k in range(N_SECTIONS):
            couplers[k].slave.setReal(c_in[k], states[k] + states[k + 1])
            res.append(couplers[k].slave.getReal(c_out[k]))
        r4 = res[last]
        f4, angle4, torque4 = r4[12], r4[13], r4[15]
        max_force = max(max_force, f4)
        for th in THRESHOLDS_DEG:
            if onset[th] is None and abs(angle4) > thresholds_rad[th] and f4 > reduced.ONSET_FORCE_N:
                onset[th] = f4
                # k = |F_a/F_b| of section 4 (docs/model.md §5): its front load (b.* of coupler
                # 3) over its rear load (a.* of coupler 4), force vectors.
                onset_k[th] = math.hypot(*res[last - 1][6:9]) / math.hypot(*r4[0:3])
            if first_angled[th] is None:
                # The first coupler of the train, either side, past the threshold in buff.
                for k, r in enumerate(res):
                    if max(abs(r[13]), abs(r[14])) > thresholds_rad[th] and r[12] > reduced.ONSET_FORCE_N:
                        first_angled[th] = {"coupler": k + 1, "force_N": r[12], "coupler4_force_N": f4}
                        break
        if stop_after_onset and all(v is not None for v in onset.values()):
            break
        if t >= full_from - 1e-12:
            vd = sections[last].slave.getReal(vd_vr)
            full["steps"] += 1
            full["abs_torque"] += abs(torque4)
            if torque4 != 0.0:
                full["engaged"] += 1
                full["engaged_torque"] += abs(torque4)
            full["angle_min"] = min(full["angle_min"], angle4)
            full["angle_max"] = max(full["angle_max"], angle4)
            full["max_friction"] = max(full["max_friction"], abs(r4[16]))
            full["max_h"] = max(full["max_h"], max(abs(h) for h in vd[0:4]))
            full["max_yq"] = max(full["max_yq"], max(abs(q) for q in vd[4:12]))
            stop = max(abs(s) for s in vd[12:14])
            full["max_stop"] = max(full["max_stop"], stop)
            full["stop_steps"] += stop > 0.0
            full["wagon_yaw"] = max(full["wagon_yaw"], abs(states[-1][5]))
        if n == n_steps:
            break
        for c in couplers:
            c.slave.doStep(t, step)
        fb = brake_force(t + 0.5 * step, ramp_s)
        for i, s in enumerate(sections):
            front = list(res[i - 1][6:12]) if i > 0 else [0.0] * 6  # b.* of the coupler ahead
            s.slave.setReal(s_in[i], front + list(res[i][0:6]) + [fb])  # rear.* = a.* of the coupler behind
        try:
            for x in sections:
                x.slave.doStep(t, step)
            # The wagon after the sections, as a Gauss-Seidel master over the SSP package
            # orders them: its track points are section 4's at t_n+1.
            u = wagon_inputs([r4[6], r4[7], r4[11]])
            wagon.slave.setReal(w_in, u)
            if follow_track:
                # The track under the wagon where it stands (x at t_n) from the new points
                # against the old: the step's jump of the track under it.
                track_jump_max = max(track_jump_max, abs(axles.lateral(states[-1][0], u[len(WAGON_LOADS):])
                                                         - states[-1][1]))
            wagon.slave.doStep(t, step)
        except Exception as e:  # a Discard (a flange contact beyond validity): stop, say where
            discarded = {"t_s": t, "coupler4_force_N": f4, "coupler4_angle_rad": angle4,
                         "reason": cosim.MESSAGES[-1] if cosim.MESSAGES else str(e)}
            break
        states = body_states()
    wall = time.perf_counter() - wall0
    for x in couplers + sections + [wagon]:
        x.free()
    steps = full["steps"]
    engaged = full["engaged"]
    return {
        "case": case,
        "seed": seed,
        "ramp_s": ramp_s,
        "t_end_s": t_end,
        "step_s": step,
        "wheel_adhesion": ADHESION,
        "onset_N": {f"{th:g}deg": onset[th] for th in THRESHOLDS_DEG},
        "onset_k_section4": {f"{th:g}deg": onset_k[th] for th in THRESHOLDS_DEG},
        "first_angled_coupler": {f"{th:g}deg": first_angled[th] for th in THRESHOLDS_DEG},
        "max_buff_force_N": max_force,
        # Over full braking (the last FULL_BRAKING_WINDOW_S; None if the run ended before).
        "max_abs_angle_full_braking_rad": max(-full["angle_min"], full["angle_max"]) if steps else None,
        "angle_min_rad": full["angle_min"] if steps else None,
        "angle_max_rad": full["angle_max"] if steps else None,
        "angle_range_rad": full["angle_max"] - full["angle_min"] if steps else None,
        "engaged_fraction": engaged / steps if steps else None,
        "engaged_torque_Nm": full["engaged_torque"] / engaged if engaged else None,
        "mean_abs_torque_Nm": full["abs_torque"] / steps if steps else None,
        "max_friction_force_N": full["max_friction"] if steps else None,
        "section4_max_wheelset_lateral_force_N": full["max_h"] if steps else None,
        "section4_max_derailment_quotient": full["max_yq"] if steps else None,
        "section4_max_secondary_stop_force_N": full["max_stop"] if steps else None,
        "section4_secondary_stop_contact_fraction": full["stop_steps"] / steps if steps else None,
        "wagon_max_abs_yaw_rad": full["wagon_yaw"] if steps else None,
        "final_speed_mps": states[0][6],
        # The wagon on the sections' track: the largest step-to-step jump of the track under it.
        "wagon_track_jump_max_m": track_jump_max if follow_track else None,
        "discarded": discarded,
        "wall_s": wall,
    }


def _stats(values):
    """{"median", "min", "max", "count"} of the values that are not None (None if there is none)."""
    v = sorted(x for x in values if x is not None)
    if not v:
        return None
    m = len(v) // 2
    median = v[m] if len(v) % 2 else 0.5 * (v[m - 1] + v[m])
    return {"median": median, "min": v[0], "max": v[-1], "count": len(v)}


def _first_angled(records):
    """How often each coupler angled first, and the statistics of its force then."""
    records = [r for r in records if r is not None]
    if not records:
        return None
    counts = {}
    for r in records:
        counts[str(r["coupler"])] = counts.get(str(r["coupler"]), 0) + 1
    return {"coupler_counts": counts, "force_N": _stats(r["force_N"] for r in records),
            "coupler4_force_N": _stats(r["coupler4_force_N"] for r in records)}


# The per-run quantities of the paper-ramp runs summarised over the seeds.
RUN_QUANTITIES = ["engaged_torque_Nm", "engaged_fraction", "mean_abs_torque_Nm", "angle_range_rad",
                  "angle_min_rad", "angle_max_rad", "max_friction_force_N", "max_abs_angle_full_braking_rad",
                  "section4_max_wheelset_lateral_force_N", "section4_max_derailment_quotient",
                  "section4_max_secondary_stop_force_N", "section4_secondary_stop_contact_fraction",
                  "wagon_max_abs_yaw_rad"]


def _job(kwargs):
    try:
        return simulate(**kwargs)
    except Exception as e:  # fmpy's exceptions do not pickle: pass the message on
        raise RuntimeError(f"{kwargs}: {type(e).__name__}: {e}") from None


def distribution(cases=tuple(VEHICLE_CASES), seeds=range(1, 11), workers=2, slow_ramp=True, **kwargs):
    """Every case over the seeds with the paper's ramp, and (slow_ramp) those of
    SLOW_RAMP_CASES with SLOW_RAMP_S up to the onset; returns (the `vehicle_host` summary, the
    runs). A run that fails (a Discard) keeps its reason in its record and counts in no
    statistic."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    jobs = [dict(case=c, seed=s, ramp_s=PAPER_RAMP_S, **kwargs) for c in cases for s in seeds]
    if slow_ramp:
        jobs += [dict(case=c, seed=s, ramp_s=SLOW_RAMP_S, stop_after_onset=True, **kwargs)
                 for c in cases if c in SLOW_RAMP_CASES for s in seeds]
    if workers <= 1:
        runs = [_job(j) for j in jobs]
    else:
        with ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn")) as ex:
            runs = list(ex.map(_job, jobs))
    summary = {}
    for c in cases:
        paper = [r for r in runs if r["case"] == c and r["ramp_s"] == PAPER_RAMP_S and not r["discarded"]]
        slow = [r for r in runs if r["case"] == c and r["ramp_s"] == SLOW_RAMP_S and not r["discarded"]]
        entry = {
            "seeds": len(paper),
            "discarded_runs": [{"seed": r["seed"], "ramp_s": r["ramp_s"], **r["discarded"]}
                               for r in runs if r["case"] == c and r["discarded"]],
            "onset_N": {f"{th:g}deg": _stats(r["onset_N"][f"{th:g}deg"] for r in paper) for th in THRESHOLDS_DEG},
            "onset_slow_ramp_N": {f"{th:g}deg": _stats(r["onset_N"][f"{th:g}deg"] for r in slow)
                                  for th in THRESHOLDS_DEG},
            "onset_k_section4": {f"{th:g}deg": _stats(r["onset_k_section4"][f"{th:g}deg"] for r in paper)
                                 for th in THRESHOLDS_DEG},
            "max_buff_force_N": _stats(r["max_buff_force_N"] for r in paper),
            # Which coupler of the train passes each threshold first, and at what force of its own.
            "first_angled_coupler": {
                f"{th:g}deg": _first_angled([r["first_angled_coupler"][f"{th:g}deg"] for r in paper])
                for th in THRESHOLDS_DEG},
            "first_angled_coupler_slow_ramp": {
                f"{th:g}deg": _first_angled([r["first_angled_coupler"][f"{th:g}deg"] for r in slow])
                for th in THRESHOLDS_DEG},
        }
        for q in RUN_QUANTITIES:
            entry[q] = _stats(r[q] for r in paper)
        if wagon_on_track(c):
            entry["wagon_track_jump_max_m"] = _stats(r["wagon_track_jump_max_m"] for r in paper)
        summary[c] = entry
    return summary, runs


def write_distribution(summary, runs, out_dir=None):
    """Merges `vehicle_host` into summary.json (the reduced hosts' keys kept), writes the runs
    and the onset plot."""
    out_dir = Path(out_dir or reduced.RESULTS)
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / "summary.json"
    merged = json.loads(path.read_text()) if path.is_file() else {}  # the reduced hosts' keys kept
    merged["vehicle_host"] = summary
    path.write_text(json.dumps(merged, indent=2) + "\n")
    (out_dir / "vehicle_host_runs.json").write_text(json.dumps(runs, indent=2) + "\n")
    plot_onsets(runs, out_dir / "vehicle_host_onsets.png")
    return path


def plot_onsets(runs, path):
    import plotting

    plt = plotting.pyplot()
    fig, ax = plt.subplots(figsize=(7, 4))
    labels = []
    for i, (case, ramp) in enumerate(sorted({(r["case"], r["ramp_s"]) for r in runs})):
        for j, th in enumerate(THRESHOLDS_DEG):
            v = [r["onset_N"][f"{th:g}deg"] / 1e3 for r in runs
                 if r["case"] == case and r["ramp_s"] == ramp and r["onset_N"][f"{th:g}deg"] is not None]
            x = 2 * i + j
            ax.scatter([x] * len(v), v, s=14, alpha=0.7)
            labels.append((x, f"{case}\n{ramp:g} s, {th:g} deg"))
    ax.axhline(440.5, color="k", lw=0.8, ls="--", label="paper, simulated (440.5 kN)")
    ax.axhline(409.7, color="g", lw=0.8, ls=":", label="docs/model.md §5 (409.7 kN)")
    ax.set_xticks([x for x, _ in labels], [s for _, s in labels], fontsize=6)
    ax.set_ylabel("angling onset, coupler 4 [kN]")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def format_distribution(summary):
    """The table of the main job: ours (median, range over the seeds) beside the paper's."""
    kn = lambda s: "never" if s is None else f"{s['median'] / 1e3:.0f} ({s['min'] / 1e3:.0f}-{s['max'] / 1e3:.0f}) kN"  # noqa: E731
    knm = lambda s: "-" if s is None else f"{s['median'] / 1e3:.1f} ({s['min'] / 1e3:.1f}-{s['max'] / 1e3:.1f}) kN m"  # noqa: E731
    deg = lambda s: "-" if s is None else f"{math.degrees(s['median']):.3f} ({math.degrees(s['min']):.3f}-{math.degrees(s['max']):.3f}) deg"  # noqa: E731
    um = lambda s: "-" if s is None else f"{s['median'] * 1e6:.2f} ({s['min'] * 1e6:.2f}-{s['max'] * 1e6:.2f}) um"  # noqa: E731
    num = lambda s, f="{:.3f}": "-" if s is None else (f.format(s["median"]) + " (" + f.format(s["min"]) + "-" + f.format(s["max"]) + ")")  # noqa: E731
    rows = []
    for case, e in summary.items():
        rows.append(f"{case} on the vehicle host, {e['seeds']} seeds (median (min-max)); paper in brackets")
        for th in THRESHOLDS_DEG:
            key = f"{th:g}deg"
            rows.append(f"  onset at {th:g} deg, paper's ramp       {kn(e['onset_N'][key]):>28}   [440.5 kN sim., 460 kN field, theory 409.7 kN]")
            slow = kn(e['onset_slow_ramp_N'][key]) if case in SLOW_RAMP_CASES else "not run"
            rows.append(f"  onset at {th:g} deg, {SLOW_RAMP_S:g} s ramp         {slow:>28}")
        for label, key in (("paper's ramp", "first_angled_coupler"), (f"{SLOW_RAMP_S:g} s ramp", "first_angled_coupler_slow_ramp")):
            first = e[key]["1deg"]
            if first:
                which = ", ".join(f"coupler {c} x{n}" for c, n in sorted(first["coupler_counts"].items()))
                rows.append(f"  first past 1 deg, {label:<14} {kn(first['force_N']):>28}   ({which}; its own force)")
        rows.append(f"  max buff force                   {kn(e['max_buff_force_N']):>28}   [about 1200 kN]")
        rows.append(f"  torque while engaged             {knm(e['engaged_torque_Nm']):>28}   [about 120 kN m]")
        rows.append(f"  fraction engaged                 {num(e['engaged_fraction']):>28}")
        rows.append(f"  time mean of |T|                 {knm(e['mean_abs_torque_Nm']):>28}")
        rows.append(f"  max |angle| at full braking      {deg(e['max_abs_angle_full_braking_rad']):>28}   [DFC: about 3.5 deg]")
        rows.append(f"  angle range at full braking      {deg(e['angle_range_rad']):>28}   [13A: +0.04 to -0.05 deg]")
        rows.append(f"  max tail friction force          {kn(e['max_friction_force_N']):>28}   [13A: 28.8 kN]")
        rows.append(f"  section 4 max |H|                {kn(e['section4_max_wheelset_lateral_force_N']):>28}")
        rows.append(f"  section 4 max Y/Q                {num(e['section4_max_derailment_quotient']):>28}")
        rows.append(f"  section 4 max secondary stop     {kn(e['section4_max_secondary_stop_force_N']):>28}")
        rows.append(f"  section 4 stop contact fraction  {num(e['section4_secondary_stop_contact_fraction']):>28}")
        rows.append(f"  wagon's max |yaw|                {deg(e['wagon_max_abs_yaw_rad']):>28}")
        if "wagon_track_jump_max_m" in e:
            rows.append(f"  wagon's track jump per step      {um(e['wagon_track_jump_max_m']):>28}")
    return "\n".join(rows)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--case", default="DFC_E100", choices=list(VEHICLE_CASES) + list(reduced.CASES))
    ap.add_argument("--seed", type=int, default=2)
    ap.add_argument("--t-end", type=float, default=None)
    ap.add_argument("--step", type=float, default=1e-3)
    ap.add_argument("--ramp", type=float, default=PAPER_RAMP_S, help="braking ramp from 2 s to full [s]")
    ap.add_argument("--distribution", action="store_true", help="every case over --seeds seeds, both ramps")
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--no-slow-ramp", action="store_true")
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args(argv)
    if args.distribution:
        t0 = time.perf_counter()
        summary, runs = distribution(seeds=range(1, args.seeds + 1), workers=args.workers,
                                     slow_ramp=not args.no_slow_ramp, step=args.step)
        path = write_distribution(summary, runs)
        print(format_distribution(summary))
        print(f"{len(runs)} runs in {time.perf_counter() - t0:.1f} s; wrote {path}")
        return
    r = simulate(args.case, args.seed, args.t_end, args.step, ramp_s=args.ramp)
    out = reduced.RESULTS / f"vehicle_host_{args.case}_seed{args.seed}.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(r, indent=2) + "\n")
    fmt = lambda v: "never" if v is None else f"{v / 1e3:.1f} kN"  # noqa: E731
    print(f"{args.case} on the vehicle host, seed {args.seed}, {r['t_end_s']:g} s at {args.step * 1e3:g} ms, "
          f"ramp {args.ramp:g} s ({r['wall_s']:.1f} s wall):")
    for th, v in r["onset_N"].items():
        k = r["onset_k_section4"][th]
        print(f"  angling onset at {th}: {fmt(v)}" + (f" (k = |F_a/F_b| of section 4 there: {k:.3f})" if k else ""))
    print(f"  maximum buff force (coupler 4): {fmt(r['max_buff_force_N'])}")
    if r["max_abs_angle_full_braking_rad"] is not None:
        print(f"  maximum |angle| at full braking: {math.degrees(r['max_abs_angle_full_braking_rad']):.2f} deg")
        print(f"  torque while engaged {fmt(r['engaged_torque_Nm'])} m, engaged {r['engaged_fraction']:.3f} of the time, "
              f"time mean |T| {fmt(r['mean_abs_torque_Nm'])} m")
        print(f"  max tail friction force {fmt(r['max_friction_force_N'])}; section 4: max |H| "
              f"{fmt(r['section4_max_wheelset_lateral_force_N'])}, max Y/Q {r['section4_max_derailment_quotient']:.3f}")
    print(f"  final speed of section 1: {r['final_speed_mps'] * 3.6:.1f} km/h")
    if r["discarded"]:
        d = r["discarded"]
        print(f"  STOPPED at t = {d['t_s']:.3f} s (coupler 4 at {d['coupler4_force_N'] / 1e3:.1f} kN, "
              f"{math.degrees(d['coupler4_angle_rad']):.2f} deg): {d['reason']}")
    print(f"  wrote {out}")


if __name__ == "__main__":
    main()
