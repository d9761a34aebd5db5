"""Nonlinear elements, simulate_nonlinear, the semi-active laws and their statistics (#27),
each against an independent reference: the linear simulators, closed-form solutions and
scipy.integrate.solve_ivp on the same sampled-data loop."""

import math

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg
import scipy.optimize

import ridebands as rb
from ridebands import semiactive
from ridebands.errors import ParameterError, ParameterTypeError
from ridebands.nonlinear_stats import nonlinear_statistics, probability_band, tune_law
from ridebands.vehicles import vehicle_model

# -- an independent reference: solve_ivp on the sampled-data loop --------------------------


class _Sig:
    pass


def reference(car, t, U, law=None, damper=None, contact=True, bump=None, rtol=1e-9,
              method="DOP853"):
    """The car of vehicle_model (velocity form) with the elements written out physically —
    damper force −c(t)·v with the valve ODE ċ = −2π·f_v·(c − command), the contact force
    max(F_static − L, 0), the stop springs — integrated by solve_ivp over each sampling
    interval (the law's command held), with terminal events at every contact and stop switch
    (each armed only for a crossing away from its present side). Road velocities U (c, T)
    linear between samples, as simulate_nonlinear takes an array."""
    mech = car.mechanics()
    sys = vehicle_model(car, actuators=True, road_input="velocity")
    A, B = np.asarray(sys.A), np.asarray(sys.B)
    c, ng = mech.E.shape
    Br, Bu = B[:, :c], B[:, c:]
    S = np.zeros((c, ng))
    S[:, ng - c:] = np.eye(c)
    Bw = np.zeros_like(Bu)
    Bw[2 * c:] = np.diag(1 / np.diag(mech.M)) @ S.T
    Eb = mech.E.copy()
    Eb[:, ng - c:] = 0
    cnom = np.diag(mech.Cs)
    Fst = np.array(car.static_tire_loads)
    n = A.shape[0]
    dt = t[1] - t[0]
    if damper is not None:
        lo, hi = damper.c_min * cnom, damper.c_max * cnom
        a = 2 * np.pi * damper.valve_hz

    def rhs_x(tt, x, cv, k):
        v = mech.E @ x[2 * c:]
        fu = -(cv - cnom) * v if damper is not None else 0 * v
        if bump is not None:
            fu = fu + bump.force(x[:c])
        fw = np.maximum(mech.Kt * x[c:2 * c] - Fst, 0.0) if contact else 0 * v
        s = (tt - t[k]) / dt
        return A @ x + Br @ (U[:, k] * (1 - s) + U[:, k + 1] * s) + Bu @ fu + Bw @ fw

    evs = []
    for i in range(c):
        if contact:
            evs.append(lambda tt, z, i=i: mech.Kt[i] * z[c + i] - Fst[i])
        if bump is not None:
            evs.append(lambda tt, z, i=i: z[i] - bump.rebound)
            evs.append(lambda tt, z, i=i: -z[i] - bump.compression)

    def armed(z, f, tt):
        z1 = z + 1e-6 * f(tt, z)  # the side 1 µs ahead
        out = []
        for e in evs:
            def h(tt, zz, e=e):
                return e(tt, zz)
            h.terminal, h.direction = True, (1.0 if e(0.0, z1) < 0 else -1.0)
            out.append(h)
        return out

    x = rb.simulation._equilibrium(A, Br, U[:, :1].T)[0]
    cv = np.clip(cnom, lo, hi) if damper is not None else cnom
    xs = [x.copy()]
    for k in range(t.size - 1):
        tgt = cv
        if law is not None:
            gd = x[2 * c:]
            xdot = rhs_x(t[k], x, cv, k)
            sig = _Sig()
            sig.body_vel, sig.rel_vel = (Eb @ gd)[None], (mech.E @ gd)[None]
            sig.wheel_vel, sig.body_acc = (S @ gd)[None], (Eb @ xdot[2 * c:])[None]
            tgt = np.clip(np.asarray(law(t[k], sig)).reshape(c), lo, hi)
            if k == 0 or math.isinf(damper.valve_hz):
                cv = tgt

        def f(tt, z, k=k, tgt=tgt):
            dc = -a * (z[n:] - tgt) if damper is not None and math.isfinite(a) else 0 * tgt
            return np.concatenate([rhs_x(tt, z[:n], z[n:], k), dc])

        z = np.concatenate([x, cv])
        t0 = t[k]
        while True:
            sol = scipy.integrate.solve_ivp(f, (t0, t[k + 1]), z, method=method, rtol=rtol,
                                            atol=1e-14, events=armed(z, f, t0) or None)
            z = sol.y[:, -1]
            if sol.status == 1 and sol.t[-1] < t[k + 1] - 1e-13:
                t0 = sol.t[-1]
                continue
            break
        x, cv = z[:n], z[n:]
        xs.append(x.copy())
    return np.array(xs)


def bump_road(t, car, h=0.08, length=0.5, v=20.0, t0=0.05):
    """Road velocities (2, T) of a cosine bump of height h (m) and length (m) at v m/s under
    the front, then the rear wheel."""
    T = length / v
    out = []
    for lag in (0.0, car.wheelbase / v):
        s = (t - t0 - lag) / T
        out.append(np.where((s > 0) & (s < 1), h * np.pi / T * np.sin(2 * np.pi * s), 0.0))
    return np.array(out)


class SoftSkyhook:
    """A continuous skyhook (a sigmoid between c_min and c_max): the law is smooth in the
    state, so two integrations that differ by rounding make the same commands."""

    kind = "damper"

    def __init__(self, car, eps=1e-3):
        self.cn = rb.nonlinear.corner_damping(car)
        self.eps = eps

    def __call__(self, t, s):
        return self.cn * (0.2 + 2.8 / (1 + np.exp(-s.body_vel * s.rel_vel / self.eps)))


def _rel(x, ref):
    return float(np.max(np.max(np.abs(x - ref), axis=0) / np.max(np.abs(ref), axis=0)))


SEMI = rb.SemiActiveDamper(0.2, 3.0, valve_hz=15.0)


# -- elements ------------------------------------------------------------------------------


