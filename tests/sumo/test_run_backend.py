"""`run --backend sumo` end to end: same outputs as the reference, SUMO's own loops, faults."""

import json
import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pandas as pd
import pytest

from sumo_iidm.cli import main
from sumo_iidm.compare import compare
from sumo_iidm.record.detector_table import read_e1, read_run_detectors
from sumo_iidm.run import run
from sumo_iidm.scenario import load

RING = ["run.duration_s=300", "traffic.density_veh_km=31"]


@pytest.fixture(scope="module")
def ring_runs(tmp_path_factory):
    base = tmp_path_factory.mktemp("ring")
    s = run(load("ring", RING), base / "sumo", backend="sumo")
    r = run(load("ring", RING), base / "ref", plot=False)
    return base, s, r


def test_sumo_run_records_sumo_state_equal_to_the_reference(ring_runs):
    base, s, _ = ring_runs
    a = pd.read_parquet(base / "sumo" / "trajectories.parquet")
    b = pd.read_parquet(base / "ref" / "trajectories.parquet")
    assert len(a) == len(b) == 155 * 301
    assert np.array_equal(a["id"], b["id"]) and np.array_equal(a["t"], b["t"])
    assert np.max(np.abs(a["x"] - b["x"])) <= 1e-6
    assert np.max(np.abs(a["v"] - b["v"])) <= 1e-9
    assert s["backend"] == "sumo" and s["complete"] and s["sumo"]["controlled"]
    assert s["sumo"]["checks"] == 30  # every 100 steps SUMO's state was verified
    for f in ("summary.json", "scenario.toml", "spacetime.png", "run.sumocfg"):
        assert (base / "sumo" / f).is_file()


def test_sumo_loops_count_what_the_virtual_loops_count(ring_runs):
    base, _, _ = ring_runs
    sumo = read_e1(base / "sumo" / "detectors" / "e1.xml")
    virtual = read_e1(base / "sumo" / "detectors.xml")
    assert set(sumo["id"]) == set(virtual["id"])  # the same loops, by position
    per_loop_sumo = sumo.groupby("id")["nVehContrib"].sum()
    per_loop_virtual = virtual.groupby("id")["nVehContrib"].sum()
    # Both count every vehicle passing a loop; at most the one on a loop at the end differs.
    assert np.all(np.abs(per_loop_sumo - per_loop_virtual) <= 1)
    assert per_loop_sumo.sum() > 600  # 155 vehicles lapping a 5 km ring at ~50 km/h
    table = read_run_detectors(base / "sumo")
    assert set(table["source"]) == {"detectors.xml", "e1.xml"}


def test_native_sumo_model_runs_and_a_symmetric_ring_stays_symmetric(tmp_path):
    # SUMO's IDM is deterministic: from equal spacing and equal speeds every vehicle does
    # the same thing, so the ring stays homogeneous.
    s = run(load("ring", [*RING, "model.name=sumo-idm"]), tmp_path / "idm", backend="sumo")
    assert s["complete"] and not s["sumo"]["controlled"]
    traj = pd.read_parquet(tmp_path / "idm" / "trajectories.parquet")
    last = traj[traj["t"] == traj["t"].max()]
    assert last["v"].std() < 1e-6
    assert not (tmp_path / "idm" / "detectors.xml").exists()  # only SUMO's own loops
    ET.parse(tmp_path / "idm" / "detectors" / "e1.xml")


def test_native_models_need_the_sumo_backend(capsys, tmp_path):
    code = main(
        [
            "run",
            "ring",
            "--backend",
            "reference",
            "--model",
            "sumo-krauss",
            "--out",
            str(tmp_path / "x"),
        ]
    )
    assert code == 2
    assert "runs only with --backend sumo" in capsys.readouterr().err


def test_compare_writes_table_and_figures(tmp_path):
    table = compare("ring", ["2d-iidm", "sumo-idm"], tmp_path, ["run.duration_s=120"])
    assert list(table["model"]) == ["2d-iidm", "sumo-idm"]
    csv = pd.read_csv(tmp_path / "comparison.csv")
    assert csv["mean_speed_kmh"].between(10, 130).all()
    assert "| sumo-idm |" in (tmp_path / "comparison.md").read_text()
    for f in ("spacetime.png", "fundamental.png"):
        assert (tmp_path / f).stat().st_size > 10_000


