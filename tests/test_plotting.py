"""The one plotting rule (#23): every plot function draws on the caller's axes when given
(``ax=``, keyword-only), on a new figure otherwise; result methods delegate to plotting.py;
``fig=`` is deprecated. What is drawn is checked against an independent computation."""

import control
import matplotlib.pyplot as plt
import numpy as np
import pytest

import ridebands as rb
from ridebands import plotting
from ridebands.errors import ParameterError, ParameterTypeError
from ridebands.timefreq import spectrogram, track_band


@pytest.fixture(autouse=True)
def _close():
    yield
    plt.close("all")


def test_a_multi_panel_plot_draws_on_the_callers_axes():
    """plot_design_bode on a caller's (2, 1) axes: no new figure, the gain curve is
    python-control's frequency response of the passive car, the phase below it."""
    car = rb.QuarterCar()
    passive = rb.quarter_car_model(car, road_input="velocity")
    fig, axes = plt.subplots(2, 1)
    n = len(plt.get_fignums())
    out_fig, out = plotting.plot_design_bode({}, passive, ax=axes, fmin=0.5, fmax=20.0)
    assert out_fig is fig and out.shape == (2, 1) and out[0, 0] is axes[0]
    assert len(plt.get_fignums()) == n
    line = axes[0].get_lines()[0]
    f = line.get_xdata()
    H = control.frequency_response(passive[passive.output_labels.index("z_s_ddot"), 0],
                                   2 * np.pi * f)
    np.testing.assert_allclose(line.get_ydata(), np.abs(H.complex).ravel(), rtol=1e-9)
    assert axes[1].get_ylabel() == "phase (°)" and axes[0].get_xlim() == (0.5, 20.0)
    with pytest.raises(ParameterError, match="2 matplotlib Axes"):
        plotting.plot_design_bode({}, passive, ax=axes[0])


def test_result_methods_delegate_and_fig_is_deprecated():
    x = np.sin(2 * np.pi * 8.0 * np.arange(0, 4, 1e-3))
    tfr = spectrogram(x, 1000.0)
    fig, ax = plt.subplots()
    n = len(plt.get_fignums())
    assert tfr.plot(ax=ax, fmax=30.0) is ax and len(plt.get_fignums()) == n
    mesh = ax.collections[0]
    assert mesh.get_array().size == tfr.power[tfr.f <= 30.0].size
    band = track_band(tfr, weighting=None)
    fig2, ax2 = plt.subplots()
    assert band.plot(ax=ax2, speed=False) is ax2
    np.testing.assert_array_equal(ax2.get_lines()[0].get_ydata(), band.f_peak)
    r = rb.stochastic.pem(rb.quarter_car_model(), "C", rb.ConstantSpeed(20.0),
                          np.linspace(0.1, 2.0, 20))
    axes = r.plot(outputs=["z_s_ddot"])
    np.testing.assert_array_equal(axes[0].get_lines()[0].get_ydata(), r.rms["z_s_ddot"])
    given = plt.figure()
    with pytest.warns(DeprecationWarning, match="ax="):
        f3, axes3 = plotting.plot_road(rb.ISORoad("C").profile(50.0, seed=1), fig=given)
    assert f3 is given and len(given.axes) == 2 and axes3[0].get_xscale() == "log"
    with pytest.raises(ParameterTypeError):
        plotting.plot_poles({"a": np.array([-1.0])}, ax="not axes")
    with pytest.raises(ParameterError, match="3d"):
        plotting.plot_tf_surface(tfr, ax=ax)
