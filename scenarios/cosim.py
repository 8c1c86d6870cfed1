"""Small helpers around fmpy's FMU2Slave shared by the scenario masters and fmu-tests/.

fmpy reads and validates the model descriptions, extracts the FMUs and wraps the FMI 2.0 C
API (FMU2Slave); the masters themselves live in braking/run.py and impact/run.py.
"""

import atexit
import collections
import functools
import re
import shutil
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave, fmi2CallbackLoggerTYPE, printLogMessage
from fmpy import fmi2 as _fmi2

ROOT = Path(__file__).resolve().parents[1]
COUPLER_FMU = ROOT / "target" / "fmu" / "CouplerDraftGear.fmu"
HOST_FMU_DIR = ROOT / "target" / "host-fmus"
RESULTS = ROOT / "target" / "results"
# The coupler FMU's inputs of each side (a.<state>, b.<state>: a body's 6-DOF state, world
# frame) and its loads on each side (a.<load>, b.<load>), in the FMU's order.
BODY_STATE = "x y z roll pitch yaw vx vy vz wx wy wz".split()
LOADS = "Fx Fy Fz Mx My Mz".split()

_extracted = {}

# The FMUs' last log messages ("instance: message"), so that a failed call's reason can be
# reported with the exception (fmpy's exceptions carry only the status).
MESSAGES = collections.deque(maxlen=20)
_STATUS = ("OK", "Warning", "Discard", "Error", "Fatal", "Pending")


def _log(env, instance, status, category, message):
    name = instance.decode(errors="replace") if instance else "?"
    text = message.decode(errors="replace") if message else ""
    MESSAGES.append(f"{name} [{_STATUS[status] if 0 <= status < len(_STATUS) else status}]: {text}")
    printLogMessage(env, instance, status, category, message)


_CALLBACKS = _fmi2.fmi2CallbackFunctions()
_CALLBACKS.logger = fmi2CallbackLoggerTYPE(_log)
_CALLBACKS.allocateMemory = _fmi2.defaultCallbacks.allocateMemory
_CALLBACKS.freeMemory = _fmi2.defaultCallbacks.freeMemory


def _cleanup():
    for _, unzipdir in _extracted.values():
        shutil.rmtree(unzipdir, ignore_errors=True)
    _extracted.clear()


atexit.register(_cleanup)


def write_csv(path, columns, rows):
    """A recorded run as CSV: a header, then the rows, 9 significant digits."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w") as f:
        f.write(",".join(columns) + "\n")
        for r in rows:
            f.write(",".join(f"{v:.9g}" for v in r) + "\n")


def require_coupler_fmu(path=None):
    path = Path(path or COUPLER_FMU)
    if not path.exists():
        raise FileNotFoundError(
            f"{path} is missing: build the coupler FMU first (bash scripts/build-fmu.sh)"
        )
    return path


@functools.lru_cache(maxsize=None)
def _description(key):
    md = read_model_description(key, validate=True)
    return md, {v.name: v for v in md.modelVariables}


def variables(path):
    """{name: fmpy ModelVariable} of an FMU's model description, read once per file."""
    return _description(str(Path(path).resolve()))[1]


def variable(path, name):
    var = variables(path).get(name)
    if var is None:
        raise KeyError(f"{Path(path).name} has no variable {name!r}")
    return var


# The coupler FMU's choices (docs/model.md §6) are read from its own model description, which
# build/ generates from modelDescription/variables.toml; the FMU being driven is at hand
# wherever a choice is set, also on a study's workers, which have no checkout. In FMI 3.0 a
# choice is an Enumeration with its items. FMI 2.0 enumerations are not settable in every
# master (libcosim ignores them), so there each choice is an Integer with min 1 and max n
# whose description ends with its items: "...: 1 = DFC_E100 (...); 2 = QKX100_13A (...)"
# (build/fmi2_xml.rs).
_ITEM = re.compile(r"(?:: |; )(\d+) = (\w+) \(")