def test_elements_validate_and_are_off_by_default():
    assert not rb.Nonlinearities().active
    with pytest.raises(ParameterError, match="c_max"):
        rb.SemiActiveDamper(1.0, 0.5)
    with pytest.raises(ParameterError, match="valve_hz"):
        rb.SemiActiveDamper(0.2, 3.0, valve_hz=0.0)
    with pytest.raises(ParameterError, match="force_max"):
        rb.ActuatorLimits(force_max=-1.0)
    with pytest.raises(ParameterTypeError, match="damper"):
        rb.Nonlinearities(damper="cdc")
    with pytest.raises(ParameterError, match="actuator"):
        rb.Nonlinearities(damper=SEMI, actuator=rb.ActuatorLimits(100.0))
    bs = rb.BumpStop(1e5, 0.04, 0.06)
    assert bs.force([-0.05, 0.0, 0.05, 0.07]).tolist() == pytest.approx([1000.0, 0, 0, -1000.0])
    with pytest.raises(rb.ConfigError, match="semiactive.c_mx"):
        rb.SemiActiveDamper.from_dict({"c_mx": 3.0})
    assert math.isinf(rb.SemiActiveDamper.from_dict({"valve_hz": "ideal"}).valve_hz)


# -- reduction to the linear simulators ----------------------------------------------------


def test_inactive_equals_simulate_and_simulate_ensemble():
    """Every element off: the same kernels and recurrence as simulate (GL3 road) and
    simulate_ensemble (linear road), to 1e-10 of the response's size (rounding only)."""
    car = rb.HalfCar()
    t = np.arange(0, 3.0 + 1e-9, 1e-3)
    w = rb.wheel_inputs(rb.RoadProfile.iso8608("D", 80.0, seed=4), rb.ConstantAcceleration(2.0),
                        car)
    lin = rb.simulate(rb.half_car_model(car, road_input="velocity"), t, w)
    r = rb.simulate_nonlinear(car, t, w)
    assert _rel(r.outputs.T, lin.outputs.T) < 1e-10
    road = rb.RandomInputs("C", rb.ConstantSpeed(25.0), car, seed=7)
    ens = rb.simulate_ensemble(rb.half_car_model(car, road_input="velocity"), t, road,
                               n_runs=3, outputs=["z_c_ddot", "tire_r"])
    r = rb.simulate_nonlinear(car, t, road, n_runs=3, outputs=["z_c_ddot", "tire_r"])
    assert np.max(np.abs(r.y - ens.y)) < 1e-10 * np.max(np.abs(ens.y))
    assert not r.events["lift_off"].any()


def test_constant_damper_equals_the_linear_car_at_second_order():
    """A semi-active damper held at 2.5× equals the linear quarter car with c_s = 2.5·c_s;
    the error of the force linear over a step falls 4× per halving of the step."""
    car = rb.QuarterCar()
    stiff = car.replace(c_s=2.5 * car.c_s)
    w = rb.wheel_inputs(rb.RoadProfile.iso8608("C", 60.0, seed=1), rb.ConstantSpeed(15.0), car)
    law = lambda t, s: np.full_like(s.rel_vel, 2.5 * car.c_s)  # noqa: E731
    errs = []
    for dt in (2e-3, 1e-3, 5e-4):
        t = np.arange(0, 2.0 + 1e-9, dt)
        ref = rb.simulate(vehicle_model(stiff, road_input="velocity"), t, w)
        r = rb.simulate_nonlinear(car, t, w, law=law, elements=rb.Nonlinearities(damper=SEMI))
        errs.append(_rel(r.outputs[:3].T, ref.outputs.T))
    assert errs[-1] < 1e-4
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(orders > 1.8), orders


# -- events --------------------------------------------------------------------------------


def test_lift_off_instant_and_free_flight_are_analytic():
    """The road falls away at 4 m/s under a quarter car from rest: until lift-off the car is
    linear (x(t) by the matrix exponential of the system with the constant road velocity as
    a state); the lift-off instant is the root of k_t·e(t) = F_static; after it the wheel
    flies (no tire force: another exponential)."""
    car = rb.QuarterCar()
    sys = vehicle_model(car, road_input="velocity")
    A, B = np.asarray(sys.A), np.asarray(sys.B)
    n = A.shape[0]
    V = -4.0
    F = car.static_tire_loads[0]

    def lin(tt, A_, b_, x0):
        M = np.zeros((n + 1, n + 1))
        M[:n, :n], M[:n, n] = A_, b_
        return (scipy.linalg.expm(M * tt) @ np.append(x0, 1.0))[:n]

    x0 = np.zeros(n)
    g = lambda s: car.k_t * lin(s, A, B[:, 0] * V, x0)[1] - F  # noqa: E731
    grid = np.linspace(1e-6, 0.2, 401)
    i = int(np.argmax([g(s) > 0 for s in grid]))  # the first sign change
    t_lift = scipy.optimize.brentq(g, grid[i - 1], grid[i], xtol=1e-14)
    x_lift = lin(t_lift, A, B[:, 0] * V, x0)
    # in flight: the tire force k_t·e is cancelled, the static load F stays off
    A_free = A.copy()
    A_free[3, 1] = 0.0  # the wheel's acceleration no longer has −k_t·e/m_u
    b_free = B[:, 0] * V
    b_free[3] -= F / car.m_u  # and the static contact force is gone: −F_static relative to it
    errs, lift = [], []
    for dt in (1e-3, 5e-4):
        t = np.arange(0, 0.2 + 1e-9, dt)
        U = np.full((1, t.size), V)
        r = rb.simulate_nonlinear(car, t, U, initial_state=None, return_states=True,
                                  elements=rb.Nonlinearities(tire_contact=rb.TireContact()))
        lift.append(abs(r.events["lift_off_time"][0] - t_lift))
        k = int(np.ceil(t_lift / dt)) + 5
        tt = t[k:k + int(0.02 / dt)]
        exact = np.array([lin(s - t_lift, A_free, b_free, x_lift) for s in tt])
        # the wheel is airborne over these samples (the exact tire deflection beyond F/k_t)
        assert np.all(car.k_t * exact[:, 1] > F)
        errs.append(_rel(r.states[:, k:k + tt.size].T, exact))
    # located inside its step (linear interpolation of the tire load: O(dt²), 2e-6 s at 1 ms)
    assert lift[0] < 1e-5 and lift[1] < lift[0] / 2
    # the flight from the located instant: 3e-5 at 1 ms, second order in the step
    assert errs[0] < 1e-4 and errs[1] < errs[0] / 3
    # order=4: the instant located on the cubic of the tire load (4.7e-9 s at 1 ms), the
    # flight to 1e-10
    t = np.arange(0, 0.2 + 1e-9, 1e-3)
    r = rb.simulate_nonlinear(car, t, np.full((1, t.size), V), initial_state=None,
                              return_states=True, order=4,
                              elements=rb.Nonlinearities(tire_contact=rb.TireContact()))
    assert abs(r.events["lift_off_time"][0] - t_lift) < 2e-8
    k = int(np.ceil(t_lift / 1e-3)) + 5
    exact = np.array([lin(s - t_lift, A_free, b_free, x_lift) for s in t[k:k + 20]])
    assert _rel(r.states[:, k:k + 20].T, exact) < 1e-9


