"""The car of :func:`ridebands.simulate_nonlinear` in its loop's form (layer 4).

:class:`NonlinearCar` holds the velocity-form model ẋ = A·x + B_r·q̇ + B_f·f with the element
forces f = [u; w] as inputs — u (one per corner) the suspension forces between body and wheel
(the damper's departure −(c − c_passive)·v from the passive damper, the bump stop, the
actuator), w at each wheel the force that cancels the tire's pull when the contact force would
be negative (docs/reference.md §14) — and the signals the elements read, linear in the state:
sig = Wxᵀ·x = [v, L_x, d, ż_body, ż_wheel] per corner (relative velocity, the tire load less
its road term L = L_x − C_t·q̇, suspension deflection, the body point's and the wheel's
velocities), the accelerations [z̈_body, z̈_wheel] = Wa_xᵀ·x + Wa_rᵀ·q̇ + Wa_fᵀ·f.
:class:`Signals` is what a control law sees of them at a sampling instant.
"""

from __future__ import annotations

import numpy as np

from .checks import renamed
from .errors import ParameterError
from .nonlinear import Nonlinearities, corner_damping
from .vehicles import VehicleParameters
from .vehicles._base import assemble

__all__ = ["Signals", "NonlinearCar"]


class Signals:
    """What a control law sees at a sampling instant (arrays (n_runs, n_corners) per corner,
    corners in the order of ``car.wheels.names``).

    Parameters
    ----------
    vehicle : NonlinearCar
    t : float
    x : ndarray (n_runs, n)
    sig : dict
        Name → array of the attributes below.

    Attributes
    ----------
    t : float
        Time, s.
    defl, tire_defl : ndarray
        Suspension and tire deflections, m.
    rel_vel, body_vel, wheel_vel : ndarray
        ż_body − ż_wheel, the body point's and the wheel's velocities above each corner, m/s.
    body_acc, wheel_acc : ndarray
        Accelerations of the body point and of the wheel, m/s² (with the forces of the past
        step: what an accelerometer reads just before the new command).
    tire_load : ndarray
        Dynamic tire load, N (positive when the contact force falls).
    x : ndarray (n_runs, n)
        The car's velocity-form states, named ``state_labels``.

    Examples
    --------
    >>> import numpy as np
    >>> import ridebands as rb
    >>> car = rb.QuarterCar()
    >>> seen = []
    >>> law = lambda t, s: seen.append(s.measure("defl_m").shape) or np.zeros((1, 1))
    >>> r = rb.simulate_nonlinear(car, np.linspace(0, 0.1, 101), np.zeros((1, 101)), law=law)
    >>> seen[0]
    (1,)
    """

    @renamed(car="vehicle")
    def __init__(self, vehicle: NonlinearCar, t, x, sig):
        self.t = t
        self.x = x
        self.state_labels = vehicle.state_labels
        self.corners = vehicle.corners
        for k, v in sig.items():
            setattr(self, k, v)

    def measure(self, name: str) -> np.ndarray:
        """One named signal (n_runs,): a state name, or a sensor of
        :class:`ridebands.synthesis.Sensors` (``acc_f_m``, ``defl_f_m``, ``wheel_acc_f_m``,
        ``pitch_rate_m``, ``roll_rate_m``; the ``_m`` suffix optional).

        Parameters
        ----------
        name : str
        """
        if name in self.state_labels:
            return self.x[:, self.state_labels.index(name)]
        base = name[:-2] if name.endswith("_m") else name
        for prefix, attr in (("wheel_acc", "wheel_acc"), ("acc", "body_acc"),
                             ("defl", "defl")):
            for i, c in enumerate(self.corners):
                if base == prefix + (f"_{c}" if c else ""):
                    return getattr(self, attr)[:, i]
        for rate, state in (("pitch_rate", "phi_c_dot"), ("roll_rate", "theta_c_dot")):
            if base == rate and state in self.state_labels:
                return self.x[:, self.state_labels.index(state)]
        raise ParameterError("measurement", name, "a state (" + ", ".join(self.state_labels)
                             + ") or a sensor acc_<corner>_m, defl_<corner>_m, "
                             "wheel_acc_<corner>_m, pitch_rate_m, roll_rate_m")


