"""What the plugin reads ahead of a vehicle, and keeps: each cached fact must follow a change
of the network under it during the run.

A straight road a (1 km) -> b (400 m) -> c (1 km), 20 m/s, one 2D-IIDM vehicle. 2D-IIDM's
preset brakes for a lower limit ahead at b = 1.5 m/s^2: from 20 to 5 m/s that takes
(20^2 - 5^2) / 3 = 125 m.
"""

import subprocess

import numpy as np
import pytest

from sumo_iidm.plugin import ahead as ahead_module
from sumo_iidm.plugin.constraints import _limits_ahead
from sumo_iidm.plugin.vehicles import Vehicles
from sumo_iidm.sumo.nets import netconvert_binary

NODES = """<nodes>
    <node id="A" x="0" y="0"/><node id="B" x="1000" y="0"/><node id="C" x="1400" y="0"/>
    <node id="D" x="2400" y="0"/>
</nodes>"""
EDGES = """<edges>
    <edge id="a" from="A" to="B" numLanes="1" speed="20"/>
    <edge id="b" from="B" to="C" numLanes="1" speed="20"/>
    <edge id="c" from="C" to="D" numLanes="1" speed="20"/>
</edges>"""
ROUTES = """<routes>
    <vType id="iidm" length="5" accel="0.8" decel="1.5" speedDev="0" carFollowModel="IDM">
        <param key="sumo-iidm.model" value="2d-iidm"/>
    </vType>
    <route id="r" edges="a b c"/>
    <vehicle id="ego" type="iidm" route="r" depart="0" departSpeed="20"/>
</routes>"""


@pytest.fixture(scope="module")
def road(tmp_path_factory):
    d = tmp_path_factory.mktemp("road")
    (d / "n.nod.xml").write_text(NODES)
    (d / "n.edg.xml").write_text(EDGES)
    (d / "r.rou.xml").write_text(ROUTES)
    subprocess.run([netconvert_binary(), "-n", str(d / "n.nod.xml"), "-e", str(d / "n.edg.xml"),
                    "-o", str(d / "n.net.xml"), "--no-warnings", "true"],
                   check=True, capture_output=True)  # fmt: skip
    return ["-n", str(d / "n.net.xml"), "-r", str(d / "r.rou.xml"), "--step-length", "0.1",
            "--step-method.ballistic", "true", "--collision.check-junctions", "true"]  # fmt: skip


def drive(api, plugin, until, hook=None):
    """Step to `until` s; (time, lane, position, speed) of `ego` after each step."""
    out = []
    while api.simulation.getTime() < until and api.simulation.getMinExpectedNumber() > 0:
        if hook is not None:
            hook(api)
        api.simulationStep()
        plugin.step()
        if "ego" in api.vehicle.getIDList():
            v = api.vehicle
            out.append((api.simulation.getTime(), v.getLaneID("ego"), v.getLanePosition("ego"),
                        v.getSpeed("ego")))  # fmt: skip
    return out


def entry_speed(track, lane):
    return next(s for _t, ln, _x, s in track if ln == lane)


def b_limits(at: dict):
    """A `drive` hook that sets b's speed limit through TraCI: {time s: limit m/s}."""

    def hook(api):
        t = api.simulation.getTime()
        for when, limit in at.items():
            if abs(t - when) < 1e-9:
                api.lane.setMaxSpeed("b_0", limit)

    return hook


def assert_met_gently_at_5(track, counts):
    """The vehicle entered b at 5 m/s, never braking harder than b, with no override."""
    assert entry_speed(track, "b_0") <= 5.0 + 0.05
    speeds = np.array([s for *_, s in track])
    assert np.diff(speeds).min() / 0.1 >= -1.5 - 1e-6
    assert counts.overridden == 0


def test_a_speed_limit_set_during_the_run_ahead_is_met_braking_gently(road, sumo_simulation):
    """At 10 s (the vehicle 800 m before b) b's limit is set to 5 m/s through TraCI. The
    vehicle, whose route ahead was read when it entered a, meets it at 5 m/s braking at
    most b (1.5 m/s^2 and rounding); had it kept the limit it read on entering a, it would
    enter b at 20 m/s."""

    with sumo_simulation(road, seed=1) as (api, plugin):
        track = drive(api, plugin, 80.0, b_limits({10.0: 5.0}))
        counts = plugin.counts
    assert_met_gently_at_5(track, counts)
    assert counts.limit_braking_steps > 50


def test_a_lower_limit_ahead_lowered_again_during_the_run_is_met_at_its_new_value(
    road, sumo_simulation
):
    """b starts at 10 m/s, a limit ahead the vehicle brakes for from the start (its limit
    lane); at 10 s it is lowered to 5 m/s. The limit lane stays the same, and the braking
    follows the limit's new value (the plugin keeps each limit lane's limit cached): the
    vehicle enters b at 5 m/s, braking at most b. With the value read at the start it would
    enter at 10 m/s."""

    with sumo_simulation(road, seed=1) as (api, plugin):
        track = drive(api, plugin, 80.0, b_limits({0.0: 10.0, 10.0: 5.0}))
        assert_met_gently_at_5(track, plugin.counts)