def test_semi_active_half_car_with_contact_loss_matches_solve_ivp():
    """A cosine bump 8 cm high at 20 m/s lifts both wheels of the semi-active half car
    (15 Hz valves); against solve_ivp (DOP853, rtol 1e-9, events) the states agree to
    5.6e-4 at 1 kHz with the default order 2 (the forces linear over a step) and to 4.4e-6
    with order=4 (their Hermite cubics) — the issue's 1e-5 at the Monte Carlo's step."""
    car = rb.HalfCar()
    t = np.arange(0, 0.3 + 1e-9, 1e-3)
    U = bump_road(t, car)
    nl = rb.Nonlinearities(damper=SEMI, tire_contact=rb.TireContact())
    X = reference(car, t, U, SoftSkyhook(car), SEMI)
    r = rb.simulate_nonlinear(car, t, U, law=SoftSkyhook(car), elements=nl, return_states=True)
    assert r.events["lift_off"] and np.all(np.isfinite(r.events["lift_off_time"]))
    assert _rel(r.states.T, X) < 1e-3
    r4 = rb.simulate_nonlinear(car, t, U, law=SoftSkyhook(car), elements=nl,
                               return_states=True, order=4)
    assert _rel(r4.states.T, X) < 1e-5
    # the same wheels leave the road at the same instants (to 1e-6 s)
    assert np.max(np.abs(r4.events["lift_off_time"] - r.events["lift_off_time"])) < 1e-4
    assert r4.events["airborne_fraction"] == pytest.approx(r.events["airborne_fraction"],
                                                           abs=2e-2)


@pytest.mark.parametrize("valve_hz", [15.0, math.inf])
def test_order_4_converges_at_fourth_order_with_contact_loss(valve_hz):
    """order=4 against solve_ivp (DOP853, rtol 1e-9, events) on the bump that lifts both
    wheels: the error falls about 16x per halving of the step (3.9 and 3.6 measured)."""
    car = rb.HalfCar()
    semi = rb.SemiActiveDamper(0.2, 3.0, valve_hz=valve_hz)
    nl = rb.Nonlinearities(damper=semi, tire_contact=rb.TireContact())
    errs = []
    for dt in (1e-3, 5e-4, 2.5e-4):
        t = np.arange(0, 0.3 + 1e-9, dt)
        U = bump_road(t, car)
        r = rb.simulate_nonlinear(car, t, U, law=SoftSkyhook(car), elements=nl,
                                  return_states=True, order=4)
        assert r.events["lift_off"]
        errs.append(_rel(r.states.T, reference(car, t, U, SoftSkyhook(car), semi)))
    assert errs[0] < 1e-5, errs
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(orders > 3.3), orders


def test_order_4_inactive_equals_simulate_and_the_bump_stop_matches_radau():
    car = rb.HalfCar()
    t = np.arange(0, 2.0 + 1e-9, 1e-3)
    w = rb.wheel_inputs(rb.RoadProfile.iso8608("D", 60.0, seed=4), rb.ConstantSpeed(20.0),
                        car)
    lin = rb.simulate(rb.half_car_model(car, road_input="velocity"), t, w)
    assert _rel(rb.simulate_nonlinear(car, t, w, order=4).outputs.T, lin.outputs.T) < 1e-10
    q = rb.QuarterCar()
    bs = rb.BumpStop(3e5, 0.02, 0.03)
    errs = []
    for dt in (1e-3, 5e-4):
        t = np.arange(0, 0.4 + 1e-9, dt)
        s = (t - 0.05) / 0.04
        U = np.where((s > 0) & (s < 1), 0.08 * np.pi / 0.04 * np.sin(2 * np.pi * s), 0.0)[None]
        r = rb.simulate_nonlinear(q, t, U, elements=rb.Nonlinearities(bump_stop=bs),
                                  return_states=True, order=4)
        assert r.events["bump_stop"]
        errs.append(_rel(r.states.T, reference(q, t, U, contact=False, bump=bs,
                                               method="Radau", rtol=1e-10)))
    # 2e-4 with order 2 (test above: 5e-4 allowed); the stop's kinks located on the cubic of
    # the deflection keep the fourth order: 1.3e-8 at 1 kHz
    assert errs[0] < 1e-7 and errs[1] < errs[0] / 8, errs
    with pytest.raises(ParameterError, match="order"):
        rb.simulate_nonlinear(q, t, U, order=3)


@pytest.mark.slow
def test_semi_active_contact_loss_converges_at_second_order_to_1e5():
    car = rb.HalfCar()
    nl = rb.Nonlinearities(damper=SEMI, tire_contact=rb.TireContact())
    errs = []
    for dt in (1e-3, 5e-4, 2.5e-4, 1.25e-4):
        t = np.arange(0, 0.3 + 1e-9, dt)
        U = bump_road(t, car)
        r = rb.simulate_nonlinear(car, t, U, law=SoftSkyhook(car), elements=nl,
                                  return_states=True)
        errs.append(_rel(r.states.T, reference(car, t, U, SoftSkyhook(car), SEMI)))
    assert errs[-1] < 1e-5, errs
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(orders > 1.8), orders


