"""Kerner's jam parameters (analysis/jams.py): recovered from a jam whose values are known,
and on 2D-IIDM's own wide moving jam (Fig. 4c) consistent with the flux balance."""

import json

import numpy as np
import pytest
from synthetic_jam import RingJam, ring_jam_trajectories

from sumo_iidm.analysis import jams
from sumo_iidm.analysis.classify import classify_run
from sumo_iidm.run import run
from sumo_iidm.scenario import load


def _only_jam(jam: RingJam, t_end=1200.0) -> dict:
    traj = ring_jam_trajectories(jam, t_end)
    res = classify_run(traj, "ring", ring_length=jam.ring_length_m)
    json.dumps(res)  # goes into summary.json as is
    assert res["label"].endswith("+J") and res["n_jams"] == 1
    return res["jams"][0]


@pytest.mark.parametrize(
    "jam",
    [
        RingJam(),  # Kerner's characteristic values: -15 km/h, 1800 veh/h
        RingJam(n_vehicles=120, front_speed_kmh=-12.0, v_free_kmh=100.0, a=1.5),
        RingJam(n_vehicles=170, jam_spacing_m=8.0, front_speed_kmh=-19.0, v_free_kmh=70.0),
    ],
)
def test_synthetic_jam_parameters_are_recovered(jam):
    j = _only_jam(jam)
    # the front is fitted on 30 s x 100 m cells: a few tenths of a km/h
    assert j["front_speed_kmh"] == pytest.approx(jam.front_speed_kmh, abs=0.3)
    # Edie's flow past the acceleration zone is the cruise-phase flow, exactly (< 0.1 %
    # measured; a window from the front itself reads 6-9 % low)
    assert j["outflow_veh_h"] == pytest.approx(jam.outflow_veh_h, rel=0.01)
    assert j["outflow_density_veh_km"] == pytest.approx(jam.outflow_density_veh_km, rel=0.01)
    assert j["outflow_speed_kmh"] == pytest.approx(jam.v_free_kmh, rel=0.005)
    # inside: the standing vehicles, and the few braking or starting below 15 km/h, which
    # take the density 3-4 % below 1 / s_j
    assert j["jam_speed_kmh"] < 1.0
    assert j["jam_density_veh_km"] == pytest.approx(jam.jam_density_veh_km, rel=0.06)
    assert j["jam_density_veh_km"] <= jam.jam_density_veh_km
    # line J from the outflow and the front speed ends at the standing density
    assert j["line_j_jam_density_veh_km"] == pytest.approx(jam.jam_density_veh_km, rel=0.02)


def test_outflow_window_leaves_the_acceleration_zone_out(monkeypatch):
    # accelerating at 0.6 m/s^2 to 80 km/h takes 410 m; in that zone the density is higher
    # and the flow lower (4 % over a window from the front, measured)
    jam = RingJam(a=0.6)
    assert _only_jam(jam)["outflow_veh_h"] == pytest.approx(jam.outflow_veh_h, rel=0.01)
    monkeypatch.setattr(jams, "OUTFLOW_WINDOW_M", (0.0, 1000.0))
    assert _only_jam(jam)["outflow_veh_h"] < 0.97 * jam.outflow_veh_h


def test_two_jams_close_together_each_show_the_outflow():
    # the second jam's tail is 970 m downstream of the first jam's front: the window stops
    # 200 m short of it, before the vehicles brake (without that margin the braking zone
    # takes one outflow 2.9 % low, measured)
    jam = RingJam(n_vehicles=170, second_jam_at=0.2)
    res = classify_run(ring_jam_trajectories(jam, 1200.0), "ring", ring_length=5000.0)
    assert res["n_jams"] == 2
    for j in res["jams"]:
        assert j["front_speed_kmh"] == pytest.approx(jam.front_speed_kmh, abs=0.3)
        assert j["outflow_veh_h"] == pytest.approx(jam.outflow_veh_h, rel=0.01)


