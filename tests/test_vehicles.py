"""The vehicle family against independent references: the paper's printed H (half car),
closed-form quarter-car frequencies and invariant points, a full car built from two half
cars over identical tracks, the symmetry split of a symmetric full car."""

import control
import numpy as np
import pytest

import ridebands as rb
from ridebands.errors import ConfigError, ParameterError, ParameterTypeError
from ridebands.vehicles import G, invariant_points, wheels_of


def paper_H(p):
    """H exactly as printed in the paper after Eq. 14 (typed from the paper, row by row)."""
    mc, J, mtf, mtr = p.m_c, p.J_c, p.m_tf, p.m_tr
    kf, kr, cf, cr, ktf, ktr, a, b = p.k_f, p.k_r, p.c_f, p.c_r, p.k_tf, p.k_tr, p.a, p.b
    return np.array([
        [0, 1, 0, 0, 0, 0, 0, 0],
        [-(kf + kr) / mc, -(cf + cr) / mc, (b * kr - a * kf) / mc, (b * cr - a * cf) / mc,
         kf / mc, cf / mc, kr / mc, cr / mc],
        [0, 0, 0, 1, 0, 0, 0, 0],
        [(b * kr - a * kf) / J, (b * cr - a * cf) / J, -(a**2 * kf + b**2 * kr) / J,
         -(a**2 * cf + b**2 * cr) / J, a * kf / J, a * cf / J, -b * kr / J, -b * cr / J],
        [0, 0, 0, 0, 0, 1, 0, 0],
        [kf / mtf, cf / mtf, a * kf / mtf, a * cf / mtf, -(kf + ktf) / mtf, -cf / mtf, 0, 0],
        [0, 0, 0, 0, 0, 0, 0, 1],
        [kr / mtr, cr / mtr, -b * kr / mtr, -b * cr / mtr, 0, 0, -(kr + ktr) / mtr, -cr / mtr],
    ])


def test_table1_defaults():
    car = rb.HalfCar()
    assert (car.m_tf, car.m_tr, car.m_c, car.J_c) == (39.5, 44.4, 680.0, 1120.0)
    assert (car.k_tf, car.k_tr, car.k_f, car.k_r) == (106420.0, 115270.0, 10000.0, 9500.0)
    assert (car.c_f, car.c_r, car.a, car.b) == (1050.0, 1110.0, 1.3, 1.5)
    assert car.wheelbase == pytest.approx(2.8)


@pytest.mark.parametrize("car", [rb.HalfCar(), rb.HalfCar(a=1.1, b=1.7, c_r=0.0, J_c=900.0)])
def test_A_equals_paper_H_entry_by_entry(car):
    np.testing.assert_allclose(rb.half_car_model(car).A, paper_H(car), rtol=1e-14, atol=1e-12)