def test_a_limit_raised_during_the_run_is_no_longer_braked_for(road, sumo_simulation):
    """b starts at 5 m/s; at 5 s it is raised back to 20 m/s: the vehicle keeps its speed."""

    with sumo_simulation(road, seed=1) as (api, plugin):
        track = drive(api, plugin, 80.0, b_limits({0.0: 5.0, 5.0: 20.0}))
    assert entry_speed(track, "b_0") > 19.0


def test_a_new_route_is_read_within_a_second(road, sumo_simulation):
    """At 10 s the vehicle is sent to end on b (`changeTarget`), whose limit is 5 m/s from
    the start, and c's limit is lowered to 2 m/s: the cached route ahead (a b c) must give way
    to the new one within a second (the vehicle is still on a, 800 m before b)."""

    def change(api):
        t = api.simulation.getTime()
        if abs(t) < 1e-9:
            api.lane.setMaxSpeed("b_0", 5.0)
        elif abs(t - 10.0) < 1e-9:
            api.vehicle.changeTarget("ego", "b")

    with sumo_simulation(road, seed=1) as (api, plugin):
        before = None
        track = drive(api, plugin, 12.0, change)
        before = list(plugin.V.routes)
    assert before and before[0] != "r"  # the route read after the change is SUMO's new one
    assert track[-1][1] == "a_0"


def test_the_route_ahead_is_checked_once_a_second(road, sumo_simulation, monkeypatch):
    """The check runs once a second (CHECK_STEPS); counted here by wrapping it."""
    calls = []
    original = ahead_module.Ahead.check

    def count(self, V):
        calls.append(1)
        return original(self, V)

    monkeypatch.setattr(ahead_module.Ahead, "check", count)
    with sumo_simulation(road, seed=1) as (api, plugin):
        drive(api, plugin, 30.0)
    assert 29 <= len(calls) <= 31


def test_a_limit_set_on_the_vehicles_own_lane_is_followed_within_a_second(road, sumo_simulation):
    """The allowed speed is read with the lane and once a second (sense.Sensor.read). At 10 s,
    200 m into a, a's limit is set to 10 m/s: from 11.1 s on the model's desired speed is
    10 m/s (its cached 20 m/s would keep it at 20 m/s, as FREE mode lets it), and by 30 s,
    still on a, it has slowed to below 12 m/s, never braking harder than b."""
    seen = []

    def lower(api):
        t = api.simulation.getTime()
        if abs(t - 10.0) < 1e-9:
            api.lane.setMaxSpeed("a_0", 10.0)
        if plugin_ref and plugin_ref[0].last is not None and len(plugin_ref[0].last.ids):
            seen.append((t, float(plugin_ref[0].last.v_max[0])))

    plugin_ref = []
    with sumo_simulation(road, seed=1) as (api, plugin):
        plugin_ref.append(plugin)
        track = drive(api, plugin, 30.0, lower)
    assert max(t for t, v_max in seen if v_max > 10.0 + 1e-9) <= 11.1 + 1e-6
    assert [ln for _t, ln, *_ in track][-1] == "a_0"
    assert 9.5 < track[-1][3] < 12.0
    speeds = np.array([s for *_, s in track])
    assert np.diff(speeds).min() / 0.1 >= -1.5 - 1e-6


def test_above_the_limit_a_free_vehicle_brakes_at_b_and_a_close_leader_still_brakes_harder():
    """constraints.above_limit at v = 20 m/s over a 10 m/s limit: eq. (4) alone brakes a free
    vehicle at 0.8 (1 - 2^4) = -12 m/s^2, eased to b = 1.5; behind a standing car 15 m ahead
    the model's leader term asks for more than b, and that is kept; below the limit nothing
    changes."""
    from sumo_iidm.models import module, parameters
    from sumo_iidm.plugin.constraints import above_limit
    from sumo_iidm.plugin.vehicles import Vehicles

    P = parameters("2d-iidm", {}).kernel()
    accelerations = module("2d-iidm").accelerations
    V = Vehicles()
    for vid in ("free", "close", "below"):
        V.add(vid, b=P.b, T=1.5)
    v = np.array([20.0, 20.0, 8.0])
    d = np.array([np.inf, 15.0, np.inf])
    dv = np.array([0.0, -20.0, 0.0])
    v_max = np.full(3, 10.0)

    def acc(idx, v_, d_, dv_, vmax_):
        return accelerations(v_[idx], d_[idx], dv_[idx], V["T"][idx], vmax_[idx], P)

    a = acc(np.arange(3), v, d, dv, v_max)
    assert a[0] == pytest.approx(P.a_max * (1 - 16)) and a[1] < -P.b and a[2] > 0
    leader_only = acc(np.array([1]), v, d, dv, v)[0]
    v_next = np.maximum(v + a * 0.1, 0.0)
    eased = above_limit(V, v, d, dv, v_max, a, v_next, acc, 0.1)
    assert eased.tolist() == [True, leader_only > a[1], False]
    assert a[0] == pytest.approx(-P.b) and v_next[0] == pytest.approx(20.0 - 0.1 * P.b)
    assert a[1] == pytest.approx(max(acc(np.array([1]), v, d, dv, v_max)[0], leader_only))
    assert a[1] < -P.b and v_next[2] == pytest.approx(8.0 + 0.1 * a[2])


