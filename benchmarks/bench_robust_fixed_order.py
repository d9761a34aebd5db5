"""Prototype (#28): a fixed-order controller optimised directly over the two payload vertices.

min over (Ak, Bk, Ck) of the worst vertex's stationary a_v proxy (H2 norm of the ISO-weighted
seat rows, / its passive car), s.t. every lim_* row's H2 value at every vertex <= beta;
gradients by Lyapunov equations, SLSQP; warm starts: robust, h2-of. Then verified with the
study's exact a_v and time-domain check, and the guardian map.

Run: python benchmarks/bench_robust_fixed_order.py
"""

import dataclasses
import sys
import time

import numpy as np
import scipy.linalg as sla
import scipy.optimize as so

import ridebands as rb
from ridebands import comfort, stochastic, synthesis
from ridebands.errors import LimitViolation
from ridebands.synthesis import realistic as rl
from ridebands.synthesis.verify import verify_design

sc = rb.Scenario()
opts = sc.design_options("robust")
chk = sc.check()
c = sc.constraints
car = sc.vehicle
verts = sc.payload.vehicles(car)
act, sen, wts, speed, road = (opts[k] for k in ("actuator", "sensors", "comfort_weights",
                                                 "speed", "road"))
axes = comfort.seat_axes(car)
t = np.linspace(0.0, sc.duration, 701)
noisy = rl._noisy_check(chk, sen.channels(car))


def a_v(sys_, noise=None):
    return stochastic.comfort_value(sys_, axes, sc.road, sc.motion, t, delay=sc.delay,
                                    noise=noise)["a_v"]


def exact(K):
    out = []
    for v in verts:
        loop = rl.output_feedback_loop(v, K, act, sen, "vertex")
        noise = {f"n_{s}": a for s, a in sen.channels(v).items()
                 if f"n_{s}" in loop.input_labels}
        ratio = a_v(loop, noise) / a_v(rb.vehicle_model(v, road_input="velocity"))
        try:
            f = verify_design(loop, v, c, check=noisy)
            ok, peak = "yes", f.tire_load_ratio_peak
        except LimitViolation as e:
            ok = "no: " + ", ".join(f"{k} {x:.3f}" for k, (x, _) in e.broken.items())
            peak = None
        out.append((ratio, ok, peak))
    return out


# the a_v proxy's plant: the seat rows with the ISO factor alone (pitch weight 1)
wav = dataclasses.replace(wts, pitch=1.0, roll=1.0)


class Vertex:
    def __init__(self, v):
        P, nmeas, ncon, _ = rl._plant_of(v, c, act, sen, wav, speed, road)
        A, B, C, D = (np.asarray(x, float) for x in (P.A, P.B, P.C, P.D))
        nz = P.noutputs - nmeas
        nw = P.ninputs - ncon
        self.A, self.B1, self.B2 = A, B[:, :nw], B[:, nw:]
        self.C2, self.D21 = C[nz:], D[nz:, :nw]
        assert not np.any(D[nz:, nw:]), "D22"
        labels = list(P.output_labels)
        obj = [i for i, o in enumerate(labels[:nz]) if o.endswith("_ddot_w")]
        lim = [i for i, o in enumerate(labels[:nz]) if o.startswith("lim_")]
        self.lim_names = [labels[i] for i in lim]
        self.rows = [obj] + [[i] for i in lim]
        self.C1 = [C[r] for r in self.rows]
        self.D12 = [D[r][:, nw:] for r in self.rows]
        assert not np.any(D[:nz, :nw][obj + lim])
        self.n = A.shape[0]
        self.passive = self.values(np.zeros((0, 0)), np.zeros((0, self.C2.shape[0])),
                                   np.zeros((self.B2.shape[1], 0)))[0][0]

    def values(self, Ak, Bk, Ck, grad=False):
        n, nk = self.n, Ak.shape[0]
        Acl = np.block([[self.A, self.B2 @ Ck], [Bk @ self.C2, Ak]])
        if np.max(np.linalg.eigvals(Acl).real) >= -c.margin:
            return None
        Bcl = np.vstack([self.B1, Bk @ self.D21])
        X = sla.solve_continuous_lyapunov(Acl, -Bcl @ Bcl.T)
        vals, grads = [], []
        for C1, D12 in zip(self.C1, self.D12, strict=True):
            Ccl = np.hstack([C1, D12 @ Ck])
            vals.append(float(np.trace(Ccl @ X @ Ccl.T)))
            if grad:
                Y = sla.solve_continuous_lyapunov(Acl.T, -Ccl.T @ Ccl)
                GA = 2 * Y @ X
                GB = 2 * Y @ Bcl
                GC = 2 * Ccl @ X
                gAk = GA[n:, n:]
                gBk = GA[n:, :n] @ self.C2.T + GB[n:] @ self.D21.T
                gCk = self.B2.T @ GA[:n, n:] + D12.T @ GC[:, n:]
                grads.append((gAk, gBk, gCk))
        return vals, grads


