"""The shared stepping loop: update rule, time-gap process, road ends, detectors."""

import numpy as np
import pytest

from sumo_iidm.engine.fleet import Fleet
from sumo_iidm.engine.step import FRONT, REAR
from sumo_iidm.models import idm2d, iidm2d, parameters

P = parameters("2d-iidm")


def fleet(x, v, **kw):
    kw.setdefault("model", iidm2d)
    params = kw.pop("params", P)
    return Fleet(
        P=params.kernel(),
        L_veh=params.L_veh,
        dt=0.1,
        seed=kw.pop("seed", 1),
        ids=np.arange(len(x)),
        x=np.asarray(x, float),
        v=np.asarray(v, float),
        **kw,
    )


def test_one_step_is_the_ballistic_update():
    f = fleet([100.0, 40.0], [10.0, 12.0])
    x0, v0 = f.x.copy(), f.v.copy()
    f.advance(1)
    a = f.a
    v1 = np.maximum(v0 + a * 0.1, 0.0)
    assert np.array_equal(f.v, v1)
    assert np.array_equal(f.x, x0 + (v0 + v1) * 0.5 * 0.1)


def test_speed_is_clipped_at_zero_not_negative():
    # A hard brake from 1 m/s towards an obstacle 0.5 m ahead: a*dt is far below -v.
    f = fleet([10.0, 4.5], [0.0, 1.0])
    f.advance(1)
    assert f.a[1] * 0.1 < -1.0
    assert f.v[1] == 0.0
    assert f.x[1] == pytest.approx(4.5 + 0.5 * 1.0 * 0.1)


def _redraws(f, steps):
    changes = 0
    values = []
    for _ in range(steps):
        before = f.T.copy()
        f.advance(1)
        changed = f.T != before
        changes += int(changed.sum())
        values.append(f.T[changed])
    return changes, np.concatenate(values)


def test_time_gap_redraws_with_p1_at_low_speed_within_T1_T1_plus_T2():
    # A standing megajam stays at rest (d = d_desired = d0): every speed is <= v_c.
    n = 200
    f = fleet((n - 1 - np.arange(n)) * 7.0 + 5.0, np.zeros(n), ring_length=n * 7.0)
    changes, values = _redraws(f, 2000)
    trials = n * 2000
    assert np.all(f.v == 0.0)
    assert abs(changes - 0.015 * trials) < 5 * np.sqrt(trials * 0.015 * 0.985)
    assert values.min() >= 0.5 and values.max() <= 2.4
    assert values.min() < 0.6 and values.max() > 2.3  # the whole range is used


def test_time_gap_redraws_with_p2_at_high_speed_within_T3_T3_plus_T4():
    params = parameters("2d-iidm", {"p2": 0.05})  # different from p1: the right one is used
    n = 100
    spacing = 10_000.0  # so far apart that everyone drives freely at v_max
    f = fleet(
        (n - 1 - np.arange(n)) * spacing,
        np.full(n, 120 / 3.6),
        ring_length=n * spacing,
        params=params,
    )
    changes, values = _redraws(f, 2000)
    trials = n * 2000
    assert abs(changes - 0.05 * trials) < 5 * np.sqrt(trials * 0.05 * 0.95)
    assert values.min() >= 0.9 and values.max() <= 2.4
    assert values.min() < 1.0


def test_2d_idm_time_gaps_stay_in_T1_T1_plus_T2_at_any_speed():
    params = parameters("2d-idm")
    f = fleet([1e6, 0.0], [33.0, 33.0], model=idm2d, params=params, ring_length=2e6)
    _, values = _redraws(f, 3000)
    assert values.size > 0 and values.min() >= 0.5 and values.max() <= 2.4


def test_open_road_front_vehicle_is_removed_and_the_next_drives_freely():
    L = 1000.0
    f = fleet([990.0, 960.0], [20.0, 20.0], road_end=L)
    while f.head == 0:
        f.advance(1)
    assert f.x[0] > L and f.x[0] - 20.0 * 0.1 <= L + 1e-9  # removed on the step it passed L
    f.advance(1)
    # Alone now: the free-road acceleration of equation (4).
    v = f.v[1] - f.a[1] * 0.1
    assert f.a[1] == pytest.approx(0.8 * (1 - (v / (120 / 3.6)) ** 4), rel=1e-9)


def test_ring_front_vehicle_follows_the_last_one_a_lap_ahead():
    L = 100.0
    f = fleet([50.0, 10.0], [0.0, 0.0], ring_length=L)
    f.advance(1)
    # Vehicle 0's leader is vehicle 1, 40 + ... : gap = 10 + L - 50 - 5 = 55 m.
    d_expected = 10.0 + L - 50.0 - 5.0
    z = 2.0 / d_expected  # at rest the desired gap is d0
    assert f.a[0] == pytest.approx(0.8 * (1 - z * z))


def test_rubbernecking_cuts_speed_by_phi_at_most_once():
    n = 50
    x = 1000.0 - np.arange(n) * 100.0
    f = fleet(
        x, np.full(n, 10.0), road_end=5000.0, bottleneck=np.array([1500.0, 1800.0, 1.0, 0.7])
    )  # gamma 1: at the first step inside
    f.advance(3000)
    assert np.all(f.rubbed[: f.tail] == 1)  # everyone went through the zone, once each


def test_detector_crossings_are_found_inside_the_step():
    f = fleet([95.0], [10.0], det_pos=[100.0], road_end=1e6)
    ev = f.advance(20)
    kinds = list(ev.kind)
    assert kinds == [FRONT, REAR]
    # Nearly constant free acceleration a: the front covers 5 m and the rear 10 m.
    a = 0.8 * (1 - (10 / (120 / 3.6)) ** 4)
    t_front = (-10 + np.sqrt(100 + 2 * a * 5)) / a
    t_rear = (-10 + np.sqrt(100 + 2 * a * 10)) / a
    assert ev.time[0] == pytest.approx(t_front, abs=2e-3)
    assert ev.time[1] == pytest.approx(t_rear, abs=2e-3)
    assert ev.speed[0] == pytest.approx(10 + a * t_front, abs=2e-3)