def test_bump_stop_matches_solve_ivp_with_events_and_radau():
    car = rb.QuarterCar()
    bs = rb.BumpStop(3e5, 0.02, 0.03)
    t = np.arange(0, 0.4 + 1e-9, 1e-3)
    s = (t - 0.05) / 0.04
    U = np.where((s > 0) & (s < 1), 0.08 * np.pi / 0.04 * np.sin(2 * np.pi * s), 0.0)[None]
    nl = rb.Nonlinearities(bump_stop=bs)
    r = rb.simulate_nonlinear(car, t, U, elements=nl, return_states=True,
                              outputs=["defl", "bump"])
    X = reference(car, t, U, contact=False, bump=bs, method="Radau")
    assert r.events["bump_stop"] and r.events["bump_fraction"] > 0.01
    assert _rel(r.states.T, X) < 5e-4  # the second-order error of the smooth part
    # without event location the kinks cost accuracy (here 25 % more error)
    r0 = rb.simulate_nonlinear(car, t, U, elements=nl, return_states=True, events=False)
    assert _rel(r0.states.T, X) > 1.1 * _rel(r.states.T, X)


# -- laws ----------------------------------------------------------------------------------


def _rough(car, cls="E", v=20.0, T=2.0, seed=3):
    w = rb.wheel_inputs(rb.RoadProfile.iso8608(cls, v * T + 10.0, seed=seed),
                        rb.ConstantSpeed(v), car)
    return w, np.arange(0, T + 1e-9, 1e-3)


@pytest.mark.parametrize("name", ["skyhook", "groundhook", "add", "mixed-sh-add"])
def test_semi_active_laws_are_dissipative_and_within_range(name):
    car = rb.HalfCar()
    w, t = _rough(car)
    law = semiactive.make_law(name, car)
    r = rb.simulate_nonlinear(car, t, w, law=law, elements=rb.Nonlinearities(damper=SEMI),
                              return_states=True)
    labels = r.output_labels
    F = r.outputs[[labels.index("damper_f"), labels.index("damper_r")]]
    C = r.outputs[[labels.index("c_f"), labels.index("c_r")]]
    E = car.mechanics().E
    v = E @ r.states[4:]  # ż_body − ż_wheel at both corners
    assert np.all(F * v <= 1e-12)
    lo, hi = SEMI.limits(car)
    assert np.all(C >= lo[:, None] - 1e-9) and np.all(C <= hi[:, None] + 1e-9)
    assert not r.events["saturated"]  # two-state laws ask for c_min or c_max only


def test_linear_skyhook_floor():
    """The linear skyhook asks for c_sky·ż_s/v, never less than its floor c_min."""
    car = rb.QuarterCar()
    s = rb.nonlinear_sim.Signals.__new__(rb.nonlinear_sim.Signals)
    s.body_vel, s.rel_vel = np.array([[1.0], [0.1], [-1.0]]), np.array([[0.5], [1.0], [1.0]])
    got = semiactive.Skyhook(car, mode="linear", c_sky=2.0, c_min=0.4)(0.0, s).ravel()
    assert got.tolist() == pytest.approx([4.0 * car.c_s, 0.4 * car.c_s, 0.4 * car.c_s])


def test_two_state_skyhook_commands_its_rule():
    car = rb.QuarterCar()
    law = semiactive.Skyhook(car)
    s = rb.nonlinear_sim.Signals.__new__(rb.nonlinear_sim.Signals)
    s.body_vel, s.rel_vel = np.array([[1.0], [1.0], [-1.0]]), np.array([[1.0], [-1.0], [-1.0]])
    assert law(0.0, s).ravel().tolist() == pytest.approx([3 * car.c_s, 0.2 * car.c_s,
                                                          3 * car.c_s])


def test_two_state_laws_ignore_rounding_at_rest():
    """At rest the relative velocity is zero up to rounding (±1e-17 m/s from the state
    products): a two-state law must not switch on it, or the run depends on the order of a
    sum. Below 1e-9 m/s every law asks for c_min; just above it, the rule applies again."""
    car = rb.QuarterCar()
    s = rb.nonlinear_sim.Signals.__new__(rb.nonlinear_sim.Signals)
    s.body_vel = s.body_acc = np.array([[0.5], [0.5], [0.5]])
    s.wheel_vel = np.array([[-0.5], [-0.5], [-0.5]])
    s.rel_vel = np.array([[2.8e-17], [-3e-12], [2e-9]])
    for law in (semiactive.Skyhook(car), semiactive.Groundhook(car), semiactive.ADD(car),
                semiactive.MixedSHADD(car)):
        assert law(0.0, s).ravel().tolist() == pytest.approx([0.2 * car.c_s, 0.2 * car.c_s,
                                                              3 * car.c_s]), type(law)


def test_clipped_realises_the_closest_dissipative_force():
    """The damper gives the desired force where it is dissipative and reachable, c_min's
    force where it is not (and counts that as saturation)."""
    car = rb.QuarterCar()
    K = np.zeros((1, 4))
    K[0, 2] = -3000.0  # u = −3000·ż_s: pure sky damping
    inner = semiactive.StateFeedback(K, vehicle_model(car, road_input="velocity"))
    nl = rb.Nonlinearities(damper=rb.SemiActiveDamper(0.0, 10.0))
    w, t = _rough(car, "D", T=1.0)
    r = rb.simulate_nonlinear(car, t, w, law=semiactive.Clipped(inner), elements=nl,
                              return_states=True, outputs=["damper", "c"])
    Fa = -3000.0 * r.states[2]
    v = r.states[2] - r.states[3]
    Fd = r.outputs[0]
    ok = np.abs(v) > 1e-9  # the law asks for c_min where v is ~0
    ratio = np.where(ok, -Fa / np.where(ok, v, 1.0), 0.0)
    diss = (Fa * v < 0) & (ratio < 10 * car.c_s)
    # the coefficient is the command of the step before (held), so compare at its instants:
    # the force realised at t_k is c_k·v_k with c_k = clip(−F_a,k−1 / v_k−1)
    c_cmd = np.clip(ratio[:-1], 0.0, 10 * car.c_s)
    assert np.allclose(r.outputs[1][1:], c_cmd, rtol=1e-12, atol=1e-9)
    assert np.allclose(Fd[1:][diss[:-1]], (-c_cmd * v[1:])[diss[:-1]], rtol=1e-12)
    assert r.events["saturated"] and 0 < r.events["saturation_fraction"] < 1


