"""Builds SSP 1.0 packages (.ssp) of the scenarios from the FMUs, for any SSP-capable master.

    .venv/bin/python scenarios/ssp/build_ssp.py [--out target/ssp]

Writes into target/ssp/:
- `braking-<case>.ssp`, one per case of the paper's braking train (scenarios/braking/run.py:
  four Carbody sections, the 20 000 t Wagon, four couplers; 40 s);
- `three-car.ssp`: three Carbody sections, only the head one braked (ramp 0.5-2.5 s, 5 s),
  a DFC-E100 coupler behind it and a 13A/QKX-100 coupler behind that: the trailing cars
  push, so both couplers go into buff;
- `three-car-late-reporting.ssp`: the same train with carbodies that report x = vx = 0 until
  their exitInitializationMode (`lateReporting` = 1), as many FMUs do: a master exits the
  couplers' initialization with both bodies at the origin, and their first step gets the
  bodies' states;
- `vehicle-braking-<case>.ssp`, the main job's train on the vehicle host
  (scenarios/braking/vehicle_host.py, seed 2, 40 s): four LocomotiveSection instances, the
  Wagon, four couplers with the FMU's defaults, and BrakeRamp (a pythonfmu signal source)
  driving the sections' `brakeForce`.

Each package holds `SystemStructure.ssd`, the FMUs under `resources/` (the coupler FMU and
the pythonfmu hosts of scenarios/build_hosts.py, each once) and one parameter file
`resources/<component>.ssv` per component, bound to it in the SSD (a component-level
ParameterBinding, the form both fmpy.ssp and libcosim read). The coupler's choices are
written as the integer codes the FMU's model description declares (`a.system` = 1 DFC_E100,
2 QKX100_13A, ...; cosim.choices).
The DefaultExperiment carries start and stop time and, as an OSP annotation, the fixed
communication step libcosim uses (1 ms).

Connectors are the variables that are connected or worth recording. The planar hosts' constant
out-of-plane outputs (z, roll, pitch and their rates, and y, yaw for the Wagon) are left
unconnected: they equal the coupler's start values, which the build checks.
"""

import argparse
import sys
import zipfile
from pathlib import Path
from xml.sax.saxutils import quoteattr

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

import build_hosts  # noqa: E402
import cosim  # noqa: E402
from braking import run as braking  # noqa: E402
from braking import vehicle_host  # noqa: E402
from fmpy import read_model_description  # noqa: E402

OUT = cosim.ROOT / "target" / "ssp"
STEP_S = 1e-3
NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
}
# Every body state the coupler takes (a planar host declares the out-of-plane ones constant:
# left unconnected); of the coupler's loads on each side, a body takes those it declares as
# inputs (the planar hosts Fx, Fy, Mz; LocomotiveSection all six).
BODY_STATE = cosim.BODY_STATE
LOADS = cosim.LOADS
# Coupler outputs recorded besides the loads (they are not connected).
COUPLER_RECORD = ("coupler.force", "coupler.compression", "a.angle", "b.angle", "a.alignTorque",
                  "a.frictionForce", "coupler.dissipatedEnergy")
# Host outputs recorded besides the states.
HOST_RECORD = ("kineticEnergy", "momentum", "brakingImpulse", "guidanceImpulse")

THREE_CAR_CASES = ("DFC_E100", "QKX100_13A")  # coupler 1, coupler 2
THREE_CAR_T_END_S = 5.0
THREE_CAR_BRAKING = {"brakeStart": 0.5, "brakeFull": 2.5}


