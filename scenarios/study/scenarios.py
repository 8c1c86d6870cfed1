"""The scenarios a study can run: their settings, the quantities they report, the files a
worker needs (shipped as bytes with the tasks, so no shared disk is assumed), and the run.

A setting whose name contains a dot (`coupler.gap`, `a.override.frictionCoefficient`) is a
variable of the coupler FMU, set on every coupler instance of the case; the others are the
scenario's own settings listed here.
"""

import json
import math
import subprocess
import zipfile
from dataclasses import dataclass
from pathlib import Path

import cosim
from braking import run as braking
from braking import vehicle_host
from impact import run as impact

ROOT = cosim.ROOT


@dataclass(frozen=True)
class Setting:
    default: object
    description: str
    kinds: tuple = (int, float)
    choices: tuple = ()


@dataclass(frozen=True)
class Scenario:
    name: str
    description: str
    settings: dict
    quantities: list
    # Name the worker sees -> path on the client, of every file the run needs.
    artifacts: object
    run: object

    def check(self, settings, path):
        for key, value in settings.items():
            if is_fmu_variable(key):
                if isinstance(value, str) or isinstance(value, bool):
                    raise ValueError(f"{path}: `{key}` = {value!r}: coupler FMU values must be numbers")
                continue
            s = self.settings[key]
            if not isinstance(value, s.kinds) or isinstance(value, bool):
                raise ValueError(f"{path}: `{key}` = {value!r} must be {' or '.join(k.__name__ for k in s.kinds)}")
            if s.choices and value not in s.choices:
                raise ValueError(f"{path}: `{key}` = {value!r} is not one of {', '.join(map(str, s.choices))}")


class _Settings(dict):
    """The settings table: FMU variables (dotted names) are always accepted."""

    def __contains__(self, key):
        return is_fmu_variable(key) or dict.__contains__(self, key)

    def __getitem__(self, key):
        if is_fmu_variable(key):
            return Setting(None, "coupler FMU variable")
        return dict.__getitem__(self, key)


def is_fmu_variable(key):
    return "." in key


def _split(settings, scenario):
    own = {k: v.default for k, v in scenario.settings.items()}
    fmu = {}
    for k, v in settings.items():
        if is_fmu_variable(k):
            fmu[k] = v
        else:
            own[k] = v
    return own, fmu


def _hosts(names):
    def artifacts():
        import build_hosts

        build_hosts.build()
        files = {"CouplerDraftGear.fmu": cosim.COUPLER_FMU}
        files.update({f"{n}.fmu": build_hosts.fmu_path(n) for n in names})
        return files

    return artifacts


def _finite_or_none(value):
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None


# ---- braking train (scenarios/braking) ----

def _braking_run(settings, files):
    own, fmu = _split(settings, BRAKING)
    if own["case"] not in braking.CASES:
        raise ValueError(f"case {own['case']!r} is not one of {', '.join(braking.CASES)}")
    if own["friction_coefficient"] is not None:
        for side in "ab":
            fmu.setdefault(f"{side}.override.frictionCoefficient", own["friction_coefficient"])
    carbody = {
        "irregularitySeed": int(own["irregularity_seed"]),
        "brakeFull": 2.0 + float(own["brake_ramp_s"]),
    }
    host_dir = Path(files["Carbody.fmu"]).parent
    result = braking.simulate(
        own["case"],
        step=float(own["step_s"]),
        t_end=float(own["t_end_s"]),
        coupler_fmu=files["CouplerDraftGear.fmu"],
        irregularity_rms=float(own["irregularity_rms_m"]),
        host_dir=host_dir,
        carbody_params=carbody,
        coupler_params=fmu,
    )
    return {k: _finite_or_none(result["summary"].get(k)) for k in BRAKING.quantities}


BRAKING = Scenario(
    name="braking",
    description="the paper's braking train (4 carbodies, the wagon; scenarios/braking)",
    settings=_Settings(
        case=Setting("DFC_E100", "braking case (scenarios/braking/run.py CASES)", kinds=(str,)),
        t_end_s=Setting(40.0, "simulated time [s]"),
        step_s=Setting(1e-3, "communication step [s]"),
        brake_ramp_s=Setting(10.0, "dynamic braking ramp from 2 s to full [s]"),
        irregularity_rms_m=Setting(0.003, "RMS of the track alignment irregularity [m]"),
        irregularity_seed=Setting(2012, "seed of the track irregularity", kinds=(int,)),
        friction_coefficient=Setting(None, "tail friction coefficient mu on both sides (default: preset)"),
    ),
    quantities=list(braking.SUMMARY_KEYS),
    artifacts=_hosts(["Carbody", "Wagon"]),
    run=_braking_run,
)