def test_the_inside_of_each_jam_is_every_slow_sample_in_its_cells(monkeypatch):
    # `inside` takes the slow samples once a run and looks up each jam's cells among them;
    # it must give what a mask of the jam's cells over all samples gives, bit for bit. Two
    # jams, on fields of 51 x 50 and 61 x 50 cells (time by space; a cell's number depends
    # on the field's width).
    seen = []

    def checked(track, cc, s, v_jam_kmh):
        got = inside(track, cc, s, v_jam_kmh)
        mask = jams._track_mask(track, cc.field.speed_kmh.shape, cc.periodic)
        rows, cols = mask.shape
        ok = (s.row >= 0) & (s.row < rows) & (s.col >= 0) & (s.col < cols)
        sel = np.zeros(s.t.size, dtype=bool)
        sel[ok] = mask[s.row[ok], s.col[ok]]
        sel &= jams.to_kmh(s.v) < v_jam_kmh
        d = s.spacing[sel]
        d = d[np.isfinite(d)]
        assert got["jam_samples"] == int(sel.sum()) > 0
        assert got["jam_speed_kmh"] == float(jams.to_kmh(s.v[sel].mean()))
        assert got["jam_density_veh_km"] == float(1000.0 / d.mean())
        seen.append(mask.shape)
        return got

    inside = jams.inside
    monkeypatch.setattr(jams, "inside", checked)
    jam = RingJam(n_vehicles=170, second_jam_at=0.2)
    for t_end in (1500.0, 1800.0):
        res = classify_run(ring_jam_trajectories(jam, t_end), "ring", ring_length=5000.0)
        assert res["n_jams"] == 2
    assert sorted(set(seen)) == [(51, 50), (61, 50)]


def test_spacings_to_the_leader_on_ring_and_open_road():
    t = np.array([0.0, 0.0, 0.0, 1.0, 1.0])
    x = np.array([10.0, 90.0, 50.0, 20.0, 5.0])
    ring = jams.spacings(t, x, 100.0)
    assert ring.tolist() == [40.0, 20.0, 40.0, 85.0, 15.0]  # the front-most wraps
    road = jams.spacings(t, x, None)
    assert road[:3].tolist()[0] == 40.0 and np.isnan(road[1]) and np.isnan(road[3])


def test_outflow_stops_at_the_bottleneck():
    # the synthetic jam on an open road, its front from 2500 m upstream; downstream of a
    # bottleneck at 3200 m every vehicle is slowed to half speed. The outflow window
    # (300..1000 m ahead of the front) reaches past 3200 m for the first 70 s; cut at the
    # bottleneck it reads the jam's outflow, uncut it reads 3.6 % low (measured).
    jam = RingJam()
    traj = ring_jam_trajectories(jam, 300.0)
    traj.loc[traj["x"] > 3200.0, "v"] *= 0.5
    x_range = (0.0, jam.ring_length_m)
    uncut = classify_run(traj, "open_road", x_range=x_range)["jams"][0]
    cut = classify_run(traj, "open_road", x_range=x_range, bottleneck_m=3200.0)["jams"][0]
    assert cut["outflow_veh_h"] == pytest.approx(jam.outflow_veh_h, rel=0.01)
    assert uncut["outflow_veh_h"] < 0.98 * jam.outflow_veh_h


def test_fig4c_jam_obeys_the_flux_balance(tmp_path):
    """2D-IIDM's megajam on the 5 km ring (Fig. 4c, seed 1). Its parameters, measured
    (reference backend): front -13.2 km/h, outflow 1514 veh/h at 54 km/h and 28 veh/km;
    line J then ends at 142.7 veh/km, the density of vehicles standing at the jam gap d0,
    1000 / (L_veh + d0) = 142.9 veh/km. Over 5 seeds the jams of this run have fronts of
    -9.6 to -14.0 km/h and outflows of 1416-1585 veh/h. Measured under the literal reading
    of eq. (5) (under the default range reading the outflow is free flow, README)."""
    sc = load("fig4c", ["model.time_gap=literal"])
    summary = run(sc, tmp_path / "run", "reference", plot=False, progress=False)
    first = summary["classification"]
    wide = max(first["jams"], key=lambda j: j["t_end_s"] - j["t_start_s"])
    p = sc.params
    standing = 1000.0 / (p.L_veh + p.d0)
    assert -15.0 < wide["front_speed_kmh"] < -11.0
    assert 1400.0 < wide["outflow_veh_h"] < 1650.0
    assert wide["line_j_jam_density_veh_km"] == pytest.approx(standing, rel=0.05)
    # the outflow is not free flow: about v_c, far below the 80 km/h threshold
    assert p.v_c_kmh < wide["outflow_speed_kmh"] < 65.0
    # every jam reports its parameters, None where its outflow was not seen long enough
    keys = {"outflow_veh_h", "jam_density_veh_km", "jam_speed_kmh", "line_j_jam_density_veh_km"}
    assert all(keys <= set(j) for j in first["jams"])
