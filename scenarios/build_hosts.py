"""Builds the pythonfmu host FMUs into target/host-fmus/ with `pythonfmu build`.

    .venv/bin/python scenarios/build_hosts.py [--force]

Carbody.fmu and Wagon.fmu (the braking train), Mass.fmu (the Fig. 4 impact) and BrakeRamp.fmu
(the braking command of the vehicle-host train's SSP package), from
scenarios/braking/hosts/. A host is rebuilt only when its sources (or pythonfmu's version)
changed: a SHA-256 of them is kept beside each FMU in <name>.fmu.sha256. The model
description pythonfmu writes lacks ModelStructure/InitialUnknowns and the output
dependencies; the build adds them.
"""

import argparse
import hashlib
import subprocess
import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
HOSTS = ROOT / "scenarios" / "braking" / "hosts"
OUT = ROOT / "target" / "host-fmus"

# FMU name -> (model script, project files packed beside it into resources/)
FMUS = {
    "Carbody": ("carbody.py", ["hostbase.py", "track.py"]),
    "Wagon": ("wagon.py", ["hostbase.py", "track.py"]),
    "Mass": ("mass.py", ["hostbase.py"]),
    "BrakeRamp": ("brake_ramp.py", ["hostbase.py"]),
}


def fmu_path(name):
    return OUT / f"{name}.fmu"


def _digest(name):
    import pythonfmu

    script, extra = FMUS[name]
    h = hashlib.sha256(f"pythonfmu {pythonfmu.__version__}\n".encode() + Path(__file__).read_bytes())
    for f in [script, *extra]:
        h.update(f.encode() + b"\0" + (HOSTS / f).read_bytes())
    return h.hexdigest()


def _complete_model_structure(fmu):
    """pythonfmu writes no ModelStructure/InitialUnknowns; FMI 2.0 wants every output that is
    calculated at initialisation listed there (fmpy's validation checks it): add them. And it
    declares no output dependencies, which FMI reads as "depends on every input": the hosts'
    outputs are states, so each gets dependencies="" (no direct feedthrough), which lets a
    master order the exchange (scenarios/ssp/run_ssp.py)."""
    import xml.etree.ElementTree as ET

    with zipfile.ZipFile(fmu) as z:
        entries = [(i, z.read(i.filename)) for i in z.infolist()]
    md_index = next(k for k, (i, _) in enumerate(entries) if i.filename == "modelDescription.xml")
    root = ET.fromstring(entries[md_index][1])
    calculated = []
    for index, var in enumerate(root.find("ModelVariables"), start=1):
        if var.get("causality") == "output" and var.get("variability") != "constant":
            calculated.append(index)
    structure = root.find("ModelStructure")
    outputs = structure.find("Outputs")
    for unknown in [] if outputs is None else outputs:
        unknown.set("dependencies", "")
    for old in structure.findall("InitialUnknowns"):
        structure.remove(old)
    if calculated:
        unknowns = ET.SubElement(structure, "InitialUnknowns")
        for index in calculated:
            ET.SubElement(unknowns, "Unknown", index=str(index))
    ET.indent(root, "\t")
    text = ET.tostring(root, encoding="UTF-8", xml_declaration=True)
    tmp = fmu.with_suffix(".tmp")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
        for k, (info, data) in enumerate(entries):
            z.writestr(info, text if k == md_index else data)
    tmp.replace(fmu)


def build(force=False, quiet=True):
    """Builds what is out of date; returns {name: path}."""
    OUT.mkdir(parents=True, exist_ok=True)
    paths = {}
    for name, (script, extra) in FMUS.items():
        fmu = fmu_path(name)
        stamp = fmu.with_name(fmu.name + ".sha256")
        digest = _digest(name)
        if force or not fmu.exists() or not stamp.exists() or stamp.read_text().strip() != digest:
            cmd = [sys.executable, "-m", "pythonfmu", "build", "-f", str(HOSTS / script), "-d", str(OUT)]
            cmd += [str(HOSTS / f) for f in extra]
            res = subprocess.run(cmd, cwd=HOSTS, capture_output=True, text=True)
            if res.returncode != 0 or not fmu.exists():
                raise SystemExit(f"pythonfmu build of {name} failed:\n{res.stdout}\n{res.stderr}")
            _complete_model_structure(fmu)
            stamp.write_text(digest + "\n")
            if not quiet:
                print(f"built {fmu.relative_to(ROOT)}")
        paths[name] = fmu
    return paths


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--force", action="store_true", help="rebuild even if up to date")
    args = ap.parse_args()
    for name, path in build(force=args.force, quiet=False).items():
        print(f"{name}: {path.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