def choices(var):
    """{item name: integer code} of a choice (an fmpy ModelVariable, FMI 2.0 or 3.0)."""
    if var.type == "Enumeration":
        return {item.name: int(item.value) for item in var.declaredType.items}
    if var.type != "Integer" or var.max is None:
        raise ValueError(f"{var.name} is not a choice (type {var.type})")
    found = [(name, int(code)) for code, name in _ITEM.findall(var.description or "")]
    if [code for _, code in found] != list(range(1, int(var.max) + 1)):
        raise ValueError(f"{var.name}: its description does not list its items 1 .. {var.max} as build/fmi2_xml.rs writes them")
    return dict(found)


def choice_code(var, item):
    """The integer code of the item named `item` of the choice `var`."""
    items = choices(var)
    if item not in items:
        raise KeyError(f"{var.name} has no item {item!r} (its items: {', '.join(items)})")
    return items[item]


def integer_value(var, value):
    """The value to set an Integer variable to: `value` itself, or for a choice given by item
    name its code."""
    return choice_code(var, value) if isinstance(value, str) else int(value)


def choice(path, name, item):
    """The integer code of `item` of the choice `name` of the FMU at `path`, e.g.
    choice(fmu, "a.system", "Rigid")."""
    return choice_code(variable(path, name), item)


def start(path, name):
    """The start value of a Real variable of the FMU at `path`."""
    return float(variable(path, name).start)


def slack_centred_spacing(path):
    """C + L0 [m]: how far the front body (side a) is ahead of the rear one (side b) when the
    coupler FMU at `path` sits slack-centred at its start values: the pivots' distance
    b.pivot.x - a.pivot.x (each in its body's frame) plus the rod length coupler.length."""
    return (start(path, "b.pivot.x") - start(path, "a.pivot.x")) + start(path, "coupler.length")


def _load(path):
    key = str(Path(path).resolve())
    if key not in _extracted:
        _extracted[key] = (_description(key)[0], extract(key))
    return _extracted[key]


class Instance:
    """One instance of an FMU: value references by name and the FMI life cycle."""

    def __init__(self, path, name):
        md, unzipdir = _load(path)
        self.md = md
        self.path = path
        self.name = name
        self.variables = variables(path)
        self.slave = FMU2Slave(
            guid=md.guid,
            unzipDirectory=unzipdir,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        self.slave.instantiate(callbacks=_CALLBACKS)

    def vr(self, name):
        try:
            return self.variables[name].valueReference
        except KeyError:
            raise KeyError(f"{self.md.modelName} has no variable {name!r}") from None

    def vrs(self, names):
        return [self.vr(n) for n in names]

    def has(self, name):
        return name in self.variables

    def is_constant(self, name):
        return self.variables[name].variability == "constant"

    def start(self, name):
        return start(self.path, name)

    def set(self, values):
        """Sets Reals, and Integers/Enumerations (ints, or a choice's item by name), by name."""
        for name, value in values.items():
            var = self.variables.get(name)
            if var is None:
                raise KeyError(f"{self.md.modelName} has no variable {name!r}")
            if var.type in ("Integer", "Enumeration"):
                self.slave.setInteger([var.valueReference], [integer_value(var, value)])
            elif var.type == "Real":
                self.slave.setReal([var.valueReference], [float(value)])
            else:
                raise TypeError(f"{name}: unsupported type {var.type}")

    def get(self, names):
        return self.slave.getReal(self.vrs(names))

    def get_one(self, name):
        return self.slave.getReal([self.vr(name)])[0]

    def setup(self, start_time=0.0):
        self.slave.setupExperiment(startTime=start_time)

    def enter_init(self):
        self.slave.enterInitializationMode()

    def exit_init(self):
        self.slave.exitInitializationMode()

    def free(self):
        try:
            self.slave.terminate()
        finally:
            self.slave.freeInstance()