def test_actuator_limits_clip_force_and_rate():
    car = rb.QuarterCar()
    d = rb.synthesis.design_lqr(car)
    law = semiactive.StateFeedback(d.K, d.states)
    w, t = _rough(car, "E", T=1.0)
    free = rb.simulate_nonlinear(car, t, w, law=law, outputs=["u"], initial_state=None)
    peak = float(np.max(np.abs(free.outputs)))
    lim = rb.ActuatorLimits(force_max=0.5 * peak, rate_max=2e5)
    r = rb.simulate_nonlinear(car, t, w, law=law, outputs=["u"], initial_state=None,
                              elements=rb.Nonlinearities(actuator=lim))
    u = r.outputs[0]
    assert np.max(np.abs(u)) <= 0.5 * peak * (1 + 1e-12)
    assert np.max(np.abs(np.diff(u))) <= 2e5 * 1e-3 * (1 + 1e-9)
    assert r.events["saturated"] and 0 < r.events["saturation_fraction"] < 1
    # a force law without limits is the LQR loop with its force held over 1 ms steps (the
    # output at t_k+1 is the force K·x_k held over the step before; the continuous loop from
    # rest on the same road)
    cl = rb.simulate(d.closed_loop, t, w, check_rate=False, initial_state=None)
    u_cl = cl.outputs[d.closed_loop.output_labels.index("u")]
    assert np.max(np.abs(free.outputs[0][1:] - u_cl[:-1])) < 0.03 * np.max(np.abs(u_cl))


def test_output_feedback_controller_plugs_in():
    """A static controller written as a StateSpace on measured deflection equals the same
    gain as state feedback."""
    import control

    car = rb.QuarterCar()
    Kss = control.ss([], [], [], [[-2000.0]], inputs=["defl_m"], outputs=["u_cmd"])
    K = np.array([[-2000.0, 0, 0, 0]])
    w, t = _rough(car, "D", T=0.5)
    a = rb.simulate_nonlinear(car, t, w, law=semiactive.OutputFeedback(Kss))
    b = rb.simulate_nonlinear(car, t, w, law=semiactive.StateFeedback(K, ["defl", "tire_defl",
                                                                          "z_s_dot", "z_u_dot"]))
    assert np.array_equal(a.outputs, b.outputs)


def test_hybrid_commands_its_rule_on_a_hand_computed_state():
    """c = max(f(r), (c_sky·ż_s − c_ground·ż_u)·v/v²), f rising from the floor at r_on to
    c_hot at r = 1 — worked by hand on four states of a quarter car."""
    car = rb.QuarterCar()
    Ls = float(np.asarray(car.static_tire_loads).ravel()[0])
    law = semiactive.make_law("hybrid", car, c_sky=2.0, c_ground=1.0, floor=0.3, c_hot=1.5,
                              r_on=0.5)
    s = rb.nonlinear_sim.Signals.__new__(rb.nonlinear_sim.Signals)
    s.body_vel = np.array([[1.0], [0.1], [0.0], [0.2]])
    s.wheel_vel = np.array([[0.5], [-0.2], [0.5], [-0.3]])
    s.rel_vel = s.body_vel - s.wheel_vel           # 0.5, 0.3, −0.5, 0.5
    s.tire_load = np.array([[0.2], [0.75], [-1.2], [0.6]]) * Ls
    # (2·1 − 0.5)/0.5 = 3;  (0.2 + 0.2)/0.3 = 4/3 against the floor 0.3 + 1.2·0.5 = 0.9;
    # (0 − 0.5)/(−0.5) = 1 against the floor c_hot (r > 1); (0.4 + 0.3)/0.5 = 1.4
    want = [3.0, 4.0 / 3.0, 1.5, 1.4]
    assert law(0.0, s).ravel() == pytest.approx([w * car.c_s for w in want], rel=1e-12)
    s.tire_load = np.array([[0.2], [0.75], [0.1], [0.95]]) * Ls
    s.body_vel = np.array([[-1.0], [-1.0], [0.0], [0.0]])
    s.wheel_vel = np.zeros((4, 1))
    s.rel_vel = np.array([[0.5], [0.5], [0.0], [1e-3]])
    # below the floor: 0.3 (r 0.2), 0.9 (r 0.75); v = 0: the floor 0.3; r 0.95: 0.3 + 1.08
    assert law(0.0, s).ravel() == pytest.approx([x * car.c_s for x in (0.3, 0.9, 0.3, 1.38)],
                                                rel=1e-12)


def test_hybrid_reduces_to_skyhook_and_groundhook_and_its_floor_keeps_wheels_down():
    """Without its ground gain and a flat floor the hybrid is the linear skyhook with that
    floor (the same runs to rounding); without its sky gain, the linear groundhook; and on a
    rough road its tire-load floor lifts fewer wheels than that skyhook (a Monte Carlo)."""
    car = rb.HalfCar()
    w, t = _rough(car, "D", T=1.0)
    nl = rb.Nonlinearities(damper=SEMI, tire_contact=rb.TireContact())
    outs = ["z_c_ddot", "c_f", "c_r", "tire_f", "tire_r"]
    sky = rb.simulate_nonlinear(car, t, w, law=semiactive.Skyhook(
        car, mode="linear", c_sky=1.7, c_min=0.35), elements=nl, outputs=outs)
    hyb = rb.simulate_nonlinear(car, t, w, law=semiactive.Hybrid(
        car, c_sky=1.7, c_ground=0.0, floor=0.35, c_hot=0.35), elements=nl, outputs=outs)
    assert np.allclose(hyb.outputs, sky.outputs, rtol=1e-12, atol=1e-12)
    gh = rb.simulate_nonlinear(car, t, w, law=semiactive.Groundhook(
        car, mode="linear", c_ground=1.2), elements=nl, outputs=outs)
    hg = rb.simulate_nonlinear(car, t, w, law=semiactive.Hybrid(
        car, c_sky=0.0, c_ground=1.2, c_hot=0.2), elements=nl, outputs=outs)
    assert np.allclose(hg.outputs, gh.outputs, rtol=1e-12, atol=1e-12)
    road = rb.RandomInputs("E", rb.ConstantSpeed(15.0), car, seed=4)
    tt = np.arange(0, 2.0, 1e-3)
    runs = {name: nonlinear_statistics(car, tt, road, n_runs=8, law=law, elements=nl)
            for name, law in (("sky", semiactive.Skyhook(car, mode="linear", c_sky=2.0)),
                              ("hyb", semiactive.Hybrid(car, c_sky=2.0, c_hot=3.0,
                                                        r_on=0.3)))}
    tl = {k: v.run_peaks["tire_load_ratio"].mean() for k, v in runs.items()}
    air = {k: np.mean(v.events["airborne_fraction"]) for k, v in runs.items()}
    assert tl["hyb"] < tl["sky"] and air["hyb"] < air["sky"], (tl, air)