class Component:
    def __init__(self, name, fmu, parameters):
        self.name = name
        self.fmu = Path(fmu)
        md = read_model_description(str(self.fmu))
        self.variables = {v.name: v for v in md.modelVariables}
        self.units = {u.name: u.baseUnit for u in md.unitDefinitions}
        # Choices given by item name are bound as their integer codes.
        self.parameters = {n: cosim.integer_value(self.variables[n], v) if self._is_integer(n) else v
                           for n, v in parameters.items()}
        self.connectors = {}  # name -> kind, in order of first use

    def _is_integer(self, name):
        var = self.variables.get(name)
        return var is not None and var.type == "Integer"

    def use(self, name, kind):
        var = self.variables.get(name)
        if var is None:
            raise KeyError(f"{self.fmu.name} has no variable {name!r}")
        if var.causality != kind:
            raise ValueError(f"{self.name}.{name} is {var.causality}, not {kind}")
        self.connectors.setdefault(name, kind)


class Train:
    """Bodies in a row (index 0 at the head) and one coupler between each pair: coupler k joins
    body k (its side a, the front body) to body k+1 (its side b)."""

    def __init__(self, name, description, t_end):
        self.name = name
        self.description = description
        self.t_end = t_end
        self.bodies = []
        self.couplers = []
        self.sources = []
        self.connections = []

    def body(self, name, fmu, parameters):
        c = Component(name, fmu, parameters)
        self.bodies.append(c)
        return c

    def coupler(self, name, fmu, parameters):
        k = len(self.couplers)
        front, rear = self.bodies[k], self.bodies[k + 1]
        c = Component(name, fmu, parameters)
        for side, body, end in (("a", front, "rear"), ("b", rear, "front")):
            for state in BODY_STATE:
                if body.variables[state].variability == "constant":
                    if f"{side}.{state}" in c.parameters:
                        continue  # bound explicitly (a planar body's coupler height)
                    start = float(c.variables[f"{side}.{state}"].start or 0.0)
                    if float(body.variables[state].start or 0.0) != start:
                        raise ValueError(f"{body.name}.{state} is a constant that differs from "
                                         f"{name}.{side}.{state}'s start value: connect it")
                    continue
                self._connect(body, state, c, f"{side}.{state}")
            for load in LOADS:
                if f"{end}.{load}" in body.variables:
                    self._connect(c, f"{side}.{load}", body, f"{end}.{load}")
        for out in COUPLER_RECORD:
            c.use(out, "output")
        self.couplers.append(c)
        return c

    def source(self, name, fmu, parameters, output, inputs):
        """A signal source (no inputs) whose `output` drives the bodies' input `inputs`."""
        c = Component(name, fmu, parameters)
        for body in self.bodies:
            if inputs in body.variables:
                self._connect(c, output, body, inputs)
        self.sources.append(c)
        return c

    def _connect(self, src, out, dst, inp):
        src.use(out, "output")
        dst.use(inp, "input")
        self.connections.append((src.name, out, dst.name, inp))

    def components(self):
        # The sources last: a Gauss-Seidel master steps them after the bodies have read them.
        return self.bodies + self.couplers + self.sources

    def finish(self):
        for body in self.bodies:
            for out in HOST_RECORD:
                if out in body.variables:
                    body.use(out, "output")
        return self


def _type_element(var, prefix, value=None):
    """<prefix:Real/> etc. for an FMU variable; with a value, for a parameter file. Choices must
    be Integer: libcosim panics on SSP Enumerations and ignores FMI Enumeration variables."""
    kind = var.type
    if kind == "Enumeration":
        raise TypeError(f"{var.name} is an FMI Enumeration: libcosim cannot set it; the FMU must declare "
                        "its choices as Integer")
    if kind not in ("Real", "Integer", "Boolean", "String"):
        raise TypeError(f"{var.name}: unsupported type {kind}")
    if value is None:
        unit = f" unit={quoteattr(var.unit)}" if kind == "Real" and var.unit else ""
        return f"<{prefix}:{kind}{unit}/>"
    if kind == "Real":
        text = repr(float(value))
    elif kind == "Integer":
        text = str(int(value))
    elif kind == "Boolean":
        text = "true" if value else "false"
    else:
        text = str(value)
    return f"<{prefix}:{kind} value={quoteattr(text)}/>"