class NonlinearCar:
    """The matrices of a car and its elements for :func:`simulate_nonlinear` (velocity form).

    Parameters
    ----------
    vehicle : QuarterCar, HalfCar or FullCar
    elements : Nonlinearities

    Examples
    --------
    >>> import ridebands as rb
    >>> nc = NonlinearCar(rb.HalfCar(), rb.Nonlinearities())
    >>> nc.corners, nc.model.input_labels
    (['f', 'r'], ['q_f_dot', 'q_r_dot', 'u_f', 'u_r'])
    """

    @renamed(car="vehicle")
    def __init__(self, vehicle: VehicleParameters, elements: Nonlinearities):
        mech = vehicle.mechanics()
        self.vehicle, self.elements = vehicle, elements
        self.model = assemble(mech, True, "velocity")
        c, n = mech.E.shape
        self.nc, self.ng = c, n
        self.corners = list(vehicle.wheels.names)
        self.state_labels = list(self.model.state_labels)
        A = np.asarray(self.model.A, float)
        B = np.asarray(self.model.B, float)
        Minv = np.diag(1.0 / np.diag(mech.M))
        S = np.zeros((c, n))
        S[:, n - c:] = np.eye(c)
        Bw = np.zeros((A.shape[0], c))
        Bw[2 * c:] = Minv @ S.T
        self.A = A
        self.Br = B[:, :c]
        self.Bf = np.hstack([B[:, c:], Bw])  # forces [u (c), w (c)]
        self.C = np.asarray(self.model.C, float)
        Dw = np.zeros((self.C.shape[0], c))
        Dw[-c:] = -np.eye(c)  # tire output: the real dynamic load L − w
        n_acc = self.C.shape[0] - 2 * c
        racc = np.array([r for _, r in mech.accel_outputs])
        Dw[:n_acc] = racc @ Minv @ S.T
        D = np.asarray(self.model.D, float)
        self.Dr, self.Df = D[:, :c], np.hstack([D[:, c:], Dw])
        self.output_labels = list(self.model.output_labels)
        Eb = mech.E.copy()
        Eb[:, n - c:] = 0.0
        self.E, self.Eb, self.S = mech.E, Eb, S
        self.Kt, self.Ct = mech.Kt.astype(float), mech.Ct.astype(float)
        self.static = np.asarray(vehicle.static_tire_loads, float)
        self.c_nom = corner_damping(vehicle)
        self.Agg = A[2 * c:]  # ġ̇ = Agg·x + Bgr·q̇ + Bgf·f
        self.Bgr, self.Bgf = self.Br[2 * c:], self.Bf[2 * c:]
        # signals linear in the state: [v, L_x (tire load less its road term), d, body
        # velocity, wheel velocity] = x·Wx; accelerations [body, wheel] = x·Wa_x + q̇·Wa_r +
        # f·Wa_f
        N = A.shape[0]
        Ev, Eb_, Sw, Lx, D_ = (np.zeros((N, c)) for _ in range(5))
        Ev[2 * c:], Eb_[2 * c:], Sw[2 * c:] = mech.E.T, Eb.T, S.T
        Lx[c:2 * c] = np.diag(self.Kt)
        Lx += Sw * self.Ct
        D_[:c] = np.eye(c)
        self.Wx = np.hstack([Ev, Lx, D_, Eb_, Sw])
        self.Wv_T = np.ascontiguousarray(self.Wx[:, 3 * c:].T)  # [body, wheel velocities]
        Pa = np.hstack([Eb.T, S.T])  # (n_g, 2c)
        self.Wa_x, self.Wa_r, self.Wa_f = self.Agg.T @ Pa, self.Bgr.T @ Pa, self.Bgf.T @ Pa
        self.Wa_xT, self.Wa_rT, self.Wa_fT = (np.ascontiguousarray(W.T) for W in
                                              (self.Wa_x, self.Wa_r, self.Wa_f))
        d = elements.damper
        if d is not None:
            self.c_lo, self.c_hi = d.limits(vehicle)


class _LazySignals(Signals):
    """Signals whose accelerations are computed only when a law reads them.

    The loop keeps every array corner-major, (c, R), so that an operation on one signal runs
    over contiguous memory; a law sees their transposes, (R, c), as documented."""

    def __init__(self, nc, t, xT, sigT, qdT, fT, ivel=None):
        c = nc.nc
        self.t, self.x, self.state_labels, self.corners = t, xT.T, nc.state_labels, nc.corners
        self.rel_vel, self.defl = sigT[:c].T, sigT[2 * c:3 * c].T
        if ivel is not None:  # the velocities in sig (else from the state when read)
            self.body_vel = sigT[ivel:ivel + c].T
            self.wheel_vel = sigT[ivel + c:ivel + 2 * c].T
        self.tire_defl = xT[c:2 * c].T
        self._nc, self._xT, self._sigT, self._qdT, self._fT, self._acc = (nc, xT, sigT, qdT,
                                                                         fT, None)

    def __getattr__(self, name):
        if name == "tire_load":
            c = self._nc.nc
            return (self._sigT[c:2 * c] - self._nc.Ct[:, None] * self._qdT).T
        if name in ("body_acc", "wheel_acc"):
            if self._acc is None:
                nc = self._nc
                self._acc = (nc.Wa_xT @ self._xT + nc.Wa_rT @ self._qdT
                             + nc.Wa_fT @ self._fT).T
            c = self._nc.nc
            return self._acc[:, :c] if name == "body_acc" else self._acc[:, c:]
        if name in ("body_vel", "wheel_vel"):
            nc = self._nc
            vel = (nc.Wv_T @ self._xT).T
            self.body_vel, self.wheel_vel = vel[:, :nc.nc], vel[:, nc.nc:]
            return getattr(self, name)
        raise AttributeError(name)
