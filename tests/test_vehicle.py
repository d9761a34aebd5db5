"""Half-car model against the paper's printed H, C, D (Eq. 15-19) and Table 1."""

import control
import numpy as np
import pytest

import ridebands as rb
from ridebands.errors import ConfigError, ParameterError
from ridebands.vehicle import G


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
    sys = rb.half_car_model(car)
    np.testing.assert_allclose(sys.A, paper_H(car), rtol=1e-14, atol=1e-12)


def test_outputs_equal_paper_y_equals_Cvdot_plus_Dv():
    car = rb.HalfCar()
    sys = rb.half_car_model(car)
    Cp = np.zeros((4, 8))
    Cp[0, 1] = Cp[1, 3] = 1.0
    # The paper prints D with ones at (1, 2) and (2, 4), which would add z_c_dot and phi_c_dot
    # to the accelerations of Eq. 18; Eq. 18 defines y1 = z_c_ddot, so rows 1-2 are zero here
    # (docs/model.md, "Corrections to the paper").
    Dp = np.zeros((4, 8))
    Dp[2, [0, 2, 4]] = [1, car.a, -1]
    Dp[3, [0, 2, 6]] = [1, -car.b, -1]
    rng = np.random.default_rng(1)
    H = paper_H(car)
    for _ in range(5):
        v = rng.standard_normal(8)
        q = rng.standard_normal(2)
        r = np.zeros(8)
        r[5], r[7] = car.k_tf / car.m_tf * q[0], car.k_tr / car.m_tr * q[1]
        vdot = H @ v + r
        y_paper = Cp @ vdot + Dp @ v
        y = np.asarray(sys.C) @ v + np.asarray(sys.D) @ q
        np.testing.assert_allclose(y[:4], y_paper, rtol=1e-12, atol=1e-12)
        # dynamic tire loads k_t (z_t - q)
        np.testing.assert_allclose(y[4:], [car.k_tf * (v[4] - q[0]), car.k_tr * (v[6] - q[1])],
                                   rtol=1e-12)


def test_modes_match_reference():
    f = rb.modes_hz(rb.half_car_model())
    np.testing.assert_allclose(f, [0.822, 0.911, 8.309, 8.537], atol=0.002)


def test_signal_names():
    sys = rb.half_car_model(actuators=True)
    assert sys.state_labels == ["z_c", "z_c_dot", "phi_c", "phi_c_dot",
                                "z_tf", "z_tf_dot", "z_tr", "z_tr_dot"]
    assert sys.input_labels == ["q_f", "q_r", "u_f", "u_r"]
    assert sys.output_labels == ["z_c_ddot", "phi_c_ddot", "defl_f", "defl_r", "tire_f", "tire_r"]
    vel = rb.half_car_model(road_input="velocity", actuators=True)
    assert vel.state_labels == ["defl_f", "defl_r", "tire_defl_f", "tire_defl_r",
                                "z_c_dot", "phi_c_dot", "z_tf_dot", "z_tr_dot"]
    assert vel.input_labels == ["q_f_dot", "q_r_dot", "u_f", "u_r"]


def test_velocity_form_is_the_same_system():
    """G_disp(s) = G_vel(s)·s for the road inputs; the actuator paths are identical."""
    d = rb.half_car_model(actuators=True)
    v = rb.half_car_model(actuators=True, road_input="velocity")
    w = np.geomspace(0.1, 500, 60)
    Gd = d(1j * w)
    Gv = v(1j * w)
    np.testing.assert_allclose(Gd[:, :2], Gv[:, :2] * (1j * w), rtol=1e-8, atol=1e-9)
    np.testing.assert_allclose(Gd[:, 2:], Gv[:, 2:], rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(np.sort_complex(d.poles()), np.sort_complex(v.poles()), rtol=1e-9)


def test_actuator_static_gain_is_analytic():
    """A static internal force u_f: tires carry no net change (no external force), so the
    wheels stay put, the rear deflection is zero and the front extends by u_f/k_f."""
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
    # a step of one support of a statically determinate car: at rest no load or deflection
    # changes (the car only tilts), so the step settles to the zero DC gain
    np.testing.assert_allclose(np.asarray(control.dcgain(sys))[2:, 0], 0.0, atol=1e-9)
    np.testing.assert_allclose(r.outputs[2:, 0, -1], 0.0, atol=1e-6 * 106420)
    road = control.ss([], [], [], [[1.0], [1.0]], inputs=["q"], outputs=["q_f", "q_r"],
                      name="road")
    ic = control.interconnect([road, sys], inputs=["q"], outputs=["z_c_ddot", "defl_f"])
    assert ic.input_labels == ["q"] and ic.output_labels == ["z_c_ddot", "defl_f"]
    # system_norm equals an independent dense frequency sweep
    sub = sys[["z_c_ddot"], ["q_f"]]
    w = np.linspace(1, 200, 40000)
    peak = np.max(np.abs(sub(1j * w)))
    assert control.system_norm(sub, p="inf") == pytest.approx(peak, rel=1e-3)


def test_static_loads_balance():
    car = rb.HalfCar()
    fa, ra = car.static_axle_loads
    assert fa + ra == pytest.approx(car.m_c * G)
    assert fa * car.a == pytest.approx(ra * car.b)  # moment about the barycenter
    ft, rt = car.static_tire_loads
    assert ft + rt == pytest.approx((car.m_c + car.m_tf + car.m_tr) * G)


@pytest.mark.parametrize("field,value", [("m_c", -1.0), ("J_c", 0.0), ("k_f", float("nan")),
                                         ("a", float("inf")), ("c_f", -5.0), ("k_tr", "x")])
def test_bad_parameters_name_field(field, value):
    with pytest.raises(ParameterError) as e:
        rb.HalfCar(**{field: value})
    assert e.value.field == field and field in str(e.value)


def test_zero_damping_allowed_and_replace():
    car = rb.HalfCar().replace(c_f=0.0, k_f=12000)
    assert car.c_f == 0.0 and car.k_f == 12000.0
    with pytest.raises(ParameterError, match="k_z"):
        car.replace(k_z=1.0)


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