def test_sumo_collision_fails_the_run_with_a_reason(tmp_path, monkeypatch, capsys):
    from sumo_iidm import road

    real = road.initial_positions

    def overlapping(sc):
        x, v = real(sc)
        x[1] = x[0] - 1.0
        return x, v

    monkeypatch.setattr(road, "initial_positions", overlapping)
    code = main(
        [
            "run",
            "ring",
            "--backend",
            "sumo",
            "--set",
            "run.duration_s=20",
            "--out",
            str(tmp_path / "c"),
        ]
    )
    assert code == 1
    assert "run failed" in capsys.readouterr().err
    s = json.loads((tmp_path / "c" / "summary.json").read_text())
    assert s["complete"] is False and s["reason"]
    ET.parse(tmp_path / "c" / "detectors" / "e1.xml")  # closed, valid XML


def test_unrepresentable_ring_length_is_bad_input(capsys, tmp_path):
    code = main(
        [
            "run",
            "ring",
            "--backend",
            "sumo",
            "--set",
            "road.length_m=5000.123",
            "--out",
            str(tmp_path / "x"),
        ]
    )
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Traceback" not in err[0]


@pytest.mark.parametrize("model", ["sumo-krauss", "2d-iidm"])
def test_platoon_leader_drives_its_profile_on_sumo(tmp_path, model):
    sets = ["run.duration_s=120", "platoon.leader=constant:36", f"model.name={model}"]
    s = run(load("platoon", sets), tmp_path / "p", backend="sumo", plot=False)
    assert s["complete"]
    traj = pd.read_parquet(tmp_path / "p" / "trajectories.parquet")
    lead = traj[traj["id"] == 0].set_index("t")["v"]
    assert lead.loc[5.0] == pytest.approx(0.8 * 5.0)  # a_max * t while accelerating
    assert lead.loc[100.0] == pytest.approx(10.0)  # then v_l = 36 km/h, held
    followers = traj[(traj["id"] > 0) & (traj["t"] >= 100.0)]
    assert followers["v"].max() < 10.0 * 1.5  # nobody runs away from the platoon


def test_vehicles_whose_speed_never_changes_are_still_driven_by_the_controller(tmp_path):
    # At 25 veh/km from v_max, vehicles with d_desired <= d keep exactly v_max in the first
    # step (equation (4) gives a = 0 there). They must still be under the controller's
    # command, not SUMO's own model, from the very first step.
    sets = ["run.duration_s=30", "traffic.density_veh_km=25", "sumo.check_every=1"]
    s = run(load("ring", sets), tmp_path / "r", backend="sumo", plot=False)
    assert s["complete"] and s["sumo"]["checks"] == 300


@pytest.mark.skipif(shutil.which("xvfb-run") is None, reason="needs xvfb-run for sumo-gui")
def test_gui_run_matches_the_headless_run(tmp_path):
    # --gui drives sumo-gui through traci on a virtual screen; the trajectories are SUMO's
    # either way, so they equal the headless run's to rounding.
    env = {**os.environ, "PYTHONWARNINGS": "ignore"}
    sets = ["--set", "run.duration_s=20"]
    proc = subprocess.run(
        [
            "xvfb-run",
            "-a",
            sys.executable,
            "-m",
            "sumo_iidm",
            "run",
            "ring",
            "--gui",
            *sets,
            "--out",
            str(tmp_path / "gui"),
        ],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    run(load("ring", ["run.duration_s=20"]), tmp_path / "ref", plot=False)
    a = pd.read_parquet(tmp_path / "gui" / "trajectories.parquet")
    b = pd.read_parquet(tmp_path / "ref" / "trajectories.parquet")
    assert len(a) == len(b) and np.max(np.abs(a["x"] - b["x"])) <= 1e-6


@pytest.mark.parametrize("model", ["2d-iidm", "sumo-krauss"])
def test_sumo_runs_are_reproducible_to_the_byte(tmp_path, model):
    sets = ["run.duration_s=60", f"model.name={model}"]
    for name in ("a", "b"):
        run(load("ring", sets), tmp_path / name, backend="sumo", plot=False)
    for f in ("trajectories.parquet", "detectors/e1.xml"):
        a = (tmp_path / "a" / f).read_bytes()
        b = (tmp_path / "b" / f).read_bytes()
        if f.endswith(".xml"):  # SUMO stamps its output with the wall-clock date
            a, b = (x.split(b"-->", 1)[1] for x in (a, b))
        assert a == b
    # ...and the seed matters: 2D-IIDM's time gaps, Krauss's dawdling.
    run(load("ring", [*sets, "run.seed=2"]), tmp_path / "c", backend="sumo", plot=False)
    other = (tmp_path / "c" / "trajectories.parquet").read_bytes()
    assert other != (tmp_path / "a" / "trajectories.parquet").read_bytes()
