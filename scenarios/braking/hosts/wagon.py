"""`Wagon`: the simplified 20 000 t freight train of the paper's Fig. 6, a pythonfmu FMI 2.0
co-simulation FMU.

One longitudinal DOF x; laterally the wagon follows the track under it: its two bogies
(at +/-bogieHalfBase, each the mean of its two axles at +/-axleHalfBase, as in the Carbody)
sit on the same alignment irregularity as the locomotives (track.py, same seed and RMS), so

    y = Y(x) = (yf + yr)/2,   yaw = Psi(x) = asin((yf - yr)/(2 bogieHalfBase))

with yf, yr the track under the front and rear bogie. (With irregularityRms = 0 the wagon
rides the ideal centre line, y = yaw = 0: the earlier wagon.) The constraint is stationary
and workless: the track reacts the coupler's lateral load and yaw moment, and the
longitudinal equation gets their virtual-work share,
    m x'' = Fx + Fy Y'(x) + Mz Psi'(x) - braking,
so the coupler's power Fx vx + Fy vy + Mz wz goes into the wagon's kinetic energy exactly
(vy = Y' vx, wz = Psi' vx). The longitudinal impulse of the guidance, (Fy Y' + Mz Psi') h per
step, is output as guidanceImpulse, as the Carbody does for its rail guidance. The wagon has
no lateral inertia (a 20 000 t train guided by the track).

The track under the bogies is either the host's own planar irregularity (track.py, the default)
or, with `trackFromInputs` = 1, the track another FMU gives through the inputs track1..4.x, .y,
.heading: the world position and heading of the real centre line at four points, as a
LocomotiveSection's trackProbe outputs with probes under this wagon's axles (docs/vehicle-host.md
§4.3), so that the wagon stands on the rails of the section ahead. The track at an axle is then
the line through the nearest point, y(s) = y_p + tan(heading_p) (s - x_p): inputs are held over
a step, so the position at the step's end comes from the points the master gave before it
(in the braking train section 4's after its own step); its error, y'' d^2 / 2 with d the axle's
distance from the point (there the coupler's deflection since the start, below 0.1 m), shows
as the jump of the track under the wagon from one step's points to the next, measured in
scenarios/README.md.

Input: the load of the coupler ahead (this body is that coupler's side b). An optional
braking force (`brakingForce`, default 0: only the locomotives brake in the paper's dynamic
braking) acts over the same ramp as the Carbody's.

Integration: semi-implicit Euler with the input held over the step (see carbody.py); y and
yaw follow from the new x.
"""

import math

from hostbase import INPUT, OUTPUT, PARAMETER, LongitudinalHost
from track import declare_parameters, host_alignment, under_bogies


class ProbedTrack:
    """The track given as points (x, y, heading) of its centre line, world frame: `at(s)` is the
    line through the point nearest s, as Alignment.at returns it, (y, dy/ds)."""

    def __init__(self, points):
        self.points = points

    def at(self, s):
        x, y, heading = min(self.points, key=lambda p: abs(p[0] - s))
        slope = math.tan(heading)
        return y + slope * (s - x), slope


TRACK_POINTS = ("1", "2", "3", "4")


