"""A run's outputs: determinism, the light-cone identity, summaries, recorders."""

import json
import tomllib
import xml.etree.ElementTree as ET

import numpy as np
import pandas as pd
import pytest

from sumo_iidm.errors import RunError
from sumo_iidm.run import run
from sumo_iidm.scenario import load

SHORT_OPEN_ROAD = [
    "road.length_m=100000",
    "run.duration_s=600",
    "bottleneck.gamma=0.03",
    "bottleneck.phi=0.3",
]


def test_same_seed_same_bytes_other_seed_other_bytes(tmp_path):
    sets = ["run.duration_s=300", "traffic.density_veh_km=31"]
    a = run(load("ring", sets), tmp_path / "a", plot=False)
    b = run(load("ring", sets), tmp_path / "b", plot=False)
    c = run(load("ring", [*sets, "run.seed=2"]), tmp_path / "c", plot=False)
    assert a["complete"] and b["complete"]
    for name in ("trajectories.parquet", "detectors.xml", "scenario.toml"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()
    assert (tmp_path / "a" / "trajectories.parquet").read_bytes() != (
        tmp_path / "c" / "trajectories.parquet"
    ).read_bytes()
    assert c["seed"] == 2


def test_light_cone_truncation_is_exact(tmp_path):
    on = run(load("open-road", SHORT_OPEN_ROAD), tmp_path / "on", plot=False)
    off = run(
        load("open-road", [*SHORT_OPEN_ROAD, "run.light_cone=false"]), tmp_path / "off", plot=False
    )
    assert on["n_simulated"] < 0.5 * off["n_simulated"]  # it does leave vehicles out
    assert off["n_simulated"] == off["n_vehicles"] == 2280
    for name in ("trajectories.parquet", "detectors.xml"):
        assert (tmp_path / "on" / name).read_bytes() == (tmp_path / "off" / name).read_bytes()
    assert on["stats"] == off["stats"]


def test_open_road_outputs_no_collisions_and_window(tmp_path):
    s = run(load("open-road", SHORT_OPEN_ROAD), tmp_path / "o")
    assert s["complete"] and s["collisions"] == 0
    traj = pd.read_parquet(tmp_path / "o" / "trajectories.parquet")
    assert traj["x"].min() >= 86000 and traj["x"].max() <= 92000  # Fig. 5's window
    assert np.all(np.diff(np.unique(traj["t"])) == pytest.approx(1.0))
    assert (traj["v"] >= 0).all()
    # Fig. 5c's strong rubbernecking (phi 30 %) holds congestion upstream of the bottleneck
    # at 90 km and discharges free flow downstream. Second half, measured: 18.7 km/h in the
    # 1 km upstream, 113.6 km/h from 90.8 km on; without rubbernecking 69.5 and 73.1 km/h
    # (uniform flow relaxing), with phi 5 % 62.6 and 79.0 km/h.
    late = traj[traj["t"] >= 300.0]
    upstream = late[(late["x"] >= 89000.0) & (late["x"] < 90000.0)]["v"].mean() * 3.6
    downstream = late[late["x"] >= 90800.0]["v"].mean() * 3.6
    assert upstream < 0.5 * downstream
    assert downstream > 100.0  # the bottleneck's discharge is free flow
    for f in ("summary.json", "scenario.toml", "detectors.xml", "spacetime.png"):
        assert (tmp_path / "o" / f).is_file()


def test_summary_and_resolved_scenario(tmp_path):
    s = run(
        load("ring", ["run.duration_s=120", "traffic.density_veh_km=20"]),
        tmp_path / "r",
        plot=False,
    )
    on_disk = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert on_disk["complete"] is True
    for key in (
        "backend",
        "model",
        "seed",
        "n_vehicles",
        "steps",
        "wall_s",
        "step_wall_s",
        "collisions",
    ):
        assert key in on_disk
    assert on_disk["n_vehicles"] == 100 and on_disk["steps"] == 1200
    st = s["stats"]
    assert st["window_s"] == 60.0
    assert st["density_veh_km"] == pytest.approx(20.0)  # everyone on the ring is recorded
    assert st["flow_veh_h"] == pytest.approx(st["density_veh_km"] * st["mean_speed_kmh"])
    resolved = tomllib.loads((tmp_path / "r" / "scenario.toml").read_text())
    assert resolved["model"]["T3"] == 0.9 and resolved["versions"]["numpy"] == np.__version__
    # The resolved scenario runs again to the same bytes.
    again = run(load(str(tmp_path / "r" / "scenario.toml")), tmp_path / "r2", plot=False)
    assert again["complete"]
    assert (tmp_path / "r" / "trajectories.parquet").read_bytes() == (
        tmp_path / "r2" / "trajectories.parquet"
    ).read_bytes()


def test_detectors_count_every_vehicle_once_per_pass(tmp_path):
    # A free ring: flow at a loop equals density x speed, and counts are conserved.
    sets = ["run.duration_s=600", "traffic.density_veh_km=10", "output.detector_period_s=60"]
    run(load("ring", sets), tmp_path / "d", plot=False)
    root = ET.parse(tmp_path / "d" / "detectors.xml").getroot()
    rows = [iv.attrib for iv in root.iter("interval")]
    assert {r["id"] for r in rows} == {f"loop_{k * 1000}" for k in range(5)}
    traj = pd.read_parquet(tmp_path / "d" / "trajectories.parquet")
    distance = traj.groupby("id")["x"].apply(lambda x: np.sum(np.mod(np.diff(x), 5000)))
    passes_expected = distance.sum() / 5000.0 * 5  # five loops, each pass of the ring crosses all
    counted = sum(int(r["nVehContrib"]) for r in rows)
    assert abs(counted - passes_expected) <= 50 + 5  # the vehicles mid-lap at both ends
    late = [r for r in rows if float(r["begin"]) >= 300]
    speeds = np.array([float(r["speed"]) for r in late])
    assert np.all(speeds > 100 / 3.6)  # free flow near v_max at 10 veh/km


def test_platoon_leader_drives_its_profile(tmp_path):
    s = run(
        load("platoon", ["run.duration_s=200", "platoon.leader=constant:36"]),
        tmp_path / "p",
        plot=False,
    )
    assert s["complete"] and s["collisions"] == 0
    traj = pd.read_parquet(tmp_path / "p" / "trajectories.parquet")
    lead = traj[traj["id"] == 0].set_index("t")["v"]
    assert lead.loc[5.0] == pytest.approx(0.8 * 5.0)  # a_max * t while accelerating
    assert lead.loc[100.0] == pytest.approx(10.0)  # then 36 km/h held


def test_platoon_leader_from_csv(tmp_path):
    profile = tmp_path / "lead.csv"
    pd.DataFrame({"t": [0, 10, 20, 60], "v": [0, 5, 5, 8]}).to_csv(profile, index=False)
    scen = tmp_path / "p.toml"
    scen.write_text(
        'setup = "platoon"\n[platoon]\nvehicles = 5\nleader = "lead.csv"\n[run]\nduration_s = 60\n'
    )
    run(load(str(scen)), tmp_path / "out", plot=False)
    traj = pd.read_parquet(tmp_path / "out" / "trajectories.parquet")
    lead = traj[traj["id"] == 0].set_index("t")["v"]
    assert lead.loc[5.0] == pytest.approx(2.5) and lead.loc[40.0] == pytest.approx(6.5)


def test_interrupted_run_keeps_what_it_wrote_and_says_incomplete(tmp_path, monkeypatch):
    from sumo_iidm.engine import reference

    calls = {"n": 0}
    real = reference.ReferenceBackend.advance

    def flaky(self, n):
        calls["n"] += 1
        if calls["n"] == 300:
            raise KeyboardInterrupt
        return real(self, n)

    monkeypatch.setattr(reference.ReferenceBackend, "advance", flaky)
    with pytest.raises(KeyboardInterrupt):
        run(load("ring", ["run.duration_s=600"]), tmp_path / "i", plot=False)
    s = json.loads((tmp_path / "i" / "summary.json").read_text())
    assert s["complete"] is False and "interrupted" in s["reason"]
    assert not (tmp_path / "i" / "spacetime.png").exists()
    ET.parse(tmp_path / "i" / "detectors.xml")  # still valid XML
    traj = pd.read_parquet(tmp_path / "i" / "trajectories.parquet")
    assert traj["t"].max() == pytest.approx(299 * 1.0)  # nothing already recorded is lost


def test_collisions_fail_the_run(tmp_path, monkeypatch):
    from sumo_iidm import road

    real = road.initial_positions

    def overlapping(sc):
        x, v = real(sc)
        x[1] = x[0] - 1.0  # vehicle 1 starts inside vehicle 0 (bumper gap -4 m)
        return x, v

    monkeypatch.setattr(road, "initial_positions", overlapping)
    with pytest.raises(RunError, match="collision: vehicle 1 ran into vehicle 0 at step 0"):
        run(load("ring", ["run.duration_s=20"]), tmp_path / "c", plot=False)
    s = json.loads((tmp_path / "c" / "summary.json").read_text())
    assert s["complete"] is False and s["collisions"] == 1 and "step 0" in s["reason"]
    assert s["steps"] == 0  # the run ended at the colliding step, not after 20 s
    assert not (tmp_path / "c" / "spacetime.png").exists()


def test_a_failed_rerun_leaves_no_finished_looking_results_of_the_previous_run(
    tmp_path, monkeypatch
):
    run(load("ring", ["run.duration_s=30"]), tmp_path / "r")
    assert (tmp_path / "r" / "spacetime.png").exists()
    from sumo_iidm.engine import reference

    def broken(self, n):
        raise KeyboardInterrupt

    monkeypatch.setattr(reference.ReferenceBackend, "advance", broken)
    with pytest.raises(KeyboardInterrupt):
        run(load("ring", ["run.duration_s=30"]), tmp_path / "r")
    assert not (tmp_path / "r" / "spacetime.png").exists()
    assert json.loads((tmp_path / "r" / "summary.json").read_text())["complete"] is False


def _strict(text: str):
    """json.loads that refuses NaN and Infinity, as jq and JavaScript do."""

    def refuse(name):
        raise ValueError(f"not JSON: {name}")

    return json.loads(text, parse_constant=refuse)


def test_a_summary_with_a_non_finite_number_fails_the_run_and_names_the_field(
    tmp_path, monkeypatch
):
    """summary.json is strict JSON. A NaN in it (here the region's mean speed, as if
    averaged over nothing) fails the run: the file says failed, names the field, and holds
    null in its place; nothing is written as NaN."""
    from sumo_iidm.record import stats

    real = stats.RegionStats.result

    def nan_speed(self):
        return {**real(self), "mean_speed_kmh": float("nan")}

    monkeypatch.setattr(stats.RegionStats, "result", nan_speed)
    with pytest.raises(RunError, match=r"non-finite numbers in summary.json: "
                                       r"stats.mean_speed_kmh = nan"):  # fmt: skip
        run(load("ring", ["run.duration_s=20"]), tmp_path / "n", plot=False)
    s = _strict((tmp_path / "n" / "summary.json").read_text())
    assert s["complete"] is False and s["status"] == "failed"
    assert "stats.mean_speed_kmh" in s["reason"]
    assert s["stats"]["mean_speed_kmh"] is None
    assert s["stats"]["flow_veh_h"] > 0  # the finite fields are kept


def test_the_merged_trajectories_depend_on_the_rows_only_not_on_the_parts(tmp_path):
    # A run's parts are written with LZ4 and no dictionaries, for speed; the merged file
    # must be the bytes that the same rows give however they were cut into parts and
    # however those were encoded.
    import pyarrow.parquet as pq

    from sumo_iidm.record import trajectories

    g = np.random.default_rng(3)
    steps = [(float(t), np.arange(400), g.uniform(0, 5000, 400), g.uniform(0, 30, 400))
             for t in range(60)]  # fmt: skip

    def written(name: str, every: int) -> bytes:
        (tmp_path / name).mkdir()
        w = trajectories.TrajectoryWriter(tmp_path / name / trajectories.FILE)
        for k, (t, ids, x, v) in enumerate(steps):
            w.add(t, ids, x, v)
            if every and k % every == every - 1:
                w.checkpoint()
        w.close()
        assert not (tmp_path / name / trajectories.PARTS).exists()
        return (tmp_path / name / trajectories.FILE).read_bytes()

    one_part, many_parts = written("a", 0), written("b", 7)
    assert one_part == many_parts
    # parts encoded as they used to be (zstd, dictionaries), merged
    table = pq.read_table(tmp_path / "a" / trajectories.FILE)
    old = []
    for k, lo in enumerate(range(0, table.num_rows, 5000)):
        old.append(tmp_path / f"old-{k:06d}.parquet")
        pq.write_table(table.slice(lo, 5000), old[-1], compression="zstd")
    trajectories.merge(old, tmp_path / "merged.parquet", trajectories.schema(False))
    assert (tmp_path / "merged.parquet").read_bytes() == one_part
    # and the merged rows are the rows added, in their order
    for name, col in zip(("t", "id", "x", "v"), zip(*steps, strict=True), strict=True):
        want = np.concatenate([np.full(400, c) if name == "t" else c for c in col])
        assert np.array_equal(table[name].to_numpy(), want)