def parameter_set_xml(component):
    lines = ['<?xml version="1.0" encoding="UTF-8"?>',
             f'<ssv:ParameterSet xmlns:ssv="{NS["ssv"]}" version="1.0" name={quoteattr(component.name)}>',
             "  <ssv:Parameters>"]
    for name, value in component.parameters.items():
        var = component.variables.get(name)
        if var is None:
            raise KeyError(f"{component.fmu.name} has no variable {name!r}")
        if var.causality not in ("parameter", "input"):
            raise ValueError(f"{component.name}.{name} is {var.causality}: only parameters can be bound")
        lines.append(f"    <ssv:Parameter name={quoteattr(name)}>{_type_element(var, 'ssv', value)}</ssv:Parameter>")
    lines += ["  </ssv:Parameters>", "</ssv:ParameterSet>", ""]
    return "\n".join(lines)


def units_xml(train):
    """The Units the connectors name (SSP wants each one defined), from the FMUs' UnitDefinitions."""
    exponents = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")
    used = {}
    for c in train.components():
        for name in c.connectors:
            unit = c.variables[name].unit
            if unit:
                base = c.units[unit]
                key = tuple(getattr(base, k) for k in exponents + ("factor", "offset"))
                if used.setdefault(unit, key) != key:
                    raise ValueError(f"unit {unit!r} is defined differently by two FMUs")
    if not used:
        return []
    out = ["  <ssd:Units>"]
    for name, key in used.items():
        attrs = " ".join(f'{k}="{v}"' for k, v in zip(exponents, key) if v)
        factor, offset = key[-2:]
        scale = (f' factor="{factor!r}"' if factor != 1.0 else "") + (f' offset="{offset!r}"' if offset != 0.0 else "")
        out.append(f"    <ssc:Unit name={quoteattr(name)}><ssc:BaseUnit {attrs}{scale}/></ssc:Unit>")
    out.append("  </ssd:Units>")
    return out


def system_structure_xml(train, step=STEP_S):
    ns = " ".join(f'xmlns:{p}="{u}"' for p, u in NS.items() if p != "ssv")
    out = ['<?xml version="1.0" encoding="UTF-8"?>',
           f'<ssd:SystemStructureDescription {ns} version="1.0" name={quoteattr(train.name)} '
           'generationTool="scenarios/ssp/build_ssp.py">',
           f'  <ssd:System name={quoteattr(train.name)} description={quoteattr(train.description)}>',
           "    <ssd:Elements>"]
    for c in train.components():
        out.append(f'      <ssd:Component name={quoteattr(c.name)} type="application/x-fmu-sharedlibrary" '
                   f'source="resources/{c.fmu.name}">')
        out.append("        <ssd:Connectors>")
        for name, kind in c.connectors.items():
            out.append(f"          <ssd:Connector name={quoteattr(name)} kind={quoteattr(kind)}>"
                       f"{_type_element(c.variables[name], 'ssc')}</ssd:Connector>")
        out.append("        </ssd:Connectors>")
        out.append("        <ssd:ParameterBindings>")
        out.append(f'          <ssd:ParameterBinding type="application/x-ssp-parameter-set" '
                   f'source="resources/{c.name}.ssv"/>')
        out.append("        </ssd:ParameterBindings>")
        out.append("      </ssd:Component>")
    out.append("    </ssd:Elements>")
    out.append("    <ssd:Connections>")
    for src, o, dst, i in train.connections:
        out.append(f"      <ssd:Connection startElement={quoteattr(src)} startConnector={quoteattr(o)} "
                   f"endElement={quoteattr(dst)} endConnector={quoteattr(i)}/>")
    out.append("    </ssd:Connections>")
    out.append("  </ssd:System>")
    out += units_xml(train)
    out.append(f'  <ssd:DefaultExperiment startTime="0.0" stopTime="{train.t_end!r}">')
    out.append("    <ssd:Annotations>")
    out.append('      <ssc:Annotation type="com.opensimulationplatform">')
    out.append(f'        <osp:Algorithm><osp:FixedStepAlgorithm baseStepSize="{step!r}"/></osp:Algorithm>')
    out.append("      </ssc:Annotation>")
    out.append("    </ssd:Annotations>")
    out.append("  </ssd:DefaultExperiment>")
    out.append("</ssd:SystemStructureDescription>")
    out.append("")
    return "\n".join(out)


