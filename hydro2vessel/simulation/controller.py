"""Controllers for the simulator (simulation.md §6).

Any controller is an object with

* ``n_states`` and ``initial_state(t, eta, nu) -> x_c``;
* ``output(t, x_c, eta, nu) -> tau`` (n-vector, body axes, N and N m);
* ``derivative(t, x_c, eta, nu) -> dx_c/dt`` (continuous-time form, used by RK4);
* optionally ``step(t, x_c, eta, nu, h) -> x_c`` (its own discrete update; otherwise RK4 on
  ``derivative`` with the measurement held over the step), ``output_and_derivative(t, x_c, eta,
  nu)`` (both from one evaluation, for the RK4 stages) and ``record(t, x_c) -> dict``.

:func:`as_controller` also accepts a plain callable ``tau(t, eta, nu)``. :class:`DPController`
is the example: Fossen's third-order reference filter, PID on NED position and heading with
gains by pole placement on the low-frequency model M_RB + A(0), anti-windup under saturation,
and a Butterworth low-pass wave filter on the measurements. :class:`ConstantForce` is a constant
external load.
"""

from __future__ import annotations

import numpy as np

from ..constants import TWO_PI
from ..errors import Hydro2VesselError



def wrap(angle):
    """Angle wrapped to [-pi, pi)."""
    if isinstance(angle, float):
        return (angle + np.pi) % TWO_PI - np.pi
    return np.mod(np.asarray(angle) + np.pi, TWO_PI) - np.pi


def rk4_held(controller, t, x, eta, nu, h):
    """One RK4 step of the controller state with the measurement held."""
    f = controller.derivative
    k1 = f(t, x, eta, nu)
    k2 = f(t + h / 2, x + h / 2 * k1, eta, nu)
    k3 = f(t + h / 2, x + h / 2 * k2, eta, nu)
    k4 = f(t + h, x + h * k3, eta, nu)
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


class FunctionController:
    """A stateless controller from a callable tau(t, eta, nu)."""

    n_states = 0

    def __init__(self, function, n: int):
        self.function, self.n = function, n

    def initial_state(self, t, eta, nu):
        return np.zeros(0)

    def output(self, t, x, eta, nu):
        tau = np.asarray(self.function(t, eta, nu), float).ravel()
        if tau.size != self.n:
            raise Hydro2VesselError(f"the control callable returned {tau.size} values; expected {self.n}")
        return tau

    def derivative(self, t, x, eta, nu):
        return np.zeros(0)

    def step(self, t, x, eta, nu, h):
        return x


def as_controller(obj, n: int):
    if obj is None:
        return None
    if all(hasattr(obj, a) for a in ("n_states", "initial_state", "output", "derivative")):
        return obj
    if callable(obj):
        return FunctionController(obj, n)
    raise Hydro2VesselError("a controller must be a callable tau(t, eta, nu) or implement n_states, "
                            "initial_state, output and derivative")


class ConstantForce:
    """A constant external load (6-vector), in body axes (``frame="body"``) or as a horizontal
    force fixed in NED (``frame="ned"``), rotated into body axes with the heading."""

    def __init__(self, tau, frame: str = "body"):
        self.tau = np.asarray(tau, float)
        if frame not in ("body", "ned"):
            raise Hydro2VesselError(f"external force frame must be 'body' or 'ned', not {frame!r}")
        self.frame = frame

    def __call__(self, k, eta, nu):
        if self.frame == "body":
            return self.tau
        c, s = np.cos(eta[5]), np.sin(eta[5])
        out = self.tau.copy()
        out[0], out[1] = c * self.tau[0] + s * self.tau[1], -s * self.tau[0] + c * self.tau[1]
        return out


def pole_placement_gains(mass, damping, bandwidth, zeta):
    """K_p = M w_n^2, K_d = 2 zeta w_n M - D (>= 0), K_i = K_p w_n / 10, per DOF (simulation.md §6)."""
    mass, damping = np.asarray(mass, float), np.asarray(damping, float)
    wn = bandwidth / np.sqrt(1 - 2 * zeta**2 + np.sqrt(4 * zeta**4 - 4 * zeta**2 + 2))
    Kp = mass * wn**2
    Kd = np.maximum(2 * zeta * wn * mass - damping, 0.0)
    Ki = Kp * wn / 10.0
    return Kp, Kd, Ki, wn


def _butterworth(order: int, cutoff: float):
    """State-space (A, B, C) of a unity-gain Butterworth low-pass of order 1 or 2."""
    w = cutoff
    if order == 1:
        return np.array([[-w]]), np.array([[w]]), np.array([[1.0]])
    if order == 2:
        return (np.array([[0.0, 1.0], [-w**2, -np.sqrt(2) * w]]), np.array([[0.0], [w**2]]),
                np.array([[1.0, 0.0]]))
    raise Hydro2VesselError(f"wave filter order must be 1 or 2, not {order}")


