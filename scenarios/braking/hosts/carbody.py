"""`Carbody`: one locomotive section for the braking train (scenarios/README.md), a pythonfmu FMI 2.0
co-simulation FMU.

Degrees of freedom (straight track, world frame x forward, y left, yaw counter-clockwise):
- carbody: longitudinal x, lateral y, yaw psi (mass `mass`, yaw inertia `yawInertia`);
- two bogies (front at +bogieHalfBase, rear at -bogieHalfBase along the carbody), each with
  its own lateral DOF (mass `bogieMass`); longitudinally the bogies move with the carbody, so
  the x DOF carries mass + 2 bogieMass;
- per bogie one massless wheelset node w (both wheelsets lumped) with a first-order state.

Force elements per bogie j (l_j = +/-bogieHalfBase):
- secondary, carbody to bogie, on the deflection d_j = y + l_j sin(psi) - yb_j:
  spring units*k2 (1.04 MN/m), a stop closing after secondaryGap = 60 mm with
  secondaryStopStiffness = 20 MN/m (our choice: 20 x the spring, stiff enough that the 60 mm
  is a hard limit, as the paper's theory assumes, and soft enough for 1 ms steps; a bogie
  between its stop and the primary is an 8 Hz mode), damper secondaryDamping = 31.4 kN s/m;
- primary, bogie to wheelset node: units*k1 = 28.96 MN/m;
- wheelset in gauge, node to track (u_j = w_j - track alignment under the bogie): free play
  +/-gaugePlay = 9 mm, then flangeStiffness = 50 MN/m, in parallel with the lateral creep
  damper creepDampers*f22/V = 4*10 MN/V (V the current speed, at least creepMinSpeed): a
  two-axle bogie has four wheel-rail contacts and f22 is per contact.

Track: lateral alignment irregularity (see track.py), the mean of the two axles of a bogie
(+/-axleHalfBase about its centre). The guidance force from the rail is normal to the rail,
so besides its lateral component (= the primary force) it has a longitudinal component
(primary force x track slope) on x: the stationary rail then does no work, and the energy
balance closes without a track term (its tiny impulse is output as guidanceImpulse).

Braking: brakingForcePerAxle x axles, ramped linearly from 0 at brakeStart to full at
brakeFull, then held; split equally over the two bogies, whose traction rods sit at
+/-bogieHalfBase on the carbody centre line, so the split adds no net yaw moment.

Inputs: coupler loads on this body from the coupler FMUs, world frame: `front.*` from the
coupler ahead (this body is its side b), `rear.*` from the coupler behind (side a); forces
Fx, Fy [N] and moment Mz about this body's reference point [N m].

Integration over a doStep of size h (no substeps): semi-implicit (symplectic) Euler with the
inputs held: velocities from the forces at the start of the step, then positions from the
new velocities, then the wheelset nodes by implicit Euler (solved exactly, the gauge element
being piecewise linear). The symplectic update is what keeps the explicit exchange with the
stiff couplers energy-stable (holding the loads and integrating exactly would add energy
every step, a growth of (omega h)^2/2 per step). Energy bookkeeping uses the same discrete
velocities, so that braking work and damper losses are exactly their share of the discrete
kinetic-energy change: W += F h (v_n + v_n+1)/2.
"""

import math

from hostbase import INPUT, OUTPUT, PARAMETER, HostSlave
from track import declare_parameters, host_alignment, under_bogies