def test_law_options_and_kinds_are_checked():
    car = rb.HalfCar()
    with pytest.raises(ParameterError, match="mode"):
        semiactive.Skyhook(car, mode="on-off")
    with pytest.raises(ParameterError, match="alpha"):
        semiactive.make_law("skyhook", car, alpha=3.0)
    with pytest.raises(ParameterError, match="design"):
        semiactive.make_law("clipped-h2-of", car)
    with pytest.raises(ParameterError, match="r_on"):
        semiactive.Hybrid(car, r_on=1.0)
    assert semiactive.Hybrid(car, c_max=1.2).c_hot == 1.2  # its default within the range
    with pytest.raises(ParameterError, match="c_hot"):
        semiactive.make_law("hybrid", car, floor=0.5, c_hot=0.4)
    with pytest.raises(ParameterError, match="alpha"):
        semiactive.make_law("hybrid", car, alpha=3.0)
    w, t = _rough(car, "C", T=0.1)
    with pytest.raises(ParameterError, match="law"):
        rb.simulate_nonlinear(car, t, w, elements=rb.Nonlinearities(damper=SEMI))
    with pytest.raises(ParameterError, match="law"):
        rb.simulate_nonlinear(car, t, w, law=semiactive.Skyhook(car))
    with pytest.raises(ParameterError, match="outputs"):
        rb.simulate_nonlinear(car, t, w, outputs=["c_f"])
    with pytest.raises(rb.SimulationError, match="law"):
        rb.simulate_nonlinear(car, t, w, law=lambda t, s: np.zeros(5))
    assert semiactive.is_semiactive_method("clipped-lqr")


# -- statistics ----------------------------------------------------------------------------


def test_statistics_of_the_linear_car_equal_the_linear_monte_carlo():
    car = rb.HalfCar()
    t = np.arange(0, 2.0, 1e-3)
    road = rb.RandomInputs("C", rb.ConstantSpeed(20.0), car, seed=5)
    s = nonlinear_statistics(car, t, road, n_runs=6, chunk=4)
    mc = rb.stochastic.monte_carlo(rb.half_car_model(car, road_input="velocity"), "C",
                                   rb.ConstantSpeed(20.0), t, n_runs=6, seed=5,
                                   outputs=["z_c_ddot"], confidence=0.95)
    assert np.allclose(s.rms["z_c_ddot"], mc.rms["z_c_ddot"], rtol=1e-9, atol=1e-12)
    assert np.allclose(s.upper["z_c_ddot"], mc.upper["z_c_ddot"], rtol=1e-9, atol=1e-12)
    ens = rb.simulate_ensemble(rb.half_car_model(car, road_input="velocity"), t, road,
                               n_runs=6, outputs=["z_c_ddot"])
    aw = math.sqrt(np.mean(rb.comfort.weight(ens.y[0], 1000.0, "Wk") ** 2))
    assert s.comfort["a_w"] == pytest.approx(aw, rel=1e-9)
    assert s.summary()["lift_off_probability"] == 0.0


def test_class_e_lift_off_probability_and_band():
    car = rb.QuarterCar()
    t = np.arange(0, 2.0, 1e-3)
    road = rb.RandomInputs("F", rb.ConstantSpeed(25.0), car, seed=1)
    s = nonlinear_statistics(car, t, road, n_runs=6,
                             elements=rb.Nonlinearities(tire_contact=rb.TireContact()))
    p = s.summary()
    assert p["lift_off_probability"] > 0
    lo, hi = p["lift_off_probability_band"]
    assert lo <= p["lift_off_probability"] <= hi
    # a wheel that left the road means a linear tire-load ratio above 1 on the same road
    lin = nonlinear_statistics(car, t, road, n_runs=6)
    assert lin.peaks["tire_load_ratio_peak"] > 1.0


def test_exceedance_counts_the_runs_beyond_a_limit():
    """The share of runs that broke a limit, recomputed from the raw outputs and events of
    the same Monte Carlo: a run's peak stroke above the limit, its peak tire-load ratio at
    or above the limit, or a wheel off the road."""
    car = rb.QuarterCar()
    t = np.arange(0, 2.0, 1e-3)
    road = rb.RandomInputs("E", rb.ConstantSpeed(25.0), car, seed=4)
    nl = rb.Nonlinearities(damper=SEMI, tire_contact=rb.TireContact())
    law = semiactive.Skyhook(car, mode="linear", c_sky=2.0)
    s = nonlinear_statistics(car, t, road, n_runs=8, law=law, elements=nl)
    r = rb.simulate_nonlinear(car, t, road, n_runs=8, law=law, elements=nl,
                              outputs=["defl", "tire"])
    stroke = np.max(np.abs(r.y[0]), axis=1)
    ratio = np.max(np.abs(r.y[1]), axis=1) / car.static_tire_loads[0]
    lim = float(np.median(stroke))
    assert s.exceedance(stroke=lim) == pytest.approx(np.mean(stroke > lim))
    both = (stroke > lim) | (ratio >= 0.9) | r.events["lift_off"]
    assert s.exceedance(lim, 0.9) == pytest.approx(np.mean(both))
    assert 0 < s.exceedance(tire_load_ratio=1.0) == pytest.approx(np.mean(r.events["lift_off"]))
    assert s.exceedance() == 0.0


