"""The batched loop of :func:`ridebands.simulate_nonlinear` over time (layer 4): the car
exact over each step by PTIM, the element forces as inputs over it, the law sampled at each
step's start; every array corner- or state-major, (·, n_runs).

Over a step of Δt from x_k, with the road q̇ linear (or at its Gauss points) and the forces f(t):

    x_{k+1} = T·x_k + (road's particular solution) + ∫₀^Δt e^{A(Δt−σ)}·B_f·f(σ) dσ

* Order 2: f linear between f_k and f_{k+1}: x_{k+1} = T·x_k + p + G_s·f_k + G_1·(f_{k+1} − f_k)
  (predictor with f held, f_{k+1} evaluated there, one corrector).
* Order 4: f the cubic Hermite interpolant of the values and rates d = Δt·ḟ at both ends:
  x_{k+1} = T·x_k + p + K0·f_k + K1·d_k + K2·f_{k+1} + K3·d_{k+1}
  (:func:`ridebands.ptim.hermite_kernels`); the rates from the car's equations (ẏ of the
  signals v, L_x, d) and the valve's exact ċ. The end predicted from the start and the past
  step's cubic (Taylor with its 2nd and 3rd derivatives: f1 = f0 + d0 + 5·(fp0 − fp1) +
  2·dp0 + 3·dp1, d1 = d0 + 12·(fp0 − fp1) + 5·dp0 + 7·dp1), evaluated there, corrected once
  (PEC: the next step's start takes the corrector's rates; its forces are evaluated at the
  corrected state, and its rates too after a switch, at the first step and where the law moves
  the forces). The start part, the road's and the predicted end's signals are one product
  each: [T, K0, K1, road]·[x; f0; d0; q̇].

Switches inside a step: :mod:`ridebands.nonlinear_events`.
"""

from __future__ import annotations

import math

import numpy as np

from . import ptim
from .errors import SimulationError
from .nonlinear_car import NonlinearCar, _LazySignals
from .nonlinear_events import _events, _kink4, _ramp_series


class _Kernels:
    """The PTIM kernels of one step: the car's transition T and the road's (GL3 or linear
    over the step); the forces' linear kernels G0, G1 and ramp series (order 2), or their
    Hermite kernels KH (order 4)."""

    def __init__(self, nc: NonlinearCar, dt: float, method: str, order: int = 2):
        A = nc.A
        self.order, self.A, self.Bf = order, A, nc.Bf
        if order == 4:
            self.KH = ptim.hermite_kernels(A, nc.Bf, dt)[1]
        if method == "gl3":
            self.T, K = ptim.gl3_kernels(A, nc.Br, dt)
            self.K = [np.asarray(Ki) for Ki in K]
        else:
            self.T, G0r, G1r = ptim.linear_kernels(A, nc.Br, dt)
            self.G0r, self.G1r = G0r, G1r
        _, self.G0, self.G1 = ptim.linear_kernels(A, nc.Bf, dt)
        self.Gs = self.G0 + self.G1
        self.Rj = _ramp_series(A, nc.Bf, dt)
        self.method = method


def _any_corner(a):
    """(a[0] | a[1] | …) of a boolean (c, R) array: a reduction over the short first axis
    that stays on contiguous rows."""
    out = a[0].copy()
    for row in a[1:]:
        out |= row
    return out