def write_ssp(train, path, step=STEP_S):
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("SystemStructure.ssd", system_structure_xml(train, step))
        for fmu in dict.fromkeys(c.fmu for c in train.components()):
            z.write(fmu, f"resources/{fmu.name}")
        for c in train.components():
            z.writestr(f"resources/{c.name}.ssv", parameter_set_xml(c))
    tmp.replace(path)
    return path


def container_json(train):
    """The train as an FMU Manipulation Toolbox container description (`fmucontainer
    -container <file>.json`): the components as instances `<name>.fmu` of the FMU files, the
    bound parameters as start values, the connections as links, the recorded outputs exposed
    as `<component>.<output>` (the linked ones the container shows already, as locals of that
    name). The bodies come first: the container cuts the loops body -> coupler -> body before
    the first FMU of its list, so the bodies initialize first (without the couplers' loads,
    zero at t = 0) and the couplers then get the bodies' initial states. Not sequential: every
    FMU steps with the values of the previous step, the exchange of libcosim."""
    comps = train.components()
    linked = {(src, o) for src, o, _, _ in train.connections}
    data = {
        "name": f"{train.name}.fmu",
        "step_size": STEP_S,
        "sequential": False,
        "auto_link": False,
        "auto_input": False,
        "auto_output": False,
        "fmu": [f"{c.name}.fmu" for c in comps],
        "path": {f"{c.name}.fmu": c.fmu.name for c in comps},
        "link": [[f"{src}.fmu", o, f"{dst}.fmu", i] for src, o, dst, i in train.connections],
        "output": [[f"{c.name}.fmu", name, f"{c.name}.{name}"] for c in comps
                   for name, kind in c.connectors.items() if kind == "output" and (c.name, name) not in linked],
        "start": [[f"{c.name}.fmu", name, str(value)] for c in comps for name, value in c.parameters.items()],
    }
    return data


def braking_train(case, coupler_fmu, hosts, t_end=40.0):
    train = Train(f"braking-{case}", f"The paper's braking train (Fig. 6), case {case}: "
                  "four locomotive sections, the 20 000 t wagon, four couplers", t_end)
    spacing = cosim.slack_centred_spacing(coupler_fmu)
    for i, name in enumerate(braking.body_names()):
        train.body(name, hosts[braking.host_model(name)], braking.host_parameters(i, t_end, spacing))
    for k in range(braking.N_CARBODIES):
        train.coupler(f"coupler{k + 1}", coupler_fmu, braking.coupler_parameters(braking.CASES[case]))
    return train.finish()