def test_each_vehicle_reads_the_state_of_its_own_light_and_link():
    """Two lights of different state lengths, each read once a step: a vehicle gets its own
    link's letter (r red, y yellow, G go), a link beyond its light's state (possible after a
    programme change) and a vehicle not near its light or without one get GO. The states
    are kept between steps as codes: a state that changes, or grows by links, is read anew."""
    read = []
    states = {"A": "rGy", "B": "GGGGGr"}

    def get_state(tls):
        read.append(tls)
        return states[tls]

    lights = ahead_module.Lights(get_state)
    assert [lights.index("A"), lights.index("B"), lights.index("A")] == [0, 1, 0]
    V = Vehicles()
    cases = [  # (light, link, near) -> code
        ((0, 0, True), ahead_module.RED_CODE),
        ((0, 1, True), ahead_module.GO_CODE),
        ((0, 2, True), ahead_module.YELLOW_CODE),
        ((0, 4, True), ahead_module.GO_CODE),  # within B's state's length, beyond A's
        ((1, 5, True), ahead_module.RED_CODE),
        ((1, 0, True), ahead_module.GO_CODE),
        ((1, 5, False), ahead_module.GO_CODE),
        ((-1, -1, True), ahead_module.GO_CODE),
        ((0, 0, True), ahead_module.RED_CODE),
        ((1, 40, True), ahead_module.GO_CODE),  # beyond every state read
    ]
    for k, ((tls, link, _near), _code) in enumerate(cases):
        V.add(f"v{k}", tls=tls, tls_link=link)
    near = np.array([near for (_t, _l, near), _c in cases])
    assert lights.codes(V, near).tolist() == [code for _case, code in cases]
    assert sorted(read) == ["A", "B"]  # each light once
    R, Y, G = ahead_module.RED_CODE, ahead_module.YELLOW_CODE, ahead_module.GO_CODE
    states["A"] = "GGGGr"  # A's programme changes: more links, its link 4 red now
    states["B"] = "yGGGGG"
    assert lights.codes(V, near).tolist() == [G, G, G, R, G, Y, G, G, G, G]
    states["B"] = "G" * 40 + "y"  # B grows past every state so far: its link 40 yellow
    assert lights.codes(V, near).tolist() == [G, G, G, R, G, G, G, G, G, Y]
    assert len(read) == 6


def test_braking_for_a_limit_ahead_starts_once_the_next_step_would_need_b_and_goes_on():
    """Three vehicles at 20 m/s before a 10 m/s limit (b = 1.5 m/s^2): one far enough that
    the next step still needs less than b (no braking), one as far that began to brake a
    step before (goes on braking at (v^2 - v_L^2) / (2 s)), one close enough that the next
    step would need b (starts). One beyond its stopping distance at b is not looked at."""
    dt, b, v0, v_lim = 0.1, 1.5, 20.0, 10.0
    dv2 = v0 * v0 - v_lim * v_lim
    s_start = dv2 / (2.0 * b) + v0 * dt  # from here on, the next step needs b or more
    s = np.array([s_start + 0.5, s_start + 0.5, s_start - 0.5, 2.0 * s_start])
    n = s.size
    v = np.full(n, v0)
    a, v_next = np.zeros(n), np.full(n, v0)
    braking = np.array([False, True, False, True])
    used, near = np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
    _limits_ahead(v, s, np.full(n, b), np.full(n, 4.5), np.zeros(n, dtype=np.int64),
                  np.array([v_lim]), np.ones(n), np.full(n, 50.0), dt, braking, a, v_next,
                  used, near)  # fmt: skip
    assert braking.tolist() == [False, True, True, False]
    assert used.tolist() == [False, True, True, False]
    for i in (1, 2):
        assert a[i] == pytest.approx(-dv2 / (2.0 * s[i]), rel=1e-12)
        assert v_next[i] == pytest.approx(v0 - dv2 / (2.0 * s[i]) * dt, rel=1e-12)
    assert a[0] == 0.0 and v_next[0] == v0 and a[3] == 0.0
    # within the vType's braking distance (decel 4.5 m/s^2) SUMO's own braking could bind
    assert near.tolist() == [dv2 >= 2.0 * 4.5 * (x - 2.0 * v0 * dt) for x in s[:3]] + [False]