def _zoh(A, B, h):
    """Zero-order-hold discretisation (Phi, Gamma) of x' = A x + B u."""
    from .integrate import exact_discretisation
    Phi, Gamma0, _ = exact_discretisation(A, B, h)
    return Phi, Gamma0


class DPController:
    """DP PID on NED position and heading with a reference filter (simulation.md §6).

    Acts on surge, sway and yaw of one body (DOF indices ``dofs``, default 0, 1, 5). Gains by pole
    placement from ``mass`` = M_RB,ii + A_ii(0) and ``damping`` = B_lin,ii with bandwidth
    ``bandwidth`` (rad/s; default a 120 s closed-loop period) and ratio ``zeta``. ``setpoint``:
    [N, E, psi] (m, m, rad); ``setpoints``: optional list of (time, [N, E, psi]) steps.
    ``saturation``: [X_max, Y_max, N_max] (N, N, N m) or None. ``wave_filter``: cut-off (rad/s)
    of the Butterworth low-pass on measured position/heading and velocities (None: no filter).
    """

    def __init__(self, *, n: int, mass, damping, setpoint=(0.0, 0.0, 0.0), setpoints=None,
                 dofs=(0, 1, 5), bandwidth: float = TWO_PI / 120.0, zeta: float = 0.9,
                 reference_periods=(100.0, 100.0, 60.0), reference_damping: float = 1.0,
                 saturation=None, wave_filter: float | None = None, filter_order: int = 2,
                 integral: bool = True, feedforward: bool = False, gains=None):
        self.n = n
        self.dofs = list(dofs)
        self.mass = np.asarray(mass, float)
        self.damping = np.asarray(damping, float)
        if gains is not None:
            self.Kp, self.Kd, self.Ki = (np.asarray(g, float) for g in gains)
            self.omega_n = None
        else:
            self.Kp, self.Kd, self.Ki, self.omega_n = pole_placement_gains(self.mass, self.damping, bandwidth, zeta)
        if not integral:
            self.Ki = np.zeros(3)
        self.bandwidth, self.zeta = bandwidth, zeta
        self.schedule = sorted([(float(t), np.asarray(sp, float)) for t, sp in (setpoints or [])],
                               key=lambda item: item[0])
        self.setpoint = np.asarray(setpoint, float)
        self.w_ref = TWO_PI / np.asarray(reference_periods, float)
        self.z_ref = float(reference_damping)
        self.saturation = None if saturation is None else np.asarray(saturation, float)
        self.wave_filter = wave_filter
        self.filter_order = filter_order
        self.feedforward = feedforward
        # state layout: reference (3 x [eta_d, eta_d', eta_d'']), integrators (3), filter (6 x order)
        self.nf = filter_order if wave_filter else 0
        self.n_states = 9 + 3 + 6 * self.nf
        if wave_filter:
            self.Af, self.Bf, self.Cf = _butterworth(filter_order, wave_filter)
        self._discrete = {}

    # -- helpers ------------------------------------------------------------------------------
    def target(self, t):
        sp = self.setpoint
        for time, value in self.schedule:
            if t >= time:
                sp = value
        return sp

    def _split(self, x):
        ref = x[:9].reshape(3, 3)          # rows: N, E, psi; columns: value, rate, acceleration
        integ = x[9:12]
        filt = x[12:].reshape(6, self.nf) if self.nf else None
        return ref, integ, filt

    def _measure(self, eta, nu):
        # eta of the controlled body: [N, E, D, phi, theta, psi] at indices dofs (0, 1, 5 of its block)
        i, j, k = self.dofs
        return np.array([eta[i], eta[j], eta[k], nu[i], nu[j], nu[k]])

    def _filtered(self, filt, y):
        return y if filt is None else filt[:, 0]

    def _ref_input(self, t, ref):
        r = self.target(t).copy()
        r[2] = ref[2, 0] + wrap(float(r[2] - ref[2, 0]))  # heading steps along the shortest angle
        return r

    def _errors(self, ref, y):
        N, E, psi, u, v, r = y
        c, s = np.cos(psi), np.sin(psi)
        dN, dE = N - ref[0, 0], E - ref[1, 0]
        e = np.array([c * dN + s * dE, -s * dN + c * dE, wrap(float(psi - ref[2, 0]))])
        vN, vE = ref[0, 1], ref[1, 1]
        edot = np.array([u - (c * vN + s * vE), v - (-s * vN + c * vE), r - ref[2, 1]])
        return e, edot, c, s

    def _law(self, ref, integ, y):
        e, edot, c, s = self._errors(ref, y)
        tau3 = -self.Kp * e - self.Kd * edot - self.Ki * integ
        if self.feedforward:
            aN, aE = ref[0, 2], ref[1, 2]
            tau3 = tau3 + self.mass * np.array([c * aN + s * aE, -s * aN + c * aE, ref[2, 2]])
        unsat = tau3
        if self.saturation is not None:
            tau3 = np.clip(tau3, -self.saturation, self.saturation)
        return tau3, unsat, e

    def _integrator_rate(self, e, unsat):
        rate = e.copy()
        if self.saturation is not None:
            # anti-windup: do not integrate further into saturation
            winding = (np.abs(unsat) > self.saturation) & (np.sign(-self.Ki * e) == np.sign(unsat))
            rate[winding] = 0.0
        return rate

    # -- controller protocol ------------------------------------------------------------------
    def initial_state(self, t, eta, nu):
        y = self._measure(eta, nu)
        x = np.zeros(self.n_states)
        ref, _, filt = self._split(x)
        ref[:, 0] = y[:3]
        if filt is not None:
            filt[:, 0] = y
        return x

    def output(self, t, x, eta, nu):
        return self.output_and_derivative(t, x, eta, nu)[0]

    def derivative(self, t, x, eta, nu):
        return self.output_and_derivative(t, x, eta, nu)[1]

    def output_and_derivative(self, t, x, eta, nu):
        """(output, derivative) from one evaluation of the control law (RK4 needs both per stage)."""
        ref, integ, filt = self._split(x)
        ym = self._measure(eta, nu)
        y = self._filtered(filt, ym)
        r = self._ref_input(t, ref)
        w, z = self.w_ref, self.z_ref
        dref = np.empty_like(ref)
        dref[:, 0] = ref[:, 1]
        dref[:, 1] = ref[:, 2]
        dref[:, 2] = w**3 * (r - ref[:, 0]) - (2 * z + 1) * w**2 * ref[:, 1] - (2 * z + 1) * w * ref[:, 2]
        tau3, unsat, e = self._law(ref, integ, y)
        out = [dref.ravel(), self._integrator_rate(e, unsat)]
        if filt is not None:
            out.append((filt @ self.Af.T + ym[:, None] * self.Bf[:, 0][None, :]).ravel())
        tau = np.zeros(self.n)
        tau[self.dofs] = tau3
        return tau, np.concatenate(out)

    def _discretised(self, h):
        if h not in self._discrete:
            Phi_ref, Gam_ref = np.zeros((9, 9)), np.zeros((9, 3))
            for i, w in enumerate(self.w_ref):
                z = self.z_ref
                A = np.array([[0, 1, 0], [0, 0, 1], [-w**3, -(2 * z + 1) * w**2, -(2 * z + 1) * w]])
                Phi, Gam = _zoh(A, np.array([[0], [0], [w**3]]), h)
                Phi_ref[3 * i:3 * i + 3, 3 * i:3 * i + 3] = Phi
                Gam_ref[3 * i:3 * i + 3, i] = Gam[:, 0]
            filt = None
            if self.nf:
                Phi, Gam = _zoh(self.Af, self.Bf, h)
                filt = (np.ascontiguousarray(Phi.T), Gam[:, 0])
            self._discrete[h] = (Phi_ref, Gam_ref, filt)
        return self._discrete[h]

    def update(self, t, x, eta, nu, h):
        """(tau at t, state at t + h): the control law and the exact zero-order-hold update of
        the linear filters (reference model, wave filter); integrator by the rectangle rule."""
        Phi_ref, Gam_ref, filt_d = self._discretised(h)
        ref, integ, filt = self._split(x)
        ym = self._measure(eta, nu)
        y = self._filtered(filt, ym)
        r = self._ref_input(t, ref)
        tau3, unsat, e = self._law(ref, integ, y)
        new = np.empty_like(x)
        new[:9] = Phi_ref @ x[:9] + Gam_ref @ r
        new[9:12] = integ + h * self._integrator_rate(e, unsat)
        if filt is not None:
            PhiT, Gam = filt_d
            new[12:] = (filt @ PhiT + ym[:, None] * Gam[None, :]).ravel()
        tau = np.zeros(self.n)
        tau[self.dofs] = tau3
        return tau, new

    def step(self, t, x, eta, nu, h):
        return self.update(t, x, eta, nu, h)[1]

    def record(self, t, x):
        ref, _, _ = self._split(x)
        return {"reference": ref.copy()}

    def describe(self) -> dict:
        return {"controller": "DP PID with 3rd-order reference filter", "Kp": self.Kp, "Kd": self.Kd,
                "Ki": self.Ki, "bandwidth": self.bandwidth, "zeta": self.zeta,
                "reference_periods": TWO_PI / self.w_ref, "wave_filter_cutoff": self.wave_filter or 0.0,
                "saturation": self.saturation if self.saturation is not None else "none"}