def _run(nc: NonlinearCar, kern: _Kernels, law, kind, t, dt, u, ug, x0, names, all_names, Y,
         X, ev, events):
    """The batched loop over time. Every array is corner- (or state-) major, (·, R)."""
    el = nc.elements
    R, c, S1 = u.shape
    S = S1 - 1
    WxT = np.ascontiguousarray(nc.Wx.T)
    ord4 = kern.order == 4
    ivel = 3 * c  # the rows of the body's and the wheel's velocities in sig
    if ord4:  # the signals the forces and their rates read: [v, L_x, d, dt·(v̇, L̇_x, ḋ)]
        # (the rates' road part Dyr·q̇ comes with the step's product; the body's and the
        # wheel's velocities, for a law only, from the state when it reads them)
        WxT = np.vstack([WxT[:3 * c], dt * (WxT[:3 * c] @ nc.A)])
        ivel = None
        Dyr = dt * (WxT[:3 * c] @ nc.Br)
    n = kern.T.shape[0]
    # the state and the signals sig = Wxᵀ·x advanced together: z = [x; sig]
    TW, GsW, G1W = (np.vstack([M, WxT @ M]) for M in (kern.T, kern.Gs, kern.G1))
    rows = [all_names.index(nm) for nm in names]
    n_lin = len(nc.output_labels)
    damper, bump, contact = el.damper, el.bump_stop, el.contact
    act = el.actuator if (el.actuator is not None and el.actuator.active) else None
    if law is not None and hasattr(law, "reset"):
        law.reset(R, dt)
    tire_damped = bool(np.any(nc.Ct))
    Ct, static = nc.Ct[:, None], np.asarray(nc.static, float)[:, None]
    # steps advanced per block of road terms and outputs: about 2 MB of them (cache-sized)
    block = int(np.clip(2e6 // (8.0 * R * (nc.A.shape[0] + 5 * c)), 8, 512))

    if kern.method == "gl3":
        KW = [np.vstack([Ki, WxT @ Ki]) for Ki in kern.K]
    else:
        G0rW, G1rW = np.vstack([kern.G0r, WxT @ kern.G0r]), np.vstack([kern.G1r,
                                                                        WxT @ kern.G1r])

    def particular(k0, k1):
        """The road's particular solutions of steps k0 … k1 − 1 and their signals,
        (n + 5c, k1 − k0, R): one product for the block."""
        if kern.method == "gl3":
            P = sum(KW[i] @ np.transpose(ug[:, :, k0:k1, i], (1, 2, 0)).reshape(c, -1)
                    for i in range(3))
        else:
            P = G0rW @ qd_flat[:, k0 * R:k1 * R] + G1rW @ qd_flat[:, (k0 + 1) * R:(k1 + 1) * R]
        return P.reshape(-1, k1 - k0, R)

    def sig_of(x, qd):
        """The signals of states x (n, ·) with the road velocities qd (c, ·)."""
        sig = WxT @ x
        if ord4:
            sig[3 * c:6 * c] += Dyr @ qd
        return sig

    qd_cm = np.ascontiguousarray(np.transpose(u, (1, 2, 0)))  # (c, S + 1, R)
    qd_flat = qd_cm.reshape(c, -1)
    x = np.ascontiguousarray(np.asarray(x0, dtype=float).T)  # (n, R)
    if damper is not None:
        alpha = damper.valve_factor(dt)
        c_lo, c_hi = np.asarray(nc.c_lo)[:, None], np.asarray(nc.c_hi)[:, None]
        c_nom, ratio = np.asarray(nc.c_nom)[:, None], damper.compression_ratio
        cf = np.broadcast_to(np.clip(c_nom, c_lo, c_hi), (c, R)).copy()
    else:
        cf = None
    aforce = np.zeros((c, R))
    any_force = damper is not None or bump is not None or contact or kind is not None
    f_zero = np.zeros((2 * c, R))
    n_air, n_bump, n_sat = np.zeros(R), np.zeros(R), np.zeros(R)

    def forces(sig, qd, cf, af, out=None, s_contact=None):
        """Element forces f = [u; w] (2c, R) from the signals sig = Wxᵀ·x (the contact's
        switching functions ``s_contact`` when they are known: w = max(s, 0))."""
        if not any_force:
            return f_zero if sig.shape[1] == R else np.zeros((2 * c, sig.shape[1]))
        f = np.empty((2 * c, sig.shape[1])) if out is None else out
        fu = f[:c]
        if damper is not None:
            v = sig[:c]
            ce = cf if ratio == 1.0 else np.where(v < 0, cf * ratio, cf)
            np.multiply(c_nom - ce, v, out=fu)
        else:
            fu[...] = 0.0
        if bump is not None:
            fu += bump.force(sig[2 * c:3 * c])
        if kind == "force":
            fu += af
        if contact:
            if s_contact is None:
                L = sig[c:2 * c] - Ct * qd if tire_damped else sig[c:2 * c]
                np.subtract(L, static, out=f[c:])
                s_contact = f[c:]
            np.maximum(s_contact, 0.0, out=f[c:])
        else:
            f[c:] = 0.0
        return f

    def switches(sig, qd):
        """Switching functions (k, R): contact (c), rebound stop (c), compression stop (c)."""
        parts = []
        if contact:
            L = sig[c:2 * c] - Ct * qd if tire_damped else sig[c:2 * c]
            parts.append(L - static)
        if bump is not None:
            d = sig[2 * c:3 * c]
            parts += [d - bump.rebound, -d - bump.compression]
        return (parts[0] if len(parts) == 1 else np.vstack(parts)) if parts else None

    sw_cols = np.array(([c + i for i in range(c)] if contact else [])
                       + (list(range(c)) * 2 if bump is not None else []), dtype=int)
    # each element force is gain·max(s, 0) of its switching function s
    sw_gain = np.array(([1.0] * c if contact else [])
                       + ([-bump.stiffness] * c + [bump.stiffness] * c if bump is not None
                          else []))

    # the fourth-order step: every element force taken as the cubic Hermite interpolant of
    # its values and rates at the step's ends (integrated exactly), a kink located on the
    # cubic of its switching function
    if ord4:
        KH = kern.KH
        KW01, KW23 = (np.vstack([M, WxT @ M]) for M in (np.hstack([KH[0], KH[1]]),
                                                         np.hstack([KH[2], KH[3]])))
        # the step's start part and the road's in one product: [T, K0, K1, road]·[x; f0;
        # dt·ḟ0; road] (the road's velocities at the step's ends, or at its Gauss points and
        # end; the road's part of the rates at the end, Dyr·q̇1, folded in)
        Dpad = np.zeros((TW.shape[0], c))
        Dpad[n + 3 * c:n + 6 * c] = Dyr
        road_cols = (KW + [Dpad] if kern.method == "gl3" else [G0rW, G1rW + Dpad])
        TK01 = np.hstack([TW, KW01] + road_cols)
        # [x; f0; dt·ḟ0; road] (zero forces without elements)
        XF = np.zeros((n + 4 * c + len(road_cols) * c, R))
        XFr = XF[n + 4 * c:].reshape(len(road_cols), c, R)
        # the predicted end needs the rows the forces and their rates read: sig[:6c]
        KW23p = np.ascontiguousarray(KW23[n:n + 6 * c])
        # H = [f; dt·ḟ] of the past step's start and of its end, the predictor's history; the
        # end's are this step's FD1 until the corrector writes them
        H = np.zeros((8 * c, R))
        FD0, Hp0, FD1 = XF[n:n + 4 * c], H[:4 * c], H[4 * c:]
        I2 = np.eye(2 * c)
        PH = np.block([[5 * I2, 2 * I2, -5 * I2, 3 * I2], [12 * I2, 5 * I2, -12 * I2, 7 * I2]])
        FD1p = np.empty((4 * c, R))
        Z, Bz = np.empty((n + WxT.shape[0], R)), np.empty((n + WxT.shape[0], R))
        Zp = np.empty((6 * c, R))
        Dyf = dt * (WxT[:3 * c] @ nc.Bf)

        def predict():
            """[f1; dt·ḟ1] of the step's end, predicted (into FD1p): Taylor from the start
            with the 2nd and 3rd derivatives of the past step's cubic,
            f1 = f0 + d0 + 5·(fp0 − fp1) + 2·dp0 + 3·dp1, d1 = d0 + 12·(fp0 − fp1) + 5·dp0
            + 7·dp1 (d = dt·ḟ; p0, p1 the past step's start and end)."""
            f0, d0 = FD0[:2 * c], FD0[2 * c:]
            if not hist:
                np.add(f0, d0, out=FD1p[:2 * c])
                FD1p[2 * c:] = d0
                return
            np.matmul(PH, H, out=FD1p)  # the past step's part
            FD1p[:2 * c] += f0
            FD1p[:2 * c] += d0
            FD1p[2 * c:] += d0
        adt = (2 * math.pi * damper.valve_hz * dt if damper is not None and alpha > 0.0
               else 0.0)
        hist, redo = False, None

        def rates(sig, dqd, cfv, tgt, out):
            """dt·ḟ of the element forces into out[2c:] (out (4c, ·), f in out[:2c]);
            returns dt·ẏ of sig[:3c] (v, L_x, d)."""
            f, D = out[:2 * c], out[2 * c:]
            yd = Dyf @ f
            yd += sig[3 * c:6 * c]
            if damper is not None:
                v = sig[:c]
                mult = 1.0 if ratio == 1.0 else np.where(v < 0, ratio, 1.0)
                np.multiply(c_nom - (cfv if ratio == 1.0 else cfv * mult), yd[:c], out=D[:c])
                if adt:  # −dt·ċ·v, ċ = −a·(c − c_command)
                    D[:c] += (adt * mult if ratio != 1.0 else adt) * (cfv - tgt) * v
            else:
                D[:c] = 0.0
            if bump is not None:
                d = sig[2 * c:3 * c]
                D[:c] -= bump.stiffness * yd[2 * c:3 * c] * ((d > bump.rebound)
                                                            | (d < -bump.compression))
            if contact and f[c:].any():  # (no wheel off the road: no contact force)
                Ld = yd[c:2 * c] - Ct * dqd if tire_damped else yd[c:2 * c]
                np.multiply(Ld, f[c:] > 0, out=D[c:])
            else:
                D[c:] = 0.0
            return yd

        def sw_rate(yd, dqd):
            """dt·ṡ of the switching functions (the rows of ``switches``)."""
            parts = []
            if contact:
                parts.append(yd[c:2 * c] - Ct * dqd if tire_damped else yd[c:2 * c])
            if bump is not None:
                parts += [yd[2 * c:3 * c], -yd[2 * c:3 * c]]
            return np.vstack(parts)

        def _events4(flip, s0, Ds0, xn, base, qd1, cn, tgt, af, dqd, ev, tk):
            """The runs with a switch inside the step, again: the switching function's cubic
            (its values and rates dt·ṡ at both ends) gives the instant θ; the force's part
            beyond θ, integrated exactly (the kernels of the step's remainder), replaces
            its Hermite cubic; three passes re-evaluate the end."""
            runs = np.nonzero(flip.any(axis=0))[0]

            def sub(a):
                return a[:, runs] if isinstance(a, np.ndarray) and a.shape[-1] == R else a

            x1, b, q1, cn_s, tg_s, af_s, dq_s = (sub(a) for a in (xn, base, qd1, cn, tgt,
                                                                   af, dqd))
            s0s, D0s = s0[:, runs], Ds0[:, runs]
            on0 = s0s > 0
            fd = np.empty((4 * c, runs.size))
            for _ in range(3):
                sig1 = sig_of(x1, q1)
                forces(sig1, q1, cn_s, af_s, out=fd[:2 * c])
                yd1 = rates(sig1, dq_s, cn_s, tg_s, fd)
                s1, Ds1 = switches(sig1, q1), sw_rate(yd1, dq_s)
                x2 = b[:n] + KW23[:n] @ fd
                jj, rr = np.nonzero(on0 != (s1 > 0))
                if jj.size:
                    theta, dx = _kink4(kern, dt, s0s[jj, rr], D0s[jj, rr], s1[jj, rr],
                                       Ds1[jj, rr], sw_cols[jj], sw_gain[jj], on0[jj, rr])
                    np.add.at(x2.T, rr, dx)
                x1 = x2
            xn[:, runs] = x1
            if contact and jj.size:
                lift = (~on0[jj, rr]) & (sw_cols[jj] >= c)
                if lift.any():
                    r_, c_ = runs[rr[lift]], sw_cols[jj[lift]] - c
                    cur = ev["lift_off_time"][r_, c_]
                    ev["lift_off_time"][r_, c_] = np.where(np.isnan(cur),
                                                           tk + theta[lift] * dt, cur)
            return runs

    # outputs: the selected rows of the car's (from the states and forces kept over a block of
    # steps, one product per block), then the extras (per step)
    lin_rows = [r_ for r_ in rows if r_ < n_lin]
    order = [lin_rows.index(r_) if r_ < n_lin else len(lin_rows) + r_ - n_lin for r_ in rows]
    Csel, Dfsel = nc.C[lin_rows], nc.Df[lin_rows]
    Drsel = nc.Dr[lin_rows] if np.any(nc.Dr) else None
    xbuf, fbuf = np.empty((n, block, R)), np.empty((2 * c, block, R))
    only_lin = len(lin_rows) == len(rows)
    ebuf = None if only_lin else np.empty((block, len(all_names) - n_lin, R))

    def store(k, x, sig, qd, f, cf):
        j = k % block
        xbuf[:, j] = x
        if any_force:
            fbuf[:, j] = f
        if ebuf is not None:
            parts = []
            if kind == "force":
                parts.append(aforce)
            if damper is not None:
                v = sig[:c]
                ce = cf if ratio == 1.0 else np.where(v < 0, cf * ratio, cf)
                parts += [cf, -ce * v]
            if bump is not None:
                parts.append(bump.force(sig[2 * c:3 * c]))
            ebuf[j] = np.vstack(parts)
        if j == block - 1 or k == S:
            k0 = k - j
            b = j + 1
            y = Csel @ xbuf[:, :b].reshape(n, -1)  # (p, steps·R)
            if any_force:
                y += Dfsel @ fbuf[:, :b].reshape(2 * c, -1)
            if Drsel is not None:
                y += Drsel @ qd_flat[:, k0 * R:(k + 1) * R]
            y = y.reshape(-1, b, R)
            if ebuf is not None:
                y = np.concatenate([y, np.transpose(ebuf[:b], (1, 0, 2))], axis=0)[order]
            Y[:, :, k0:k + 1] = np.transpose(y, (0, 2, 1))
        if X is not None:
            X[:, :, k] = x

    first_cmd = True
    # order 4 takes the start's rates from the past step's corrector (PEC) but for
    # the first step, after a switch and where the law moves the forces
    reuse, pec = False, ord4 and any_force
    reuse_next = pec
    yd_end = tgt_prev = dqd_prev = None
    sig = sig_of(x, qd_cm[:, 0])
    s_now = switches(sig, qd_cm[:, 0]) if events else None
    pos_now = None if s_now is None else s_now > 0
    if damper is not None:
        c_lo_tol, c_hi_tol = c_lo - 1e-9, c_hi + 1e-9
    P = None
    for k in range(S + 1):
        if k % block == 0 and k < S:
            if not ord4:  # (order 4: the road is in the step's product)
                P = particular(k, min(S, k + block))
            if not np.all(np.isfinite(x)):
                raise SimulationError("law", f"a loop that diverged before t = {t[k]:g} s",
                                      "a law that keeps the loop stable (a dynamic controller "
                                      "that is unstable by itself diverges once its force is "
                                      "clipped)")
        qd = qd_cm[:, k]
        f_pre = forces(sig, qd, cf, aforce, out=FD0[:2 * c] if ord4 else None,
                       s_contact=s_now[:c] if contact and s_now is not None else None)
        if reuse:  # order 4: the start's rates those of the past step's corrector
            FD0[2 * c:] = FD1[2 * c:]
        store(k, x, sig, qd, f_pre, cf)
        if contact:  # the contact rows of the switching functions are the forces' signs
            air = _any_corner(f_pre[c:] > 0 if pos_now is None else pos_now[:c])
            ev["lift_off"] |= air
            n_air += air
        if bump is not None:
            touch = _any_corner(np.abs(sig[2 * c:3 * c] - 0.5 * (bump.rebound - bump.compression))
                                > 0.5 * (bump.rebound + bump.compression))
            ev["bump_stop"] |= touch
            n_bump += touch
        if k == S:
            break
        # the law, sampled at t_k, its command held over the step
        c_next = cf
        same_start = True  # the forces at the step's start are f_pre unless the law moved them
        if kind is not None:
            cmd = law(t[k], _LazySignals(nc, t[k], x, sig, qd, f_pre, ivel))
            if not isinstance(cmd, np.ndarray) or cmd.shape != (R, c):
                cmd = _command(cmd, R, c)
            cmd = cmd.T
            if k % 64 == 0 and not np.all(np.isfinite(cmd)):
                raise SimulationError("law", f"a non-finite command at t = {t[k]:g} s",
                                      "finite commands (a loop that keeps stable)")
            if kind == "damper":
                tgt = np.minimum(np.maximum(cmd, c_lo), c_hi)
                sat = _any_corner((cmd < c_lo_tol) | (cmd > c_hi_tol))
                if first_cmd or alpha == 0.0:
                    cf = tgt
                    same_start = False
                c_next = tgt if alpha == 0.0 else tgt + (cf - tgt) * alpha
            else:
                sat = None
                new = cmd
                if act is not None:
                    sat = np.zeros(R, bool)
                    if math.isfinite(act.rate_max):
                        step = act.rate_max * dt
                        dlt = new - aforce
                        sat |= _any_corner(np.abs(dlt) > step * (1 + 1e-12))
                        new = aforce + np.clip(dlt, -step, step)
                    if math.isfinite(act.force_max):
                        sat |= _any_corner(np.abs(new) > act.force_max * (1 + 1e-12))
                        new = np.clip(new, -act.force_max, act.force_max)
                aforce = np.ascontiguousarray(new)
                same_start = False
            first_cmd = False
            if sat is not None:
                ev["saturated"] |= sat
                n_sat += sat
        qd1 = qd_cm[:, k + 1]
        if ord4:
            dqd = qd1 - qd if tire_damped else None
            tgt_k = tgt if kind == "damper" else None
            if not same_start:
                forces(sig, qd, cf, aforce, out=FD0[:2 * c])
            if reuse and same_start:
                # the rates jump where the held command and the road's slope do
                yd0 = yd_end
                if adt:
                    v = sig[:c]
                    dlt = (tgt_prev - tgt_k) * v
                    if ratio != 1.0:
                        dlt *= np.where(v < 0, ratio, 1.0)
                    dlt *= adt
                    FD0[2 * c:3 * c] += dlt
                if contact and tire_damped and FD0[c:2 * c].any():
                    FD0[3 * c:] -= Ct * (dqd - dqd_prev) * (FD0[c:2 * c] > 0)
            else:
                yd0 = rates(sig, dqd, cf, tgt_k, FD0)
            tgt_prev, dqd_prev = tgt_k, dqd
            XF[:n] = x
            if kern.method == "gl3":
                XFr[:3] = np.transpose(ug[:, :, k, :], (2, 1, 0))
                XFr[3] = qd1
            else:
                XFr[0], XFr[1] = qd, qd1
            base = np.matmul(TK01, XF, out=Bz)
            if any_force:
                predict()  # the end predicted, its signals the forces read
                zp = np.matmul(KW23p, FD1p, out=Zp)
                zp += base[n:n + 6 * c]
                for i in range(1 if hist else 3):
                    zs = zp if i == 0 else Z[n:]
                    forces(zs, qd1, c_next, aforce, out=FD1[:2 * c])
                    yd_end = rates(zs, dqd, c_next, tgt_k, FD1)
                    np.matmul(KW23, FD1, out=Z)
                    Z += base
                if redo is not None:  # after a switch the past step is a poor predictor
                    zr, br = Z[:, redo], base[:, redo]
                    sub = [a[:, redo] if isinstance(a, np.ndarray) and a.shape[-1] == R
                           else a for a in (qd1, dqd, c_next, tgt_k, aforce)]
                    fd = np.empty((4 * c, redo.size))
                    for _ in range(2):
                        forces(zr[n:], sub[0], sub[2], sub[4], out=fd[:2 * c])
                        rates(zr[n:], sub[1], sub[2], sub[3], fd)
                        zr = br + KW23 @ fd
                    Z[:, redo], FD1[:, redo] = zr, fd
                    redo = None
                    reuse_next = False
                Hp0[...] = FD0  # (the end's are in FD1 already)
                hist = True
                z = Z
                reuse_next = reuse_next and same_start
            else:
                z = base
            xn, sig = z[:n], z[n:]
            if s_now is not None:
                s_new = switches(sig, qd1)
                pos_new = s_new > 0
                flip = pos_now != pos_new
                if flip.any():
                    reuse_next = False
                    xn = xn.copy()
                    redo = _events4(flip, s_now, sw_rate(yd0, dqd), xn, base, qd1, c_next,
                                    tgt_k, aforce, dqd, ev, t[k])
                    sig = sig_of(xn, qd1)
                    s_new = switches(sig, qd1)
                    pos_new = s_new > 0
                s_now, pos_now = s_new, pos_new
            x = xn
            cf = c_next
            reuse, reuse_next = reuse_next, pec
            continue
        # predictor with the forces of the step's start held, corrector with them linear
        f0 = f_pre if same_start else forces(sig, qd, cf, aforce)
        p = P[:, k % block]
        zp = TW @ x
        zp += p
        if any_force:
            zp += GsW @ f0
            f1 = forces(zp[n:], qd1, c_next, aforce)
            z = zp + G1W @ (f1 - f0)
        else:
            z = zp
        xn, sig = z[:n], z[n:]
        if s_now is not None:
            s_new = switches(sig, qd1)
            pos_new = s_new > 0
            flip = pos_now != pos_new
            if flip.any():
                out = _events(kern, dt, flip.T, s_now.T, s_new.T, switches(zp[n:], qd1).T,
                              sw_cols, sw_gain, xn.T,
                              lambda z_, q=qd1: switches(WxT @ z_.T, q).T, ev, t[k], c,
                              contact)
                xn = np.ascontiguousarray(out.T)
                sig = WxT @ xn
                s_new = switches(sig, qd1)
                pos_new = s_new > 0
            s_now, pos_now = s_new, pos_new
        x = xn
        cf = c_next
    S1f = float(S + 1)
    ev["airborne_fraction"][:] = n_air / S1f
    ev["bump_fraction"][:] = n_bump / S1f
    ev["saturation_fraction"][:] = n_sat / max(1.0, float(S))


def _command(cmd, R, c):
    cmd = np.asarray(cmd, dtype=float)
    if cmd.shape in ((c,), (1, c), ()):
        cmd = np.broadcast_to(cmd, (R, c))
    if cmd.shape != (R, c):
        raise SimulationError("law", f"a command of shape {np.shape(cmd)}",
                              f"shape ({R}, {c}): one value per run and corner")
    if not np.all(np.isfinite(cmd)):
        raise SimulationError("law", "a non-finite command", "finite commands")
    return cmd
