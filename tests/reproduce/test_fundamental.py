"""Fundamental diagrams and critical densities, on small sweeps and synthetic points."""

import numpy as np
import pandas as pd
import pytest

from sumo_iidm.analysis import fundamental as fd
from sumo_iidm.sweep import Sweep, run_sweep


def test_crossing_interpolates_and_brackets():
    value, bracket = fd.crossing(np.array([10, 20, 30, 40]), np.array([0, 0, 1, 1]))
    assert value == pytest.approx(25.0) and bracket == (20.0, 30.0)
    value, _ = fd.crossing(np.array([30, 10, 20]), np.array([1.0, 0.0, 0.25]))  # unsorted
    assert value == pytest.approx(20 + 10 * (0.25 / 0.75))
    assert fd.crossing(np.array([10, 20]), np.array([0.0, 0.4])) == (None, None)


def _points(branch, densities, jammed):
    return pd.DataFrame({"branch": branch, "nominal_density": densities, "jammed": jammed})


def test_k1_from_the_megajam_branch_and_k2_from_the_homogeneous_one():
    pts = pd.concat(
        [
            _points("megajam", [15, 20, 25, 30], [False, False, True, True]),
            _points("homogeneous", [15, 20, 25, 30, 40, 45], [False] * 4 + [True, True]),
        ]
    )
    k1, k2 = fd.critical_densities(pts, "2d-iidm")
    assert (k1.name, k1.bracket) == ("K_1", (20.0, 25.0))
    assert (k2.name, k2.bracket) == ("K_2", (30.0, 40.0))
    (kc,) = fd.critical_densities(pts, "2d-idm")
    assert kc.name == "K_c" and kc.value == k2.value


@pytest.fixture(scope="module")
def idm_sweep(tmp_path_factory):
    # 2D-IDM from homogeneous: free at 12 and 16 veh/km, F->J at 28 and 32 (Fig. 1)
    out = tmp_path_factory.mktemp("fd")
    sweep = Sweep(
        "fig1",
        vary=["traffic.density_veh_km=12,16,28,32"],
        overrides=["road.length_m=3000", "run.duration_s=900", "output.record_every_s=5"],
    )
    res = run_sweep(sweep, out, workers=2, progress=False)
    assert res.failed == 0
    return out, res.table


def test_free_branch_flows_at_about_rho_v_max(idm_sweep):
    _, table = idm_sweep
    g = fd.global_points(table)
    free = g[g["nominal_density"] <= 16]
    assert not free["jammed"].any()
    # free flow near v_max = 120 km/h, with fluctuations: q = rho * v, v above 90 km/h
    ratio = free["flow_veh_h"] / (free["density_veh_km"] * 120.0)
    assert ((ratio > 0.75) & (ratio <= 1.0)).all()


def test_kc_lies_between_surviving_and_breaking_densities(idm_sweep):
    _, table = idm_sweep
    g = fd.global_points(table)
    assert g[g["nominal_density"] >= 28]["jammed"].all()
    (kc,) = fd.critical_densities(g, "2d-idm")
    assert kc.bracket == (16.0, 28.0) and 16.0 < kc.value < 28.0


def test_detector_points_agree_with_the_ring_in_free_flow(idm_sweep, tmp_path):
    out, table = idm_sweep
    d = fd.detector_points(out, table)
    assert set(d["nominal_density"]) == {12.0, 16.0, 28.0, 32.0}
    free = d[d["nominal_density"] == 12.0]
    # q / v_harmonic estimates the density: on average within 15 % of N / L
    assert free["density_veh_km"].mean() == pytest.approx(12.0, rel=0.15)
    assert (free["speed_kmh"] > 90).all()
    jam = d[d["nominal_density"] == 32.0]
    assert jam["speed_kmh"].min() < 20.0  # the loops see the jams
    png = tmp_path / "fd.png"
    fd.plot(
        fd.global_points(table),
        d,
        png,
        "test",
        fd.critical_densities(fd.global_points(table), "2d-idm"),
    )
    assert png.stat().st_size > 10_000