V = [Vertex(v) for v in verts]


# the controller's model: the comfort plant interpolated in 1/m between the vertices (its A
# and B are affine in 1/m); theta = 0 light vertex, 1 heavy vertex
_PL = [rl._plant_of(v, c, act, sen, wav, speed, road) for v in verts]
_NM, _NC = _PL[0][1], _PL[0][2]
_MOD = [(np.asarray(P.A, float), np.asarray(P.B, float)[:, -_NC:],
         np.asarray(P.C, float)[-_NM:]) for P, *_ in _PL]


def model(theta):
    return [(1 - theta) * a + theta * b for a, b in zip(*_MOD, strict=True)]


def theta_of(vehicle):
    inv = [1 / rl._mass_ratio(v, car) for v in verts]
    return (inv[0] - 1 / rl._mass_ratio(vehicle, car)) / (inv[0] - inv[1])


def run(K0, theta0, beta, label, maxiter=300, method="SLSQP"):
    """Observer-form controller Ak = A(θ) + B2(θ)·Ck − Bk·C2(θ) + E0 (E0 makes the warm start
    exact), free Bk, Ck, θ."""
    Ak0, Bk0, Ck0 = (np.asarray(x, float) for x in (K0.A, K0.B, K0.C))
    assert not np.any(np.asarray(K0.D))
    nk, ny, nu = Ak0.shape[0], Bk0.shape[1], Ck0.shape[0]
    # elementwise scales: a unit step is a relative change of each entry
    sB, sC = (np.abs(x) + 1e-3 * np.abs(x).max() for x in (Bk0, Ck0))
    T0 = TS = 1.0  # t = T0 + TS·x[-1], set below
    A_, B2_, C2_ = model(theta0)
    E0 = Ak0 - (A_ + B2_ @ Ck0 - Bk0 @ C2_)
    dA, dB2, dC2 = (b - a for a, b in zip(*_MOD, strict=True))

    def unpack(x):
        b = Bk0 + x[:nk * ny].reshape(nk, ny) * sB
        cc = Ck0 + x[nk * ny:nk * ny + nu * nk].reshape(nu, nk) * sC
        th = x[-2]
        A_, B2_, C2_ = model(th)
        return A_ + B2_ @ cc - b @ C2_ + E0, b, cc, th

    cache = {}
    best = [np.inf, None]

    def evalx(x):
        key = x.tobytes()
        if key not in cache:
            a, b, cc, th = unpack(x)
            cache.clear()
            r = cache[key] = [vx.values(a, b, cc, grad=True) for vx in V]
            if all(v is not None for v in r):
                worst = max(vals[0] / vx.passive ** 2 for vx, (vals, _) in zip(V, r, strict=True))
                ok = all(v <= beta[nm] ** 2 for vx, (vals, _) in zip(V, r, strict=True)
                         for nm, v in zip(vx.lim_names, vals[1:], strict=True))
                if ok and worst < best[0]:
                    best[:] = [worst, (a, b, cc, th)]
        return cache[key]

    def gvec(g, x):
        _, b, cc, th = unpack(x)
        _, B2_, C2_ = model(th)
        gA, gB, gC = g
        gb = gB - gA @ C2_.T
        gc = gC + B2_.T @ gA
        gth = np.sum(gA * (dA + dB2 @ cc - b @ dC2))
        return np.concatenate([(gb * sB).ravel(), (gc * sC).ravel(), [gth, 0.0]])

    m = len(V[0].rows)

    def cons(x):
        r = evalx(x)
        if any(v is None for v in r):
            return -np.ones(len(V) * m)
        out = []
        for vx, (vals, _) in zip(V, r, strict=True):
            out.append(T0 + TS * x[-1] - vals[0] / vx.passive ** 2)
            out += [beta[vi] ** 2 - v for vi, v in zip(vx.lim_names, vals[1:], strict=True)]
        return np.array(out)

    def jac(x):
        r = evalx(x)
        if any(v is None for v in r):
            return np.zeros((len(V) * m, x.size))
        rows = []
        for vx, (_, grads) in zip(V, r, strict=True):
            g = -gvec(grads[0], x) / vx.passive ** 2
            g[-1] = TS
            rows.append(g)
            rows += [-gvec(gg, x) for gg in grads[1:]]
        return np.array(rows)

    x0 = np.concatenate([np.zeros(nk * ny + nu * nk), [theta0, 0.0]])
    r0 = evalx(x0)
    T0 = max(vals[0] / vx.passive ** 2 for vx, (vals, _) in zip(V, r0, strict=True)) * 1.001
    TS = T_STEP
    t0 = time.perf_counter()
    f = (lambda x: x[-1])
    fj = (lambda x: np.eye(1, x.size, x.size - 1)[0])
    if method == "SLSQP":
        res = so.minimize(f, x0, jac=fj, constraints=[{"type": "ineq", "fun": cons, "jac": jac}],
                          method="SLSQP", options={"maxiter": maxiter, "ftol": 1e-10})
    else:
        res = so.minimize(f, x0, jac=fj, hess=lambda x: np.zeros((x.size, x.size)),
                          constraints=[so.NonlinearConstraint(cons, 0.0, np.inf, jac=jac,
                                                              hess=so.BFGS())],
                          method="trust-constr",
                          options={"maxiter": maxiter, "initial_tr_radius": 0.01, "verbose": VERB})
    dt = time.perf_counter() - t0
    if best[1] is None:
        print(f"{label}: {res.message}: no feasible point", flush=True)
        return None
    a, b, cc, th = best[1]
    import control

    K = control.ss(a, b, cc, np.zeros((nu, ny)), inputs=list(K0.input_labels),
                   outputs=list(K0.output_labels))
    print(f"{label}: {res.message} ({res.nit} it, {dt:.1f} s): proxy worst ratio "
          f"{np.sqrt(T0):.4f} -> {np.sqrt(best[0]):.4f}, theta {th:.3f}", flush=True)
    return K