# ---- braking train on the vehicle-dynamics host (scenarios/braking/vehicle_host.py) ----

def _vehicle_artifacts():
    import build_hosts

    build_hosts.build()
    return {"CouplerDraftGear.fmu": cosim.COUPLER_FMU, "LocomotiveSection.fmu": vehicle_host.SECTION_FMU,
            "Wagon.fmu": build_hosts.fmu_path("Wagon")}


def _vehicle_braking_run(settings, files):
    own, fmu = _split(settings, VEHICLE_BRAKING)
    r = vehicle_host.simulate(
        own["case"],
        seed=int(own["seed"]),
        t_end=None if own["t_end_s"] is None else float(own["t_end_s"]),
        step=float(own["step_s"]),
        irregularity=float(own["irregularity_amplitude"]),
        ramp_s=float(own["brake_ramp_s"]),
        stop_after_onset=bool(own["stop_after_onset"]),
        coupler_fmu=files["CouplerDraftGear.fmu"],
        section_fmu=files["LocomotiveSection.fmu"],
        host_dir=Path(files["Wagon.fmu"]).parent,
        coupler_params=fmu,
    )
    if r["discarded"]:
        raise RuntimeError(f"discarded at t = {r['discarded']['t_s']:.3f} s: {r['discarded']['reason']}")
    flat = {f"onset_{th}_N": v for th, v in r["onset_N"].items()}
    flat.update({f"onset_k_section4_{th}": v for th, v in r["onset_k_section4"].items()})
    flat.update({k: r[k] for k in ("max_buff_force_N", "final_speed_mps", *vehicle_host.RUN_QUANTITIES)})
    return {k: _finite_or_none(flat.get(k)) for k in VEHICLE_BRAKING.quantities}


VEHICLE_BRAKING = Scenario(
    name="vehicle_braking",
    description="the paper's braking train on four LocomotiveSection.fmu (scenarios/braking/vehicle_host.py)",
    settings=_Settings(
        case=Setting("DFC_E100", "coupler case (vehicle_host.VEHICLE_CASES or braking/run.py CASES)", kinds=(str,),
                     choices=tuple(vehicle_host.VEHICLE_CASES) + tuple(braking.CASES)),
        seed=Setting(2, "track.seed of the sections' irregular track", kinds=(int,)),
        brake_ramp_s=Setting(vehicle_host.PAPER_RAMP_S, "dynamic braking ramp from 2 s to full [s]"),
        t_end_s=Setting(None, "simulated time [s] (default: the ramp's end + 28 s of full braking)"),
        step_s=Setting(1e-3, "communication step [s]"),
        irregularity_amplitude=Setting(1.0, "track.irregularityAmplitude of the sections (0: ideal track)"),
        stop_after_onset=Setting(0, "1: end the run once both onsets are found (onsets only)", kinds=(int,),
                                 choices=(0, 1)),
    ),
    quantities=[f"onset_{th:g}deg_N" for th in vehicle_host.THRESHOLDS_DEG]
    + [f"onset_k_section4_{th:g}deg" for th in vehicle_host.THRESHOLDS_DEG]
    + ["max_buff_force_N", "final_speed_mps", *vehicle_host.RUN_QUANTITIES],
    artifacts=_vehicle_artifacts,
    run=_vehicle_braking_run,
)


# ---- impact (scenarios/impact, the paper's Fig. 4) ----

def _impact_run(settings, files):
    own, fmu = _split(settings, IMPACT)
    result = impact.simulate(
        own["gear"],
        float(own["speed_kmh"]),
        step=float(own["step_s"]),
        mass_kg=float(own["mass_kg"]),
        coupler_fmu=files["CouplerDraftGear.fmu"],
        host_dir=Path(files["Mass.fmu"]).parent,
        coupler_params=fmu,
    )
    return {k: _finite_or_none(result["metrics"][k]) for k in IMPACT_QUANTITIES}


IMPACT_QUANTITIES = ["peak_force_N", "max_travel_m", "absorbed_energy_J", "rebound_speed_mps",
                     "coupler_dissipated_energy_J", "contact_duration_s"]

IMPACT = Scenario(
    name="impact",
    description="a mass into a rigid stop through one draft gear (the paper's Fig. 4; scenarios/impact)",
    settings=_Settings(
        gear=Setting("QKX100_13A", "coupler system of the gear", kinds=(str,), choices=("DFC_E100", "QKX100_13A")),
        speed_kmh=Setting(4.0, "impact speed [km/h]"),
        step_s=Setting(1e-4, "communication step [s]"),
        mass_kg=Setting(100e3, "impacting mass [kg]"),
    ),
    quantities=IMPACT_QUANTITIES,
    artifacts=_hosts(["Mass"]),
    run=_impact_run,
)


