"""Shared base of the pythonfmu host FMUs (Carbody, Wagon, Mass, BrakeRamp).

`HostSlave` keeps every Real variable as a plain float attribute and maps value references
straight to attribute names, so fmi2GetReal/fmi2SetReal cost one dict lookup per value (the
pythonfmu default goes through a getter closure and an isinstance check per value; the
braking master calls these about 10^6 times per case).

Variables may have dotted FMI names (`front.Fx`); the attribute is the name with dots
replaced by underscores (`front_Fx`).
"""

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real

INPUT = Fmi2Causality.input
OUTPUT = Fmi2Causality.output
PARAMETER = Fmi2Causality.parameter

# The six out-of-plane body states the coupler FMU takes as inputs; planar hosts declare them
# as constant zero outputs (a master may connect them once instead of every step).
OUT_OF_PLANE = ("z", "roll", "pitch", "vz", "wx", "wy")
IN_PLANE = ("x", "y", "yaw", "vx", "vy", "wz")


class HostSlave(Fmi2Slave):
    """Fmi2Slave with fast Real access; subclasses declare variables with `real`/`integer`."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._real_attr = {}
        self._settable = set()
        # Until initialization ends, outputs are the initial state of the parameters set so
        # far (FMI 2.0 lets a master read them in initialization mode; libcosim does, to
        # propagate initial values): recomputed on the first read after a set.
        self._stepping = False
        self._initial_state_stale = True
        # A host that declares the `lateReporting` parameter (`late_reporting_parameter`) and
        # sets it to 1 reads its outputs as 0 until exitInitializationMode.
        self.lateReporting = 0

    def initial_state(self):
        """Sets the internal state and the outputs from the parameters (subclasses)."""
        raise NotImplementedError

    def _refresh_initial_state(self):
        if self._initial_state_stale:
            self.initial_state()
            self._initial_state_stale = False

    def exit_initialization_mode(self):
        self._refresh_initial_state()
        self._stepping = True

    def real(self, name, causality, start=0.0, description=None, constant=False):
        """Registers a Real; parameters are `fixed`, outputs and inputs `continuous`."""
        attr = name.replace(".", "_")
        setattr(self, attr, float(start))
        if constant:
            variability = Fmi2Variability.constant
        elif causality == PARAMETER:
            variability = Fmi2Variability.fixed
        else:
            variability = Fmi2Variability.continuous
        settable = causality in (INPUT, PARAMETER)
        var = Real(
            name,
            causality=causality,
            variability=variability,
            description=description,
            getter=lambda: getattr(self, attr),
            setter=(lambda v: setattr(self, attr, float(v))) if settable else None,
        )
        self.register_variable(var, nested=False)
        self._real_attr[var.value_reference] = attr
        if settable:
            self._settable.add(var.value_reference)

    def integer(self, name, start, description=None):
        """Registers a fixed Integer parameter."""
        attr = name.replace(".", "_")
        setattr(self, attr, int(start))
        var = Integer(
            name,
            causality=PARAMETER,
            variability=Fmi2Variability.fixed,
            description=description,
            getter=lambda: getattr(self, attr),
            setter=lambda v: setattr(self, attr, int(v)),
        )
        self.register_variable(var, nested=False)

    def late_reporting_parameter(self):
        """Declares `lateReporting`: 1 makes the host behave like the many FMUs that compute
        their initial state only in exitInitializationMode (outputs 0 until then)."""
        self.integer("lateReporting", 0, "1: outputs read 0 until exitInitializationMode (late-reporting FMU)")

    def planar_outputs(self, what):
        """The 12 body-state outputs the coupler FMU needs (`what` names the body)."""
        units = {"x": "m", "y": "m", "yaw": "rad", "vx": "m/s", "vy": "m/s", "wz": "rad/s"}
        for name in IN_PLANE:
            self.real(name, OUTPUT, description=f"{what}: reference point {name} [{units[name]}], world frame")
        for name in OUT_OF_PLANE:
            self.real(name, OUTPUT, description=f"{what}: {name} (planar model: always 0)", constant=True)

    def get_real(self, vrs):
        d = self.__dict__
        a = self._real_attr
        if not self._stepping:
            if self.lateReporting:
                settable = self._settable
                return [d[a[vr]] if vr in settable else 0.0 for vr in vrs]
            self._refresh_initial_state()
        return [d[a[vr]] for vr in vrs]

    def set_integer(self, vrs, values):
        self._initial_state_stale = True
        super().set_integer(vrs, values)

    def set_real(self, vrs, values):
        if not self._stepping:
            self._initial_state_stale = True
        d = self.__dict__
        a = self._real_attr
        settable = self._settable
        for vr, value in zip(vrs, values):
            if vr not in settable:
                raise TypeError(f"variable {vr} ({a.get(vr)}) is not an input or parameter")
            d[a[vr]] = float(value)


class LongitudinalHost(HostSlave):
    """A body with one longitudinal DOF (Mass, Wagon): parameters `mass`, `x0`, `v0`, outputs
    x, vx, kineticEnergy, momentum. Semi-implicit Euler with the force held over the step."""

    def initial_state(self):
        self._x = self.x0
        self._vx = self.v0
        self._publish()

    def _advance(self, force, h):
        """One step under `force`; returns the mean of the old and new velocity, so that a
        force's work F h v_mean is exactly its share of the discrete kinetic-energy change."""
        vx = self._vx
        vx_n = vx + h * force / self.mass
        self._x += h * vx_n
        self._vx = vx_n
        self._publish()
        return 0.5 * (vx + vx_n)

    def _publish(self):
        self.x = self._x
        self.vx = self._vx
        self.kineticEnergy = 0.5 * self.mass * self._vx**2
        self.momentum = self.mass * self._vx
