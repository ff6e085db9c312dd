import numpy as np
import pandas as pd
import pytest

from sumo_iidm.analysis.platoon import (
    car_order,
    concavity,
    plot_spacetime,
    speed_std_by_car,
    steady_window,
)

N_CARS = 25


def _profile(kind):
    n = np.arange(1, N_CARS + 1, dtype=float)
    u = (n - 1) / (N_CARS - 1)
    return {"sqrt": 0.3 + 4.0 * np.sqrt(u), "linear": 0.3 + 4.0 * u, "quad": 0.3 + 4.0 * u**2}[kind]


@pytest.mark.parametrize(
    ("kind", "sign", "ok"), [("sqrt", 1, True), ("linear", 0, True), ("quad", -1, False)]
)
def test_concavity_classes_growth_shape(kind, sign, ok):
    c = concavity(_profile(kind))
    assert c.concave_or_linear is ok
    if sign == 0:
        assert abs(c.chord_index) < 1e-9
        assert abs(c.second_difference) < 1e-9
        assert abs(c.quadratic_curvature) < 1e-9
    else:
        # sqrt lies ~1/6 of the rise above its chord, the parabola ~1/6 below
        assert sign * c.chord_index == pytest.approx(1 / 6, abs=0.03)
        assert np.sign(c.second_difference) == -sign
        assert np.sign(c.quadratic_curvature) == -sign
    d = c.as_dict()
    assert set(d) >= {"chord_index", "concave_or_linear"} and isinstance(
        d["concave_or_linear"], bool
    )


def test_concavity_is_robust_to_noise_on_linear_growth():
    rng = np.random.default_rng(3)
    noisy = _profile("linear") + 0.1 * rng.standard_normal(N_CARS)
    assert concavity(noisy).concave_or_linear
    assert not concavity(_profile("quad") + 0.1 * rng.standard_normal(N_CARS)).concave_or_linear


def test_concavity_rejects_non_growing_profile():
    with pytest.raises(ValueError):
        concavity(np.full(10, 2.0))


def _synthetic_platoon(amplitudes_kmh, v_l_kmh=30.0, t_end=600.0, dt=1.0):
    """Car k oscillates around v_l with amplitude a_k after a start-up ramp (leader first)."""
    t = np.arange(0.0, t_end + dt / 2, dt)
    rows = []
    spacing = 20.0
    for k, a in enumerate(amplitudes_kmh):
        v = np.minimum(t / 100.0, 1.0) * v_l_kmh + a * np.sin(2 * np.pi * t / 60.0 + k) * (t >= 100)
        x = 1000.0 - k * spacing + np.cumsum(v / 3.6) * dt
        rows.append(pd.DataFrame({"t": t, "id": 100 + k, "x": x, "v": v / 3.6}))
    return pd.concat(rows, ignore_index=True).sample(frac=1.0, random_state=1)


def test_speed_std_by_car_matches_sinusoid_amplitude():
    amps = np.linspace(0.0, 6.0, 10)
    traj = _synthetic_platoon(amps)
    order = car_order(traj)
    assert list(order) == [100 + k for k in range(10)]  # leader first, by position
    window = steady_window(traj, order[0], tol_kmh=0.5)
    assert window[0] == pytest.approx(100.0, abs=1.0) and window[1] == pytest.approx(600.0)
    res = speed_std_by_car(traj, window=(120.0, 599.0))
    assert list(res["car"]) == list(range(1, 11))
    # a sine of amplitude a has standard deviation a / sqrt(2) over whole periods
    np.testing.assert_allclose(res["std_kmh"], amps / np.sqrt(2), atol=0.05)
    np.testing.assert_allclose(res["mean_kmh"], 30.0, atol=0.1)
    # the default window is the leader's steady window and gives the same numbers
    res2 = speed_std_by_car(traj)
    # (it starts within 2 km/h of v_l, so it holds a few seconds of the ramp)
    np.testing.assert_allclose(res2["std_kmh"], amps / np.sqrt(2), atol=0.15)


def test_plot_spacetime_writes_png(tmp_path):
    traj = _synthetic_platoon(np.linspace(0.0, 6.0, 8))
    out = tmp_path / "platoon.png"
    plot_spacetime(traj, out, title="v_l = 30 km/h")
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