def test_outputs_equal_paper_y_equals_Cvdot_plus_Dv():
    car = rb.HalfCar()
    sys = rb.half_car_model(car)
    Cp = np.zeros((4, 8))
    Cp[0, 1] = Cp[1, 3] = 1.0
    # The paper prints D with ones at (1, 2) and (2, 4), which would add z_c_dot and phi_c_dot
    # to the accelerations of Eq. 18; Eq. 18 defines y1 = z_c_ddot (docs/model.md)
    Dp = np.zeros((4, 8))
    Dp[2, [0, 2, 4]] = [1, car.a, -1]
    Dp[3, [0, 2, 6]] = [1, -car.b, -1]
    rng = np.random.default_rng(1)
    H = paper_H(car)
    for _ in range(5):
        v, q = rng.standard_normal(8), rng.standard_normal(2)
        r = np.zeros(8)
        r[5], r[7] = car.k_tf / car.m_tf * q[0], car.k_tr / car.m_tr * q[1]
        y_paper = Cp @ (H @ v + r) + Dp @ v
        y = np.asarray(sys.C) @ v + np.asarray(sys.D) @ q
        np.testing.assert_allclose(y[:4], y_paper, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(y[4:], [car.k_tf * (v[4] - q[0]), car.k_tr * (v[6] - q[1])],
                                   rtol=1e-12)


def test_modes_match_reference():
    np.testing.assert_allclose(rb.modes_hz(rb.half_car_model()), [0.822, 0.911, 8.309, 8.537],
                               atol=0.002)


def test_signal_names_and_geometry():
    sys = rb.half_car_model(actuators=True)
    assert sys.state_labels == ["z_c", "z_c_dot", "phi_c", "phi_c_dot",
                                "z_tf", "z_tf_dot", "z_tr", "z_tr_dot"]
    assert sys.input_labels == ["q_f", "q_r", "u_f", "u_r"]
    assert sys.output_labels == ["z_c_ddot", "phi_c_ddot", "defl_f", "defl_r", "tire_f", "tire_r"]
    vel = rb.half_car_model(road_input="velocity", actuators=True)
    assert vel.state_labels == ["defl_f", "defl_r", "tire_defl_f", "tire_defl_r",
                                "z_c_dot", "phi_c_dot", "z_tf_dot", "z_tr_dot"]
    assert vel.input_labels == ["q_f_dot", "q_r_dot", "u_f", "u_r"]
    assert sys.wheels.wheelbase == pytest.approx(2.8)
    assert rb.half_car_model(rb.HalfCar(a=0.9, b=1.1)).wheels.x == (0.0, -2.0)
    full = rb.full_car_model(actuators=True)
    assert full.input_labels == ["q_fl", "q_fr", "q_rl", "q_rr", "u_fl", "u_fr", "u_rl", "u_rr"]
    assert full.output_labels[:7] == ["z_c_ddot", "phi_c_ddot", "theta_c_ddot", "z_fl_ddot",
                                      "z_fr_ddot", "z_rl_ddot", "z_rr_ddot"]


@pytest.mark.parametrize("make", [lambda **k: rb.half_car_model(**k),
                                  lambda **k: rb.quarter_car_model(**k),
                                  lambda **k: rb.full_car_model(**k)])
def test_velocity_form_is_the_same_system(make):
    """G_disp(s) = G_vel(s)·s for the road inputs; the actuator paths are identical."""
    d = make(actuators=True)
    v = make(actuators=True, road_input="velocity")
    nq = len(d.wheels.names)
    w = np.geomspace(0.1, 500, 60)
    Gd, Gv = d(1j * w), v(1j * w)
    np.testing.assert_allclose(Gd[:, :nq], Gv[:, :nq] * (1j * w), rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(Gd[:, nq:], Gv[:, nq:], rtol=1e-7, atol=1e-12)


def test_actuator_static_gain_is_analytic():
    """A static internal force u_f: the tires carry no net change, so the wheels stay put, the
    rear deflection is zero and the front extends by u_f/k_f."""
    car = rb.HalfCar()
    for form in ("displacement", "velocity"):
        sys = rb.half_car_model(car, actuators=True, road_input=form)
        dc = np.asarray(control.dcgain(sys))
        j = list(sys.input_labels).index("u_f")
        np.testing.assert_allclose(dc[2:, j], [1 / car.k_f, 0.0, 0.0, 0.0], atol=1e-12)


def test_python_control_accepts_the_model():
    import matplotlib.pyplot as plt

    sys = rb.half_car_model()
    cp = control.bode_plot(sys[["z_c_ddot"], ["q_f"]], omega=np.geomspace(1, 300, 50))
    plt.close("all")
    assert cp is not None
    r = control.step_response(sys, T=np.linspace(0, 40, 4000))
    np.testing.assert_allclose(np.asarray(control.dcgain(sys))[2:, 0], 0.0, atol=1e-9)
    np.testing.assert_allclose(r.outputs[2:, 0, -1], 0.0, atol=1e-6 * 106420)
    road = control.ss([], [], [], [[1.0], [1.0]], inputs=["q"], outputs=["q_f", "q_r"],
                      name="road")
    ic = control.interconnect([road, sys], inputs=["q"], outputs=["z_c_ddot", "defl_f"],
                              check_unused=False)
    assert ic.input_labels == ["q"] and ic.output_labels == ["z_c_ddot", "defl_f"]
    sub = sys[["z_c_ddot"], ["q_f"]]
    w = np.linspace(1, 200, 40000)
    assert control.system_norm(sub, p="inf") == pytest.approx(np.max(np.abs(sub(1j * w))),
                                                              rel=1e-3)


def test_static_loads_balance():
    car = rb.HalfCar()
    fa, ra = car.static_axle_loads
    assert fa + ra == pytest.approx(car.m_c * G)
    assert fa * car.a == pytest.approx(ra * car.b)  # moment about the barycenter
    assert sum(car.static_tire_loads) == pytest.approx((car.m_c + car.m_tf + car.m_tr) * G)
    full = rb.FullCar(a=1.0, b=1.6)
    assert sum(full.static_tire_loads) == pytest.approx(
        (full.m_c + 2 * full.m_tf + 2 * full.m_tr) * G)
    assert rb.QuarterCar().static_tire_loads[0] == pytest.approx((973 + 114) * G)


# -- quarter car ----------------------------------------------------------------------------

def test_quarter_car_frequencies_in_closed_form():
    """Undamped 2-DOF: ω⁴·m_s·m_u − ω²·(k_s·(m_s + m_u) + k_t·m_s) + k_s·k_t = 0."""
    car = rb.QuarterCar(m_s=320.0, m_u=45.0, k_s=22e3, c_s=0.0, k_t=190e3)
    a = car.m_s * car.m_u
    b = -(car.k_s * (car.m_s + car.m_u) + car.k_t * car.m_s)
    c = car.k_s * car.k_t
    w2 = np.sort(np.roots([a, b, c]).real)
    np.testing.assert_allclose(rb.modes_hz(rb.quarter_car_model(car)),
                               np.sqrt(w2) / (2 * np.pi), rtol=1e-12)


@pytest.mark.parametrize("car", [rb.QuarterCar(), rb.QuarterCar(m_s=320.0, m_u=45.0,
                                                                 k_s=22e3, c_s=1500.0,
                                                                 k_t=190e3)])
def test_quarter_car_invariant_points(car):
    """Any force between the masses leaves z̈_s/q̇ at sqrt(k_t/m_u) and defl/q̇ at
    sqrt(k_t/(m_s + m_u)) unchanged: random state-feedback gains against the passive car."""
    f_hop, f_rattle = invariant_points(car)
    passive = rb.quarter_car_model(car, road_input="velocity")
    rng = np.random.default_rng(3)
    for _ in range(4):
        K = rng.normal(scale=[2e4, 2e4, 2e3, 2e3]).reshape(1, 4)
        cl = rb.synthesis.state_feedback_loop(car, K)
        for f, out in ((f_hop, "z_s_ddot"), (f_rattle, "defl")):
            s = 2j * np.pi * f
            a = complex(cl[[out], ["q_dot"]](s))
            b = complex(passive[[out], ["q_dot"]](s))
            assert abs(a) == pytest.approx(abs(b), rel=1e-9)
        # and elsewhere the controller does change them
        s = 2j * np.pi * 1.3
        assert abs(complex(cl[["z_s_ddot"], ["q_dot"]](s))) != pytest.approx(
            abs(complex(passive[["z_s_ddot"], ["q_dot"]](s))), rel=1e-3)


def test_quarter_car_tire_damping_only_in_velocity_form():
    car = rb.QuarterCar(c_t=100.0)
    v = rb.quarter_car_model(car, road_input="velocity")
    assert np.asarray(v.D)[2, 0] == pytest.approx(-100.0)  # the tire force has q̇ in it
    with pytest.raises(ParameterError, match="road_input"):
        rb.quarter_car_model(car)


# -- full car -------------------------------------------------------------------------------

def test_full_car_on_identical_tracks_is_the_half_car():
    """A full car of two half cars side by side, on identical left and right roads, moves
    like the half car and does not roll (to 1e-10)."""
    half = rb.HalfCar()
    full = rb.FullCar.from_half_car(half, k_arb_f=8000.0)
    sf = rb.full_car_model(full)
    sh = rb.half_car_model(half)
    # identical tracks: q_fl = q_fr = q_f, q_rl = q_rr = q_r
    M = np.array([[1.0, 0], [1, 0], [0, 1], [0, 1]])
    w = np.geomspace(0.05, 100.0, 200)
    Hf = np.asarray(sf(2j * np.pi * w))  # (outputs, 4, F)
    Hh = np.asarray(sh(2j * np.pi * w))
    Hfm = np.einsum("oif,ij->ojf", Hf, M)
    out = list(sf.output_labels)
    for name, ref in (("z_c_ddot", "z_c_ddot"), ("phi_c_ddot", "phi_c_ddot"),
                      ("defl_fl", "defl_f"), ("defl_rr", "defl_r"), ("tire_fr", "tire_f"),
                      ("tire_rl", "tire_r")):
        a = Hfm[out.index(name)]
        b = Hh[list(sh.output_labels).index(ref)]
        np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-10 * np.abs(b).max())
    assert np.max(np.abs(Hfm[out.index("theta_c_ddot")])) < 1e-10


def test_symmetric_full_car_modes_split():
    """Every mode of a laterally symmetric full car is either symmetric (left = right) or
    antisymmetric (roll/warp: left = −right, no heave or pitch); the symmetric ones are the
    half car's."""
    full = rb.FullCar.from_half_car(rb.HalfCar(), k_arb_f=5000.0, k_arb_r=3000.0)
    sys = rb.full_car_model(full)
    lam, V = np.linalg.eig(np.asarray(sys.A))
    pos = np.asarray(V)[0::2]  # positions z_c, phi_c, theta_c, z_fl, z_fr, z_rl, z_rr
    sym, anti = [], []
    for i in range(lam.size):
        v = pos[:, i] / np.max(np.abs(pos[:, i]))
        s_err = max(abs(v[2]), abs(v[3] - v[4]), abs(v[5] - v[6]))
        a_err = max(abs(v[0]), abs(v[1]), abs(v[3] + v[4]), abs(v[5] + v[6]))
        assert min(s_err, a_err) < 1e-9, (lam[i], v)
        (sym if s_err < a_err else anti).append(lam[i])
    assert len(sym) == 8 and len(anti) == 6
    half = np.linalg.eigvals(np.asarray(rb.half_car_model().A))
    np.testing.assert_allclose(np.sort_complex(np.array(sym)), np.sort_complex(half),
                               rtol=1e-9)


def test_full_car_velocity_form_has_the_kinematic_warp_mode():
    """λ = 0 in the velocity form (the warp of the four deflections); no force reaches it."""
    sys = rb.full_car_model(actuators=True, road_input="velocity")
    from ridebands.synthesis.plants import kinematic_modes

    modes = kinematic_modes(sys.A, np.asarray(sys.B)[:, 4:])
    assert len(modes) == 1
    assert sorted(np.abs(np.linalg.eigvals(np.asarray(sys.A))))[1] > 1.0


# -- validation and geometry ----------------------------------------------------------------

@pytest.mark.parametrize("field,value,error", [
    ("m_c", -1.0, ParameterError), ("J_c", 0.0, ParameterError),
    ("k_f", float("nan"), ParameterError), ("a", float("inf"), ParameterError),
    ("c_f", -5.0, ParameterError), ("k_tr", "x", ParameterTypeError),
    ("b", True, ParameterTypeError), ("m_tf", None, ParameterTypeError)])
def test_bad_parameters_name_field(field, value, error):
    with pytest.raises(error) as e:
        rb.HalfCar(**{field: value})
    assert e.value.field == field and field in str(e.value)


def test_zero_damping_allowed_and_replace():
    car = rb.HalfCar().replace(c_f=0.0, k_f=12000)
    assert car.c_f == 0.0 and car.k_f == 12000.0
    with pytest.raises(ParameterError, match="k_z"):
        car.replace(k_z=1.0)
    with pytest.raises(ParameterTypeError):
        rb.half_car_model(rb.QuarterCar())


def test_toml_roundtrip_and_unknown_key(tmp_path):
    car = rb.HalfCar(m_c=700.0)
    p = tmp_path / "car.toml"
    p.write_text("\n".join(f"{k} = {v!r}" for k, v in car.to_dict().items()))
    assert rb.HalfCar.from_toml(p) == car
    p.write_text("[vehicle]\nm_c = 650.0\n")
    assert rb.HalfCar.from_toml(p).m_c == 650.0
    p.write_text("m_c = 650.0\nmass = 3\n")
    with pytest.raises(ConfigError, match="mass"):
        rb.HalfCar.from_toml(p)
    p.write_text("[vehicle]\nkind = 'full'\n")
    with pytest.raises(ConfigError, match="kind"):
        rb.HalfCar.from_toml(p)
    q = rb.FullCar(track_f=1.6)
    p.write_text("\n".join(f"{k} = {v!r}" for k, v in q.to_dict().items()))
    assert rb.FullCar.from_toml(p) == q


def test_geometry_travels_and_conflicts_are_errors():
    sys = rb.half_car_model(rb.HalfCar(a=0.9, b=1.1))
    assert wheels_of(sys).wheelbase == pytest.approx(2.0)
    assert wheels_of(sys, 2.0).wheelbase == pytest.approx(2.0)  # agreeing is fine
    with pytest.raises(ParameterError, match="carries"):
        wheels_of(sys, rb.HalfCar())
    bare = control.ss(sys.A, sys.B, sys.C, sys.D, inputs=sys.input_labels,
                      outputs=sys.output_labels)
    with pytest.raises(ParameterError, match="geometry"):
        wheels_of(bare)
    assert wheels_of(bare, 2.0).x == (0.0, -2.0)