def test_tuning_judges_the_share_of_runs_beyond_a_limit():
    """On these four roads one run's peak stroke stays above 0.3 m at every sky gain, the
    others below: with a 0.3 m limit the tuning is feasible when a quarter of the runs may
    break it and not when a fifth may; a limit no run reaches leaves the optimum unchanged."""
    car = rb.QuarterCar()
    t = np.arange(0, 2.0, 2e-3)
    road = rb.RandomInputs("D", rb.ConstantSpeed(20.0), car, seed=2)
    nl = rb.Nonlinearities(damper=rb.SemiActiveDamper(0.2, 3.0))

    def make(c_sky):
        return semiactive.Skyhook(car, mode="linear", c_sky=c_sky)

    kw = {"n_runs": 4, "elements": nl, "maxiter": 8}
    free = tune_law(make, {"c_sky": (0.3, 10.0)}, car, t, road, **kw)
    st = nonlinear_statistics(car, t, road, n_runs=4, law=make(**free["gains"]), elements=nl)
    peaks = np.sort(st.run_peaks["stroke_m"])
    assert peaks[-1] > 0.3 > peaks[-2]
    r = tune_law(make, {"c_sky": (0.3, 10.0)}, car, t, road, stroke=0.3, exceedance=0.25, **kw)
    assert r["feasible"] and r["summary"]["limit_exceedance"] == 0.25
    r = tune_law(make, {"c_sky": (0.3, 10.0)}, car, t, road, stroke=0.3, exceedance=0.2, **kw)
    assert not r["feasible"] and r["summary"]["limit_exceedance"] == 0.25
    r = tune_law(make, {"c_sky": (0.3, 10.0)}, car, t, road, stroke=1.0, exceedance=0.0, **kw)
    assert r["feasible"] and r["gains"] == free["gains"]


def test_probability_band_is_clopper_pearson():
    import scipy.stats

    lo, hi = probability_band(3, 20, 0.9)
    assert scipy.stats.binom.sf(2, 20, lo) == pytest.approx(0.05, rel=1e-6)
    assert scipy.stats.binom.cdf(3, 20, hi) == pytest.approx(0.05, rel=1e-6)


def test_tuning_finds_the_best_sky_gain_on_fixed_roads():
    car = rb.QuarterCar()
    t = np.arange(0, 2.0, 2e-3)
    road = rb.RandomInputs("C", rb.ConstantSpeed(20.0), car, seed=2)
    nl = rb.Nonlinearities(damper=rb.SemiActiveDamper(0.2, 3.0))

    def make(c_sky):
        return semiactive.Skyhook(car, mode="linear", c_sky=c_sky)

    r = tune_law(make, {"c_sky": (0.3, 10.0)}, car, t, road, n_runs=2, elements=nl,
                 maxiter=12)
    for g in (0.3, 10.0):  # the bounds are no better than the optimum found
        v = nonlinear_statistics(car, t, road, n_runs=2, law=make(g), elements=nl).comfort
        assert r["value"] <= v["a_v"] + 1e-12
    assert r["feasible"] and r["evaluations"] <= 13


# -- scenario and study --------------------------------------------------------------------


def test_scenario_tables_read_back_and_refuse_unknown_keys():
    sc = rb.Scenario.from_dict({"semiactive": {"c_min": 0.3, "c_max": 4.0, "valve_hz": 12.0,
                                               "c_sky": 2.5},
                                "nonlinear": {"bump_stiffness": 2e5, "rate_max": 1e5,
                                              "n_runs": 4, "check": True}})
    assert sc.semiactive.damper == rb.SemiActiveDamper(0.3, 4.0, valve_hz=12.0)
    assert sc.nonlinear.elements(sc.semiactive.damper).names() == [
        "semi-active damper", "bump stop", "tire contact"]
    el = sc.nonlinear.elements(force_max=2500.0, active=True)
    assert el.actuator == rb.ActuatorLimits(2500.0, 1e5)
    again = rb.Scenario.from_dict(sc.to_dict())
    assert again.semiactive == sc.semiactive and again.nonlinear == sc.nonlinear
    with pytest.raises(rb.ConfigError, match="semiactive.cmax"):
        rb.Scenario.from_dict({"semiactive": {"cmax": 3.0}})
    sc_f = rb.Scenario.from_dict({"semiactive": {"c_sky": 1.7, "floor": 0.33},
                                  "nonlinear": {"exceedance": 0.1}})
    assert sc_f.semiactive.floor == 0.33 and sc_f.nonlinear.exceedance == 0.1
    assert rb.Scenario.from_dict(sc_f.to_dict()).semiactive == sc_f.semiactive
    with pytest.raises(rb.ConfigError, match="semiactive.floor"):
        rb.Scenario.from_dict({"semiactive": {"floor": 5.0}})
    sc_h = rb.Scenario.from_dict({"semiactive": {"c_max": 2.5, "hybrid": {"c_sky": 2.0,
                                                                         "c_hot": 2.0}}})
    law = sc_h.semiactive.hybrid_law(sc_h.vehicle)  # the table's damper range, its options
    cn = rb.nonlinear.corner_damping(sc_h.vehicle)
    assert (law.c_sky, law.c_hot, law.c_ground) == (2.0, 2.0, 0.0)
    assert np.allclose(law.hi, 2.5 * cn) and np.allclose(law.lo, 0.2 * cn)
    assert rb.Scenario.from_dict(sc_h.to_dict()).semiactive == sc_h.semiactive
    for bad, key in (({"c_gnd": 1.0}, "semiactive.hybrid.c_gnd"),
                     ({"c_hot": 2.8}, "semiactive.hybrid.c_hot"),  # above c_max 2.5
                     ({"r_on": 1.0}, "semiactive.hybrid.r_on"),
                     ({"c_sky": "2"}, "semiactive.hybrid.c_sky")):
        with pytest.raises(rb.ConfigError, match=key):
            rb.Scenario.from_dict({"semiactive": {"c_max": 2.5, "hybrid": bad}})
    with pytest.raises(rb.ConfigError, match="nonlinear.exceedance"):
        rb.Scenario.from_dict({"nonlinear": {"exceedance": 1.5}})
    with pytest.raises(rb.ConfigError, match="nonlinear.tire_contact"):
        rb.Scenario.from_dict({"nonlinear": {"tire_contact": "yes"}})
    with pytest.raises(rb.ConfigError, match="controllers.methods"):
        rb.Scenario.from_dict({"controllers": {"methods": ["passive", "clipped-preview"]}})
    assert rb.Scenario.from_dict({"controllers": {"methods": ["passive", "mixed-sh-add",
                                                              "hybrid", "clipped-h2-of"]}})