def proxy(K):
    a, b, cc = (np.asarray(x, float) for x in (K.A, K.B, K.C))
    out = []
    for vx in V:
        vals, _ = vx.values(a, b, cc)
        out.append((np.sqrt(vals[0]) / vx.passive,
                    {nm: np.sqrt(x) for nm, x in zip(vx.lim_names, vals[1:], strict=True)}))
    return out


if __name__ == "__main__":
    t0 = time.perf_counter()
    designs = {m: synthesis.design(m, car, c, check=chk, **sc.design_options(m))
               for m in ("h2-of", "robust")}
    print(f"designs {time.perf_counter() - t0:.1f} s")
    for m, d in designs.items():
        for (pr, lims), (ex, ok, peak) in zip(proxy(d.controller), exact(d.controller),
                                              strict=True):
            print(m, f"proxy {pr:.4f} exact {ex:.4f} {ok} peak {peak}",
                  {k: round(x, 3) for k, x in lims.items()})
    # the proxy is proportional to the exact a_v ratio at each vertex (the comfort plant's
    # passive car is not the study's): calibrate each vertex's passive on the robust design
    for vx, (pr, _), (ex, _, _) in zip(V, proxy(designs["robust"].controller),
                                       exact(designs["robust"].controller), strict=True):
        vx.passive *= pr / ex
    for m, d in designs.items():
        print(m, "calibrated proxy", [round(pr, 4) for pr, _ in proxy(d.controller)])
    beta_load = float(sys.argv[1]) if len(sys.argv) > 1 else 0.93
    METHOD = sys.argv[2] if len(sys.argv) > 2 else "SLSQP"
    T_STEP = float(sys.argv[3]) if len(sys.argv) > 3 else 0.01
    VERB = int(sys.argv[4]) if len(sys.argv) > 4 else 0
    th0 = {"robust": theta_of(verts[1]), "h2-of": theta_of(car)}
    for start in ("robust", "h2-of"):
        beta = {nm: (beta_load if "load" in nm else 1.0) for nm in V[0].lim_names}
        K = run(designs[start].controller, th0[start], beta,
                f"from {start}, beta_load {beta_load}", method=METHOD)
        if K is None:
            continue
        for (pr, lims), (ex, ok, peak) in zip(proxy(K), exact(K), strict=True):
            print("  ", f"proxy {pr:.4f} exact {ex:.4f} {ok} peak {peak}",
                  {k: round(x, 3) for k, x in lims.items()})
        cert = rl.payload_stability(car, K, act, sen, sc.payload, c.margin)
        print("   guardian:", cert["certified"], cert["status"])
