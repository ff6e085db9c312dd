"""The plugin's less travelled paths: several rubbernecking zones, --rubberneck, parking,
vehicles removed by another client, and each way a run fails."""

import json
import math

import numpy as np
import pytest
from test_command import scenario

from sumo_iidm.cli import main
from sumo_iidm.errors import InputError, RunError
from sumo_iidm.plugin import Rubberneck, sumocfg
from sumo_iidm.plugin.command import parse_rubberneck

DT = 0.1


def test_each_zone_cuts_the_speed_by_its_own_phi_once_per_pass(tmp_path, sumo_simulation):
    """Two zones on one edge, gamma 1 (every vehicle rubbernecks on its first step inside):
    that step's speed is max(v + a dt, 0)(1 - phi) with the zone's phi, and only that one."""
    res = sumocfg.resolve(sumocfg.Request("motorway", tmp_path, seed=3, end=150.0))
    zones = [Rubberneck("m1", 1.0, 0.1, 500.0, 700.0), Rubberneck("m1", 1.0, 0.3, 1500.0, 1700.0)]
    cuts: dict[str, list] = {}
    with sumo_simulation(["-c", str(res.config)], seed=3, rubberneck=zones) as (api, plugin):
        while api.simulation.getTime() < 150.0:
            api.simulationStep()
            plugin.step()
            f = plugin.last
            if f is None:
                continue
            free = np.maximum(f.v + f.a * DT, 0.0)
            for k, vid in enumerate(f.ids):
                if free[k] > 0 and not f.limited[k] and not f.yielded[k]:
                    ratio = f.v_next[k] / free[k]
                    if abs(ratio - 1.0) > 1e-12:
                        pos = api.vehicle.getLanePosition(vid)
                        cuts.setdefault(vid, []).append((round(ratio, 9), pos))
        lanes_seen = plugin.counts.controlled_vehicles
    passed = [c for c in cuts.values() if len(c) == 2]
    assert lanes_seen > 50 and len(passed) > 30
    for c in cuts.values():
        assert len(c) <= 2, c  # once per pass through each zone
        for ratio, pos in c:
            zone = next(z for z in zones if z.start_m <= pos <= z.end_m)
            assert ratio == pytest.approx(1.0 - zone.phi, abs=1e-9), (ratio, pos)
    assert {r for c in passed for r, _ in c} == {0.9, 0.7}


@pytest.mark.parametrize(
    "text, zone",
    [
        ("m1:0.03:0.3", Rubberneck("m1", 0.03, 0.3)),
        ("m1:0.03:0.3:100:400", Rubberneck("m1", 0.03, 0.3, 100.0, 400.0)),
    ],
)
def test_rubberneck_zones_parse(text, zone):
    assert parse_rubberneck(text) == zone


@pytest.mark.parametrize(
    "text, words",
    [
        ("m1", ["EDGE:GAMMA:PHI"]),
        ("m1:0.1", ["EDGE:GAMMA:PHI"]),
        ("m1:x:0.3", ["EDGE:GAMMA:PHI"]),
        ("m1:0.1:0.3:100", ["EDGE:GAMMA:PHI"]),
        ("m1:1.5:0.3", ["gamma", "[0, 1]"]),
        ("m1:0.1:1.0", ["phi", "[0, 1)"]),
        ("m1:0.1:0.3:400:100", ["start 400", "after its end"]),
    ],
)
def test_bad_rubberneck_zones_are_one_line_of_bad_input(text, words, tmp_path, capsys):
    with pytest.raises(InputError) as err:
        parse_rubberneck(text)
    assert all(w in str(err.value) for w in words), str(err.value)
    code = main(["sumo", "-c", "motorway", "--rubberneck", text, "--out", str(tmp_path)])
    lines = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and "Traceback" not in lines[0]
    assert not (tmp_path / "summary.json").exists()


PARKING = """<routes>
    <vType id="car" length="5" minGap="2" accel="0.8" decel="1.5" speedDev="0">
        <param key="sumo-iidm.model" value="2d-iidm"/>
    </vType>
    <route id="r" edges="m1 m2"/>
    <vehicle id="parker" type="car" route="r" depart="0" departSpeed="max" departLane="0">
        <stop lane="m1_0" endPos="1500" duration="30" parking="true"/>
    </vehicle>
    <flow id="cars" type="car" route="r" begin="2" end="60" vehsPerHour="1200"
          departSpeed="max" departLane="0"/>
</routes>
"""


def test_a_parked_vehicle_leaves_control_and_comes_back_with_its_state(tmp_path, sumo_simulation):
    from sumo_iidm.plugin import examples

    (tmp_path / "r.rou.xml").write_text(PARKING)
    args = ["-n", str(examples.net_path("motorway")), "-r", str(tmp_path / "r.rou.xml"),
            "--step-length", "0.1", "--step-method.ballistic", "true"]  # fmt: skip
    phases = []
    with sumo_simulation(args, seed=5) as (api, plugin):
        while api.simulation.getMinExpectedNumber() > 0:
            api.simulationStep()
            plugin.step()
            if "parker" in api.vehicle.getIDList():
                parked = bool(api.vehicle.getStopState("parker") & 2)
                inside = "parker" in plugin.V
                T = plugin.V["T"][plugin.V.slot["parker"]] if inside else math.nan
                phases.append((api.simulation.getTime(), parked, inside, T))
        counts = plugin.counts
    parked = [p for p in phases if p[1]]
    # The stop's 30 s, and then the wait for a gap on the lane to leave the parking place.
    assert len(parked) * DT >= 30.0 - 1e-9
    assert not any(p[2] for p in parked)  # SUMO holds it while it parks
    before = [p for p in phases if p[0] < parked[0][0]]
    after = [p for p in phases if p[0] > parked[-1][0]]
    assert before[-1][2] and after[-1][2]  # controlled before and after
    # The time gap is the vehicle's state: it comes back with the value it had. (It may be
    # redrawn in the step it resumes, by eq. 5, with probability p1 = 0.015.)
    assert after[1][3] == before[-1][3] or after[2][3] == after[1][3]
    assert counts.collisions == 0 and counts.controlled_vehicles > 15