class Wagon(LongitudinalHost):
    author = "CouplerDraftGear project"
    description = "Simplified freight train: one longitudinal DOF, laterally following the track"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        P = PARAMETER
        self.real("mass", P, 20000e3, "mass [kg]")
        self.real("x0", P, 0.0, "initial longitudinal position of the reference point [m]")
        self.real("v0", P, 60.0 / 3.6, "initial speed [m/s]")
        self.real("fullBrakingForce", P, 0.0, "full braking force [N] (0: unbraked)")
        self.real("brakeStart", P, 2.0, "braking ramp starts [s]")
        self.real("brakeFull", P, 12.0, "braking ramp reaches full force [s]")
        self.real("bogieHalfBase", P, 5.4, "bogie centre distance from the reference point [m]")
        self.real("axleHalfBase", P, 1.3, "axle distance from the bogie centre [m]")
        declare_parameters(self, P)
        self.integer("trackFromInputs", 0, "1: the track under the bogies is given by the inputs track1..4.* "
                     "(e.g. a LocomotiveSection's trackProbe outputs); 0: this host's own irregularity")
        for n in TRACK_POINTS:
            self.real(f"track{n}.x", INPUT, 0.0, f"track point {n}: world x of the centre line [m]")
            self.real(f"track{n}.y", INPUT, 0.0, f"track point {n}: world y of the centre line [m]")
            self.real(f"track{n}.heading", INPUT, 0.0, f"track point {n}: heading of the centre line [rad]")
        for comp, unit in (("Fx", "N"), ("Fy", "N"), ("Mz", "N m")):
            self.real(f"front.{comp}", INPUT, 0.0, f"front coupler load {comp} on this body [{unit}], world frame")
        self.real("x", OUTPUT, 0.0, "reference point x [m]")
        self.real("vx", OUTPUT, 0.0, "reference point vx [m/s]")
        self.real("y", OUTPUT, 0.0, "reference point y [m]: the track under the bogies")
        self.real("yaw", OUTPUT, 0.0, "yaw [rad]: the track under the bogies")
        self.real("vy", OUTPUT, 0.0, "reference point vy [m/s]")
        self.real("wz", OUTPUT, 0.0, "yaw rate [rad/s]")
        for name in ("z", "roll", "pitch", "vz", "wx", "wy"):
            self.real(name, OUTPUT, 0.0, f"{name}: 0 (planar model)", constant=True)
        O = OUTPUT
        self.real("kineticEnergy", O, 0.0, "kinetic energy [J]")
        self.real("storedEnergy", O, 0.0, "stored energy [J] (none)", constant=True)
        self.real("dissipatedEnergy", O, 0.0, "dissipated energy [J] (none)", constant=True)
        self.real("brakingWork", O, 0.0, "work done against the braking force [J]")
        self.real("brakingImpulse", O, 0.0, "time integral of the braking force [N s]")
        self.real("brakingForce", O, 0.0, "current braking force [N]")
        self.real("momentum", O, 0.0, "longitudinal momentum [kg m/s]")
        self.real("guidanceImpulse", O, 0.0, "longitudinal impulse of the track guidance (Fy Y' + Mz Psi') [N s]")

    def _lateral(self, x):
        """(Y, Psi, dY/dx, dPsi/dx) at reference position x."""
        if self.trackFromInputs:
            d = self.__dict__
            track = ProbedTrack([(d[f"track{n}_x"], d[f"track{n}_y"], d[f"track{n}_heading"]) for n in TRACK_POINTS])
        elif self._track is None:
            return 0.0, 0.0, 0.0, 0.0
        else:
            track = self._track
        lb = self.bogieHalfBase
        ys, ss = under_bogies(track, x, lb, self.axleHalfBase)
        psi = math.asin((ys[0] - ys[1]) / (2.0 * lb))
        return 0.5 * (ys[0] + ys[1]), psi, 0.5 * (ss[0] + ss[1]), (ss[0] - ss[1]) / (2.0 * lb * math.cos(psi))

    def _publish(self):
        super()._publish()
        y, psi, dy, dpsi = self._lateral(self._x)
        self._slopes = (dy, dpsi)
        self.y = y
        self.yaw = psi
        self.vy = dy * self._vx
        self.wz = dpsi * self._vx

    def initial_state(self):
        self.brakingWork = 0.0
        self.brakingImpulse = 0.0
        self.guidanceImpulse = 0.0
        self._track = host_alignment(self)
        super().initial_state()

    def _braking_force(self, t):
        if t <= self.brakeStart:
            return 0.0
        if t >= self.brakeFull:
            return self.fullBrakingForce
        return self.fullBrakingForce * (t - self.brakeStart) / (self.brakeFull - self.brakeStart)

    def do_step(self, current_time, step_size):
        h = step_size
        fb = self._braking_force(current_time + 0.5 * h) if self._vx > 0.0 else 0.0
        dy, dpsi = self._slopes
        guidance = self.front_Fy * dy + self.front_Mz * dpsi
        v_mean = self._advance(self.front_Fx + guidance - fb, h)
        self.guidanceImpulse += guidance * h
        self.brakingWork += fb * h * v_mean
        self.brakingImpulse += fb * h
        self.brakingForce = fb
        return True