def vehicle_braking_train(case, coupler_fmu, section_fmu, hosts, seed=2, t_end=40.0):
    """The braking train on the vehicle host (scenarios/braking/vehicle_host.py): four
    LocomotiveSection instances, the Wagon on the centre line (or, in the cases that say so, on
    section 4's track probes), four couplers, and BrakeRamp
    driving the sections' brakeForce at the middle of each 1 ms step, as vehicle_host gives it."""
    train = Train(f"vehicle-braking-{case}", f"The paper's braking train (Fig. 6) on four LocomotiveSection.fmu, "
                  f"case {case}, track seed {seed}: the 20 000 t wagon, four couplers", t_end)
    spacing = cosim.slack_centred_spacing(coupler_fmu)
    sections = [vehicle_host.section_parameters(i, spacing, seed) for i in range(vehicle_host.N_SECTIONS)]
    for i, params in enumerate(sections):
        train.body(f"section{i + 1}", section_fmu, params)
    wagon = train.body("wagon", hosts["Wagon"], vehicle_host.wagon_parameters(case, t_end, spacing))
    if vehicle_host.wagon_on_track(case):
        # The wagon on the sections' track: section 4's probes under its axles (vehicle_host).
        last = train.bodies[vehicle_host.N_SECTIONS - 1]
        last.parameters.update(vehicle_host.WagonAxles(wagon).probe_offsets(spacing))
        for probe, track in zip(vehicle_host.SECTION_PROBE_OUTPUTS, vehicle_host.WAGON_TRACK_INPUTS):
            train._connect(last, probe, wagon, track)
    # The wagon is planar (z = 0): coupler 4's side b gets the sections' coupler height, the
    # last section's z at t = 0, as vehicle_host gives it.
    probe = cosim.Instance(section_fmu, "probe")
    probe.setup(0.0)
    probe.set(sections[-1])
    probe.enter_init()
    probe.exit_init()
    height = probe.get_one("z")
    probe.free()
    coupler = braking.coupler_parameters(vehicle_host.case_config(case))
    for k in range(vehicle_host.N_SECTIONS):
        extra = {"b.z": height} if k == vehicle_host.N_SECTIONS - 1 else {}
        train.coupler(f"coupler{k + 1}", coupler_fmu, {**coupler, **extra})
    train.source("brake", hosts["BrakeRamp"],
                 {"force": vehicle_host.BRAKE_PER_AXLE_N * vehicle_host.AXLES, "brakeStart": vehicle_host.BRAKE_START_S,
                  "brakeFull": vehicle_host.BRAKE_START_S + vehicle_host.PAPER_RAMP_S, "leadTime": 0.5 * STEP_S},
                 "brakeForce", "brakeForce")
    return train.finish()


def three_car(coupler_fmu, hosts, t_end=THREE_CAR_T_END_S, late_reporting=False):
    name, late = ("three-car-late-reporting", "; the carbodies report their states only after initialization") \
        if late_reporting else ("three-car", "")
    train = Train(name, "Three locomotive sections, only the head one braked; a DFC-E100 coupler "
                  f"behind it, a 13A/QKX-100 coupler behind that{late}", t_end)
    spacing = cosim.slack_centred_spacing(coupler_fmu)
    for i in range(3):
        params = {**braking.host_parameters(i, t_end, spacing), **THREE_CAR_BRAKING}
        if i > 0:
            params["brakingForcePerAxle"] = 0.0
        if late_reporting:
            params["lateReporting"] = 1
        train.body(f"car{i + 1}", hosts["Carbody"], params)
    for k, case in enumerate(THREE_CAR_CASES):
        train.coupler(f"coupler{k + 1}", coupler_fmu, braking.coupler_parameters(braking.CASES[case]))
    return train.finish()


def build(out=OUT, coupler_fmu=None):
    """Builds every package; returns {name: path}."""
    coupler_fmu = cosim.require_coupler_fmu(coupler_fmu)
    hosts = build_hosts.build()
    trains = [braking_train(case, coupler_fmu, hosts) for case in braking.CASES]
    trains += [three_car(coupler_fmu, hosts), three_car(coupler_fmu, hosts, late_reporting=True)]
    trains += [vehicle_braking_train(case, coupler_fmu, vehicle_host.SECTION_FMU, hosts)
               for case in vehicle_host.VEHICLE_CASES]
    return {t.name: write_ssp(t, Path(out) / f"{t.name}.ssp") for t in trains}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=str(OUT), help="output directory (default target/ssp)")
    ap.add_argument("--coupler-fmu", default=None, help="default target/fmu/CouplerDraftGear.fmu")
    args = ap.parse_args()
    try:
        paths = build(args.out, args.coupler_fmu)
    except (FileNotFoundError, TypeError, ValueError, KeyError) as e:
        raise SystemExit(f"build_ssp: {e}")
    for name, path in paths.items():
        print(f"{name}: {path}")


if __name__ == "__main__":
    main()