def test_a_vehicle_removed_by_another_client_leaves_control(tmp_path, sumo_simulation):
    res = sumocfg.resolve(sumocfg.Request("motorway", tmp_path, seed=2, end=120.0))
    removed = None
    with sumo_simulation(["-c", str(res.config)], seed=2) as (api, plugin):
        while api.simulation.getTime() < 120.0:
            api.simulationStep()
            plugin.step()
            if removed is None and api.simulation.getTime() > 60.0 and len(plugin.V) > 10:
                removed = plugin.V.ids[3]
                api.vehicle.remove(removed)
        assert removed is not None and removed not in plugin.V
        assert removed not in plugin.last.ids
        assert len(plugin.V) == len(api.vehicle.getIDList()) > 10
        counts = plugin.counts
    assert counts.collisions == 0


def _started(tmp_path):
    res = sumocfg.resolve(sumocfg.Request("motorway", tmp_path, seed=1, end=60.0))
    return ["-c", str(res.config)]


class _Reads:
    """The compiled calls (sumo/compiled.py) with `change(ids, v)` applied to each fleet read."""

    def __init__(self, batch, change):
        self.batch, self.change = batch, change

    def read(self, ids, before, v, pos):
        lanes = self.batch.read(ids, before, v, pos)
        if v is not None:
            self.change(ids, v)
        return lanes

    def __getattr__(self, name):
        return getattr(self.batch, name)


def _use(plugin, calls: str) -> None:
    if calls == "python":
        plugin._fn["batch"] = None
    elif plugin.calls != "compiled":
        pytest.skip(f"the compiled calls are not available here ({plugin.calls})")


def _break_speeds(plugin, change):
    """Make the plugin's speed reads pass through `change(vid, v) -> v`, on whichever path
    it reads them (the compiled calls or libsumo's getters from Python)."""
    fn = plugin._fn
    if fn["batch"] is not None:
        fn["batch"] = _Reads(fn["batch"], lambda ids, v: v.__setitem__(
            slice(None), [change(vid, x) for vid, x in zip(ids, v, strict=True)]))  # fmt: skip
    speed = fn["speed"]
    fn["speed"] = lambda vid: change(vid, speed(vid))


@pytest.mark.parametrize("calls", ["compiled", "python"])
def test_a_sumo_error_mid_step_is_a_run_error_with_the_time(tmp_path, sumo_simulation, calls):
    with sumo_simulation(_started(tmp_path), seed=1) as (api, plugin):
        _use(plugin, calls)
        for _ in range(200):
            api.simulationStep()
            plugin.step()

        def broken(vid, v):
            if vid == plugin.V.ids[0]:
                raise api.TraCIException(f"vehicle {vid} broke")
            return v

        _break_speeds(plugin, broken)
        api.simulationStep()
        with pytest.raises(RunError, match=r"SUMO failed at t = 20\.0 s: vehicle .* broke"):
            plugin.step()


@pytest.mark.parametrize("calls", ["compiled", "python"])
def test_a_non_finite_state_from_sumo_is_a_run_error_naming_the_vehicle(tmp_path,
                                                                        sumo_simulation, calls):  # fmt: skip
    with sumo_simulation(_started(tmp_path), seed=1) as (api, plugin):
        _use(plugin, calls)
        for _ in range(200):
            api.simulationStep()
            plugin.step()
        bad = plugin.V.ids[0]
        _break_speeds(plugin, lambda vid, v: math.nan if vid == bad else v)
        api.simulationStep()
        with pytest.raises(RunError, match=f"non-finite .* of vehicle {bad} at step 200"):
            plugin.step()


@pytest.mark.parametrize(
    "option, value, words",
    [
        ("--step-length", "0.5", ["step length is 0.5 s", "--step-length 0.1"]),
        ("--step-method.ballistic", "false", ["Euler", "--step-method.ballistic true"]),
    ],
)
def test_in_a_users_own_loop_what_the_plugin_cannot_change_is_refused(
    tmp_path, sumo_simulation, option, value, words
):
    args = _started(tmp_path) + [option, value]
    with pytest.raises(InputError) as err, sumo_simulation(args, seed=1):
        pass
    assert all(w in str(err.value) for w in words), str(err.value)


def test_sumo_failing_to_start_fails_the_run_and_the_summary_says_why(tmp_path, capsys,
                                                                       monkeypatch):  # fmt: skip
    import libsumo

    from sumo_iidm.plugin import run as plugin_run

    def refuse(args):
        raise libsumo.TraCIException("no licence for this network")

    monkeypatch.setattr(libsumo, "start", refuse)
    monkeypatch.setattr(plugin_run, "_api", lambda gui: libsumo)
    out = tmp_path / "out"
    code = main(["sumo", "-c", str(scenario(tmp_path)), "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1 and len(err) == 1 and "SUMO failed to start" in err[0]
    s = json.loads((out / "summary.json").read_text())
    assert s["complete"] is False and s["status"] == "failed"
    assert "no licence for this network" in s["reason"]