def test_study_nonlinear_check_and_semi_active_rows():
    """A short quarter-car study with a semi-active and a clipped method: every controller
    has its nonlinear entry; a semi-active row's 'exact' a_v is its Monte Carlo value, and
    the passive entry equals a Monte Carlo of the same roads run directly."""
    sc = rb.Scenario.from_dict({"vehicle": {"kind": "quarter"}, "simulation": {"duration": 1.0},
                                "controllers": {"methods": ["passive", "lqr", "skyhook",
                                                            "clipped-lqr", "hybrid"],
                                                "band": [1.0, 3.0]},
                                "semiactive": {"hybrid": {"c_sky": 2.0, "r_on": 0.3}},
                                "nonlinear": {"n_runs": 2}})
    r = rb.run_study(sc)
    d = r.to_dict()["controllers"]
    keys = {"a_v", "a_w", "lift_off_probability", "bump_stop_probability",
            "saturation_fraction"}
    for m in ("passive", "lqr", "skyhook", "clipped-lqr", "hybrid"):
        assert keys <= set(d[m]["nonlinear"]), m
    assert d["skyhook"]["a_v_exact"] == d["skyhook"]["nonlinear"]["a_v"]
    # a semi-active row is within the limits only when few enough of the Monte Carlo's runs
    # break one (at most [nonlinear] exceedance, or the passive car's share)
    nl_sky = d["skyhook"]["nonlinear"]
    assert nl_sky["limit_exceedance_allowed"] == max(0.05,
                                                     d["passive"]["nonlinear"]["limit_exceedance"])
    assert (nl_sky["limit_exceedance"] > nl_sky["limit_exceedance_allowed"]) == (
        "limit_exceedance" in (d["skyhook"].get("broken") or {}))
    assert d["lqr"]["nonlinear"]["a_v_linear"] == d["lqr"]["a_v_exact"]
    ref = nonlinear_statistics(sc.vehicle, sc.time_grid(), sc.random_inputs(), n_runs=2,
                               elements=sc.nonlinear.elements())
    assert d["passive"]["nonlinear"]["a_v"] == pytest.approx(ref.comfort["a_v"], rel=1e-12)
    # the hybrid row is the hybrid law of [semiactive.hybrid] in the table's dampers
    hyb = nonlinear_statistics(sc.vehicle, sc.time_grid(), sc.random_inputs(), n_runs=2,
                               law=semiactive.Hybrid(sc.vehicle, c_sky=2.0, r_on=0.3),
                               elements=sc.nonlinear.elements(sc.semiactive.damper))
    assert d["hybrid"]["nonlinear"]["a_v"] == pytest.approx(hyb.comfort["a_v"], rel=1e-12)
    assert d["hybrid"]["a_v_exact"] == d["hybrid"]["nonlinear"]["a_v"]
    # the check is off without a semi-active method unless asked for
    sc2 = sc.replace(controllers={"methods": ["passive"], "band": [1.0, 3.0]})
    assert rb.run_study(sc2).to_dict()["controllers"]["passive"]["nonlinear"] is None


def test_a_diverging_loop_and_a_law_for_another_car_are_errors():
    import control

    car = rb.QuarterCar()
    w, t = _rough(car, "C", T=1.2)
    # an unstable controller (pole at +1000 1/s) on the deflection, clipped by the damper
    K = control.ss([[1000.0]], [[1.0]], [[1000.0]], [[0.0]], inputs=["defl_m"],
                   outputs=["u_cmd"])
    law = semiactive.Clipped(semiactive.OutputFeedback(K))
    with pytest.raises(rb.SimulationError, match="non-finite command|diverged"):
        rb.simulate_nonlinear(car, t, w, law=law, elements=rb.Nonlinearities(damper=SEMI))
    with pytest.raises(ParameterError, match="made for this car"):
        rb.simulate_nonlinear(car, t, w, law=semiactive.Skyhook(rb.HalfCar()),
                              elements=rb.Nonlinearities(damper=SEMI))


def test_chunk_and_outputs_are_checked_and_the_study_estimate_counts_the_runs():
    """A chunk that is not an integer >= 1 is refused (chunk=-1 returned the uninitialised
    buffer as the response), outputs as one string is refused (it was read letter by
    letter), and the study's estimate grows with [nonlinear] n_runs, so --max-time refuses a
    Monte Carlo of 1e12 runs up front (it ran until killed)."""
    from ridebands.budget import estimate

    car = rb.QuarterCar()
    t = np.arange(0, 0.2, 1e-3)
    road = rb.RandomInputs(rb.ISORoad("C"), rb.ConstantSpeed(10.0), car, seed=0)
    for bad, err in ((-1, ParameterError), (0, ParameterError), (1.5, ParameterError),
                     ("1", ParameterTypeError), (True, ParameterTypeError)):
        with pytest.raises(err, match="chunk"):
            rb.simulate_nonlinear(car, t, road, n_runs=3, chunk=bad)
    with pytest.raises(ParameterTypeError, match="outputs"):
        rb.simulate_nonlinear(car, t, road, n_runs=2, outputs="z_s_ddot")
    a = rb.simulate_nonlinear(car, t, road, n_runs=3, chunk=1)
    b = rb.simulate_nonlinear(car, t, road, n_runs=3)
    np.testing.assert_allclose(a.y, b.y, rtol=1e-12, atol=1e-15)  # chunking changes nothing
    base = {"vehicle": {"kind": "quarter"}, "simulation": {"duration": 2.0},
            "controllers": {"methods": ["passive", "skyhook"]}}
    small = estimate("study", rb.Scenario.from_dict({**base, "nonlinear": {"n_runs": 10}}))
    huge = estimate("study", rb.Scenario.from_dict({**base, "nonlinear": {"n_runs": 10**12}}))
    mc = "nonlinear check (Monte Carlo)"
    assert huge.parts[mc] == pytest.approx(small.parts[mc] * 1e11, rel=1e-9)
    assert huge.seconds > 3600