class Carbody(HostSlave):
    author = "CouplerDraftGear project"
    description = "Locomotive carbody section: x, y, yaw, two laterally sprung bogies, creep and gauge, braking"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        P = PARAMETER
        self.real("mass", P, 100e3, "carbody mass [kg]")
        self.real("yawInertia", P, 2.6e6, "carbody yaw inertia [kg m2]")
        self.real("bogieMass", P, 20e3, "mass of one bogie [kg] (lateral DOF; also moves longitudinally with the carbody)")
        self.real("bogieHalfBase", P, 5.4, "bogie centre distance from the carbody centre B'/2 [m]")
        self.real("axleHalfBase", P, 1.3, "axle distance from the bogie centre [m] (wheelbase 2.6 m)")
        self.real("primaryStiffness", P, 7.24e6, "k1 per unit [N/m]")
        self.real("secondaryStiffness", P, 0.26e6, "k2 per unit [N/m]")
        self.real("suspensionUnits", P, 4.0, "units in parallel per bogie, primary and secondary")
        self.real("secondaryGap", P, 0.060, "secondary lateral deflection at which the stop closes [m]")
        self.real("secondaryStopStiffness", P, 20e6, "stiffness of the secondary lateral stop beyond the gap [N/m]")
        self.real("secondaryDamping", P, 31.4e3, "secondary lateral damper per bogie [N s/m]")
        self.real("gaugePlay", P, 0.009, "free lateral play of the wheelset in the gauge [m]")
        self.real("flangeStiffness", P, 50e6, "flange contact stiffness beyond the play [N/m]")
        self.real("creepCoefficient", P, 10e6, "lateral creep coefficient f22 [N]")
        self.real("creepDampers", P, 4.0, "the creep damper is creepDampers * f22 / V per bogie (4 wheel-rail contacts)")
        self.real("creepMinSpeed", P, 1.0, "lower bound of V in the creep damper [m/s]")
        self.real("brakingForcePerAxle", P, 75e3, "full braking force per axle [N]")
        self.real("axles", P, 4.0, "braked axles of this section")
        self.real("brakeStart", P, 2.0, "braking ramp starts [s]")
        self.real("brakeFull", P, 12.0, "braking ramp reaches full force [s]")
        self.real("x0", P, 0.0, "initial longitudinal position of the reference point (carbody centre) [m]")
        self.real("v0", P, 60.0 / 3.6, "initial speed [m/s]")
        declare_parameters(self, P)
        self.late_reporting_parameter()

        for end in ("front", "rear"):
            for comp, unit in (("Fx", "N"), ("Fy", "N"), ("Mz", "N m")):
                self.real(f"{end}.{comp}", INPUT, 0.0, f"{end} coupler load {comp} on this body [{unit}], world frame")

        self.planar_outputs("carbody")
        O = OUTPUT
        self.real("kineticEnergy", O, 0.0, "kinetic energy of carbody and bogies [J]")
        self.real("storedEnergy", O, 0.0, "energy stored in the secondary, stop, primary and flange springs [J]")
        self.real("dissipatedEnergy", O, 0.0, "energy dissipated by the secondary dampers and the creep dampers [J]")
        self.real("brakingWork", O, 0.0, "work done against the braking force (>= 0) [J]")
        self.real("brakingImpulse", O, 0.0, "time integral of the braking force (>= 0) [N s]")
        self.real("brakingForce", O, 0.0, "current braking force (>= 0, acting backwards) [N]")
        self.real("momentum", O, 0.0, "longitudinal momentum of carbody and bogies [kg m/s]")
        self.real("guidanceImpulse", O, 0.0, "longitudinal impulse of the rail guidance force [N s]")
        for b in ("frontBogie", "rearBogie"):
            self.real(f"{b}.y", O, 0.0, f"{b} lateral position [m]")
            self.real(f"{b}.secondaryDeflection", O, 0.0, "carbody minus bogie lateral position at the bogie [m]")
            self.real(f"{b}.gaugeDeflection", O, 0.0, "wheelset node minus track alignment [m]")
            self.real(f"{b}.trackY", O, 0.0, "track alignment under the bogie [m]")

    # ---------------------------------------------------------------- set-up
    def initial_state(self):
        self._units = self.suspensionUnits
        self._k2 = self._units * self.secondaryStiffness
        self._kp = self._units * self.primaryStiffness
        self._mx = self.mass + 2.0 * self.bogieMass
        self._lb = self.bogieHalfBase
        self._track = host_alignment(self)
        self._x = self.x0
        self._vx = self.v0
        # Start in equilibrium on the track: wheelset nodes on the rail, primary and
        # secondary undeflected, lateral velocities following the track at speed v0.
        yt, slope = self._track_under(self._x)
        self._yt = yt
        self._slope = slope
        self._yb = list(yt)
        self._vyb = [self.v0 * slope[0], self.v0 * slope[1]]
        self._u = [0.0, 0.0]
        lb = self._lb
        self._psi = math.asin((self._yb[0] - self._yb[1]) / (2.0 * lb))
        self._y = 0.5 * (self._yb[0] + self._yb[1])
        self._vy = 0.5 * (self._vyb[0] + self._vyb[1])
        self._r = (self._vyb[0] - self._vyb[1]) / (2.0 * lb * math.cos(self._psi))
        self.dissipatedEnergy = 0.0
        self.brakingWork = 0.0
        self.brakingImpulse = 0.0
        self.guidanceImpulse = 0.0
        self._publish(0.0)

    def _track_under(self, x):
        """Track alignment and slope under both bogies (mean of their two axles)."""
        return under_bogies(self._track, x, self._lb, self.axleHalfBase)

    def _braking_force(self, t):
        full = self.brakingForcePerAxle * self.axles
        if t <= self.brakeStart:
            return 0.0
        if t >= self.brakeFull:
            return full
        return full * (t - self.brakeStart) / (self.brakeFull - self.brakeStart)

    def _stop(self, d):
        gap = self.secondaryGap
        if d > gap:
            return self.secondaryStopStiffness * (d - gap)
        if d < -gap:
            return self.secondaryStopStiffness * (d + gap)
        return 0.0

    # ---------------------------------------------------------------- step
    def do_step(self, current_time, step_size):
        h = step_size
        lb = self._lb
        k2 = self._k2
        kp = self._kp
        c2 = self.secondaryDamping
        mb = self.bogieMass
        x, vx, y, vy, psi, r = self._x, self._vx, self._y, self._vy, self._psi, self._r
        yb0, yb1 = self._yb
        vb0, vb1 = self._vyb
        u0, u1 = self._u
        yt0, yt1 = self._yt
        sl0, sl1 = self._slope
        sp = math.sin(psi)
        cp = math.cos(psi)

        # Forces at the start of the step.
        d0 = y + lb * sp - yb0
        d1 = y - lb * sp - yb1
        dd0 = vy + lb * cp * r - vb0
        dd1 = vy - lb * cp * r - vb1
        fd0 = c2 * dd0
        fd1 = c2 * dd1
        s0 = k2 * d0 + self._stop(d0) + fd0  # on the bogie (+), on the carbody (-)
        s1 = k2 * d1 + self._stop(d1) + fd1
        fp0 = kp * (yb0 - yt0 - u0)  # primary: on the bogie (-)
        fp1 = kp * (yb1 - yt1 - u1)
        fg = fp0 * sl0 + fp1 * sl1  # longitudinal component of the rail guidance force
        fb = self._braking_force(current_time + 0.5 * h) if vx > 0.0 else 0.0
        fx = self.front_Fx + self.rear_Fx - fb + fg
        fy = self.front_Fy + self.rear_Fy - s0 - s1
        mz = self.front_Mz + self.rear_Mz - cp * lb * (s0 - s1)

        # Velocities, then positions (semi-implicit Euler).
        vx_n = vx + h * fx / self._mx
        vy_n = vy + h * fy / self.mass
        r_n = r + h * mz / self.yawInertia
        vb0_n = vb0 + h * (s0 - fp0) / mb
        vb1_n = vb1 + h * (s1 - fp1) / mb

        self.brakingWork += fb * h * 0.5 * (vx + vx_n)
        self.brakingImpulse += fb * h
        self.guidanceImpulse += fg * h
        dd0_n = vy_n + lb * cp * r_n - vb0_n
        dd1_n = vy_n - lb * cp * r_n - vb1_n
        dissipated = fd0 * h * 0.5 * (dd0 + dd0_n) + fd1 * h * 0.5 * (dd1 + dd1_n)

        x += h * vx_n
        y += h * vy_n
        psi += h * r_n
        yb0 += h * vb0_n
        yb1 += h * vb1_n

        # Wheelset nodes: implicit Euler of c u' = kp (yb - yt - u) - G(u).
        (yt0, yt1), (sl0, sl1) = self._track_under(x)
        c = self.creepDampers * self.creepCoefficient / max(vx_n, self.creepMinSpeed)
        a = c / h + kp
        kf = self.flangeStiffness
        g = self.gaugePlay
        new_u = []
        for u, yb, yt in ((u0, yb0, yt0), (u1, yb1, yt1)):
            rhs = c / h * u + kp * (yb - yt)
            un = rhs / a
            if un > g:
                un = (rhs + kf * g) / (a + kf)
            elif un < -g:
                un = (rhs - kf * g) / (a + kf)
            dissipated += c * (un - u) ** 2 / h
            new_u.append(un)
        self.dissipatedEnergy += dissipated

        self._x, self._vx, self._y, self._vy, self._psi, self._r = x, vx_n, y, vy_n, psi, r_n
        self._yb = [yb0, yb1]
        self._vyb = [vb0_n, vb1_n]
        self._u = new_u
        self._yt = [yt0, yt1]
        self._slope = [sl0, sl1]
        self.brakingForce = fb
        self._publish(current_time + h)
        return True

    def _publish(self, t):
        lb = self._lb
        self.x, self.y, self.yaw = self._x, self._y, self._psi
        self.vx, self.vy, self.wz = self._vx, self._vy, self._r
        mb = self.bogieMass
        self.kineticEnergy = 0.5 * (
            self._mx * self._vx**2
            + self.mass * self._vy**2
            + self.yawInertia * self._r**2
            + mb * (self._vyb[0] ** 2 + self._vyb[1] ** 2)
        )
        self.momentum = self._mx * self._vx
        sp = math.sin(self._psi)
        stored = 0.0
        ks = self.secondaryStopStiffness
        gap = self.secondaryGap
        kf = self.flangeStiffness
        play = self.gaugePlay
        names = ("frontBogie", "rearBogie")
        for j, l in enumerate((lb, -lb)):
            d = self._y + l * sp - self._yb[j]
            p = self._yb[j] - self._yt[j] - self._u[j]
            over = max(abs(d) - gap, 0.0)
            flange = max(abs(self._u[j]) - play, 0.0)
            stored += 0.5 * (self._k2 * d * d + ks * over * over + self._kp * p * p + kf * flange * flange)
            setattr(self, f"{names[j]}_y", self._yb[j])
            setattr(self, f"{names[j]}_secondaryDeflection", d)
            setattr(self, f"{names[j]}_gaugeDeflection", self._u[j])
            setattr(self, f"{names[j]}_trackY", self._yt[j])
        self.storedEnergy = stored
