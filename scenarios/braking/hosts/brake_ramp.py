"""`BrakeRamp`: the dynamic-braking command of the paper's braking train as a signal source, a
pythonfmu FMI 2.0 co-simulation FMU, for packages (SSP) whose bodies take the braking force as
an input (LocomotiveSection's `brakeForce`).

Output `brakeForce` = `force` ramped linearly from 0 at `brakeStart` to full at `brakeFull`,
then held, evaluated at t + `leadTime` at each communication point t. A master holds the output
over the coming step; with `leadTime` = h/2 on a fixed step h it is the ramp at the middle of
that step, as scenarios/braking/vehicle_host.py gives it (0: at the step's start).
"""

from hostbase import OUTPUT, PARAMETER, HostSlave


class BrakeRamp(HostSlave):
    author = "CouplerDraftGear project"
    description = "Braking force ramp (signal source)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.real("force", PARAMETER, 300e3, "full braking force [N]")
        self.real("brakeStart", PARAMETER, 2.0, "the ramp starts [s]")
        self.real("brakeFull", PARAMETER, 12.0, "the ramp reaches full force [s]")
        self.real("leadTime", PARAMETER, 0.0, "the ramp is evaluated at t + leadTime [s]")
        self.real("brakeForce", OUTPUT, 0.0, "braking force [N]")

    def _ramp(self, t):
        t += self.leadTime
        if t <= self.brakeStart:
            return 0.0
        return self.force * min(1.0, (t - self.brakeStart) / (self.brakeFull - self.brakeStart))

    def initial_state(self):
        self.brakeForce = self._ramp(0.0)

    def do_step(self, current_time, step_size):
        self.brakeForce = self._ramp(current_time + step_size)
        return True