# ---- long train (the international LTD benchmark; docs/ltd-benchmark.md) ----

LTD_DATA = ROOT / "data" / "ltd-benchmark"
LTD_BIN = ROOT / "target" / "rust-importer" / "release" / "ltd_benchmark"
LTD_QUANTITIES = ["max_speed_kmh", "avg_speed_kmh", "largest_tension_kN", "largest_tension_connection",
                  "largest_compression_kN", "largest_compression_connection", "mean_max_tension_kN",
                  "mean_max_compression_kN", "max_deflection_tension_mm", "max_deflection_compression_mm",
                  "lead_at_50km_s", "connection_steps_per_s"]


LTD_FLAGS = {"train": "--train", "duration_s": "--duration", "step_s": "--step", "law": "--law",
             "notch_rate_per_s": "--notch-rate", "stick_stiffness_n_per_m": "--stick-stiffness",
             "lockup_stiffness_n_per_m": "--lockup-stiffness", "shift_velocity_mps": "--shift-velocity",
             "drawbar": "--drawbar"}


def _ltd_artifacts():
    # The master binary is built like scripts/ltd-benchmark.sh builds it; the benchmark's
    # data travel as one zip.
    subprocess.run(["bash", str(ROOT / "scripts" / "ensure-libclang.sh")], check=True)
    subprocess.run(["cargo", "build", "-q", "--release", "--bin", "ltd_benchmark"],
                   cwd=ROOT / "fmu-tests" / "rust-importer", check=True)
    data = cosim.COUPLER_FMU.parent.parent / "ltd-benchmark-data.zip"
    with zipfile.ZipFile(data, "w", zipfile.ZIP_DEFLATED) as z:
        for f in sorted(LTD_DATA.iterdir()):
            z.write(f, f.name)
    return {"CouplerDraftGear.fmu": cosim.COUPLER_FMU, "ltd_benchmark": LTD_BIN, "ltd-data.zip": data}


def _long_train_run(settings, files):
    own, fmu = _split(settings, LONG_TRAIN)
    if fmu:
        raise ValueError(f"the long train sets its couplers itself: {', '.join(fmu)} cannot be set here")
    binary = Path(files["ltd_benchmark"])
    binary.chmod(0o755)
    data = binary.parent / "ltd-data"
    if not data.is_dir():
        with zipfile.ZipFile(files["ltd-data.zip"]) as z:
            z.extractall(data)
    out = binary.parent / "ltd-histories"
    # Settings not given are left to the master's own defaults (docs/ltd-benchmark.md).
    cmd = [str(binary), "--fmu", files["CouplerDraftGear.fmu"], "--data", str(data), "--out", str(out)]
    for key, flag in LTD_FLAGS.items():
        if own[key] is not None:
            cmd += [flag, own[key] if isinstance(own[key], str) else repr(own[key])]
    run = subprocess.run(cmd, capture_output=True, text=True)
    if run.returncode != 0:
        raise RuntimeError(f"ltd_benchmark exit {run.returncode}: {run.stderr.strip()[-2000:]}")
    summary = json.loads(run.stdout)
    return {k: _finite_or_none(summary.get(k)) for k in LTD_QUANTITIES}


LONG_TRAIN = Scenario(
    name="long_train",
    description="one train of the international long-train benchmark (fmu-tests/rust-importer ltd_benchmark)",
    settings=_Settings(
        train=Setting(1, "benchmark train 1-4", kinds=(int,), choices=(1, 2, 3, 4)),
        duration_s=Setting(None, "simulated time [s] (master's default: 5000)"),
        step_s=Setting(None, "communication step [s]"),
        law=Setting(None, "draft-gear law", kinds=(str,), choices=("Friction", "VelocityBand")),
        notch_rate_per_s=Setting(None, "traction/brake notch change rate [notch/s]"),
        stick_stiffness_n_per_m=Setting(None, "draft gear stick stiffness, per gear [N/m]"),
        lockup_stiffness_n_per_m=Setting(None, "stiffness beyond full travel [N/m]"),
        shift_velocity_mps=Setting(None, "draft gear shift velocity of the VelocityBand law [m/s]"),
        drawbar=Setting(None, "wagon-pair drawbar: gears or rigid", kinds=(str,), choices=("gears", "rigid")),
    ),
    quantities=LTD_QUANTITIES,
    artifacts=_ltd_artifacts,
    run=_long_train_run,
)


_ALL = {s.name: s for s in (BRAKING, VEHICLE_BRAKING, IMPACT, LONG_TRAIN)}


def get(name, path="study"):
    if name not in _ALL:
        raise ValueError(f"{path}: scenario {name!r} is not one of {', '.join(_ALL)}")
    return _ALL[name]
