"""Lane changes, mixed traffic, red lights and stops, driven through the plugin."""

import subprocess

import numpy as np
import pytest

from sumo_iidm.plugin import sumocfg
from sumo_iidm.sumo import nets


def test_after_a_lane_change_the_leader_is_the_nearest_vehicle_ahead_on_the_new_lane(
    tmp_path, sumo_simulation
):
    res = sumocfg.resolve(sumocfg.Request("motorway", tmp_path, seed=4, end=300.0))
    checked = 0
    with sumo_simulation(["-c", str(res.config)], seed=4) as (api, plugin):
        v = api.vehicle
        lane_before = {}
        while api.simulation.getTime() < 300.0:
            api.simulationStep()
            plugin.step()
            rec = plugin.last
            lanes = {vid: v.getLaneID(vid) for vid in v.getIDList()}
            for i, vid in enumerate(rec.ids):
                old, new = lane_before.get(vid), lanes[vid]
                if old is None or old == new or old[:-2] != new[:-2] or new.startswith(":"):
                    continue  # not a lane change on one edge
                pos = v.getLanePosition(vid)
                ahead = [(v.getLanePosition(o), o) for o, ln in lanes.items()
                         if ln == new and v.getLanePosition(o) > pos]  # fmt: skip
                if not ahead:
                    continue
                nearest = min(ahead)[1]
                assert rec.leaders[i] == nearest, (vid, rec.leaders[i], nearest)
                rear = v.getLanePosition(nearest) - v.getLength(nearest)
                assert abs(rec.d[i] - (rear - pos)) < 1e-6
                checked += 1
            lane_before = lanes
        counts = plugin.counts
    assert checked >= 20, checked
    assert counts.collisions == 0 and counts.teleports == 0 and counts.overridden == 0


def _single_lane(tmp_path, controlled: bool) -> str:
    """Krauss (sigma 0) vehicles k0..k4 first, then 2D-IIDM and Krauss alternating."""
    road = nets.straight(5000.0, cache=tmp_path / "nets")
    vehicles = [(f"k{i}", "krauss", 4.0 * i) for i in range(5)]
    for i in range(5):
        vehicles += [(f"i{i}", "iidm", 20.0 + 8 * i), (f"k{5 + i}", "krauss", 24.0 + 8 * i)]
    param = '<param key="sumo-iidm.model" value="2d-iidm"/>' if controlled else ""
    rows = "\n".join(
        f'<vehicle id="{vid}" type="{t}" route="r" depart="{dep}" departSpeed="max"/>'
        for vid, t, dep in vehicles
    )
    (tmp_path / "r.rou.xml").write_text(f"""<routes>
<vType id="krauss" sigma="0" speedDev="0" length="5" minGap="2.5" accel="1.5" decel="4.5"/>
<vType id="iidm" speedDev="0" length="5" minGap="2" accel="0.8" decel="1.5">{param}</vType>
<route id="r" edges="road"/>
{rows}
</routes>""")
    return str(road.net)


def _trajectories(api, plugin, steps=1500):
    out = {}
    for _ in range(steps):
        api.simulationStep()
        if plugin is not None:
            plugin.step()
        for vid in api.vehicle.getIDList():
            out.setdefault(vid, []).append(
                (api.simulation.getTime(), api.vehicle.getLanePosition(vid),
                 api.vehicle.getSpeed(vid))
            )  # fmt: skip
    return {k: np.array(x) for k, x in out.items()}


def test_uncontrolled_vehicles_with_no_controlled_vehicle_ahead_move_as_without_the_plugin(
    tmp_path, sumo_simulation
):
    common = ["--route-files", str(tmp_path / "r.rou.xml"), "--step-length", "0.1",
              "--step-method.ballistic", "true", "--seed", "1"]  # fmt: skip
    net = _single_lane(tmp_path, controlled=True)
    with sumo_simulation(["-n", net, *common], seed=1) as (api, plugin):
        with_plugin = _trajectories(api, plugin)
        assert plugin.counts.controlled_vehicles == 5
    net = _single_lane(tmp_path, controlled=False)
    with sumo_simulation(["-n", net, *common], seed=1) as (api, _):
        without = _trajectories(api, None)
    for vid in (f"k{i}" for i in range(5)):
        assert np.array_equal(with_plugin[vid], without[vid]), vid  # bit for bit
    # Behind a 2D-IIDM vehicle a Krauss vehicle follows another leader: the plugin acted.
    assert not np.array_equal(with_plugin["k5"], without["k5"])


TLS_NODES = """<nodes>
    <node id="a" x="0" y="0" type="priority"/>
    <node id="b" x="600" y="0" type="traffic_light"/>
    <node id="c" x="1200" y="0" type="priority"/>
</nodes>"""
TLS_EDGES = """<edges>
    <edge id="in" from="a" to="b" numLanes="1" speed="20"/>
    <edge id="out" from="b" to="c" numLanes="1" speed="20"/>
</edges>"""
TLS_ROUTES = """<routes>
    <vType id="iidm" length="5" minGap="2" accel="0.8" decel="1.5" speedDev="0">
        <param key="sumo-iidm.model" value="2d-iidm"/>
    </vType>
    <route id="r" edges="in out"/>
    <flow id="f" type="iidm" route="r" begin="0" end="200" vehsPerHour="900" departSpeed="max"/>
    <vehicle id="stopper" type="iidm" route="r" depart="5" departSpeed="max">
        <stop lane="out_0" endPos="400" duration="20"/>
    </vehicle>
</routes>"""


def test_red_lights_and_stops_are_not_driven_through(tmp_path, sumo_simulation):
    from sumo_iidm.sumo.nets import netconvert_binary

    (tmp_path / "n.nod.xml").write_text(TLS_NODES)
    (tmp_path / "n.edg.xml").write_text(TLS_EDGES)
    (tmp_path / "r.rou.xml").write_text(TLS_ROUTES)
    net = tmp_path / "n.net.xml"
    subprocess.run([netconvert_binary(), "-n", str(tmp_path / "n.nod.xml"), "-e",
                    str(tmp_path / "n.edg.xml"), "-o", str(net), "--no-warnings", "true"],
                   check=True, capture_output=True)  # fmt: skip
    args = ["-n", str(net), "-r", str(tmp_path / "r.rou.xml"), "--step-length", "0.1",
            "--step-method.ballistic", "true", "--collision.check-junctions", "true",
            "--collision.mingap-factor", "0"]  # fmt: skip
    crossings = {}
    stopped = []
    could_stop = set()  # at the onset of red: able to stop with emergencyDecel before the line
    with sumo_simulation(args, seed=2) as (api, plugin):
        lane = {}
        signal = "G"
        while api.simulation.getMinExpectedNumber() > 0:
            before, signal = signal, api.trafficlight.getRedYellowGreenState("b")[0]
            if signal in "rR" and before not in "rR":
                could_stop |= {
                    vid for vid in api.lane.getLastStepVehicleIDs("in_0")
                    if api.vehicle.getSpeed(vid) ** 2 / 2 <= api.vehicle.getEmergencyDecel(vid)
                    * (api.lane.getLength("in_0") - api.vehicle.getLanePosition(vid))
                }  # fmt: skip
            api.simulationStep()
            plugin.step()
            for vid in api.vehicle.getIDList():
                now = api.vehicle.getLaneID(vid)
                if lane.get(vid) == "in_0" and now != "in_0":
                    crossings[vid] = signal  # the signal while it crossed the stop line
                lane[vid] = now
                if vid == "stopper" and now == "out_0" and api.vehicle.getSpeed(vid) == 0.0:
                    stopped.append(api.vehicle.getLanePosition(vid))
        counts = plugin.counts
    assert len(crossings) == counts.controlled_vehicles > 40
    # On red only a vehicle past the point of no return drives on (SUMO's own rule).
    reds = [vid for vid, s in crossings.items() if s in "rR"]
    assert not could_stop & set(reds) and len(reds) <= 2, reds
    assert len(could_stop) > 3  # a queue formed at each red
    assert counts.virtual_leader_steps > 0 and counts.collisions == 0
    # The stop was served where it is, for its duration (0.1 s steps), then left.
    assert len(stopped) >= 200 and abs(np.median(stopped) - 400.0) < 0.2


TURN_NODES = """<nodes>
    <node id="a" x="0" y="0" type="priority"/><node id="b" x="500" y="0" type="priority"/>
    <node id="c" x="1000" y="0" type="priority"/><node id="d" x="500" y="-400" type="priority"/>
</nodes>"""
TURN_EDGES = """<edges>
    <edge id="in" from="a" to="b" numLanes="2" speed="15"/>
    <edge id="out" from="b" to="c" numLanes="1" speed="15"/>
    <edge id="side" from="b" to="d" numLanes="1" speed="15"/>
</edges>"""
# Only the right lane turns right: a turner that departs on the left lane must change into
# the dense stream of controlled vehicles on the right lane before the junction.
TURN_CONNECTIONS = """<connections>
    <connection from="in" to="side" fromLane="0" toLane="0"/>
    <connection from="in" to="out" fromLane="1" toLane="0"/>
</connections>"""
TURN_ROUTES = """<routes>
    <vType id="iidm" length="5" minGap="2" accel="0.8" decel="1.5" speedDev="0"
           carFollowModel="IDM">
        <param key="sumo-iidm.model" value="2d-iidm"/>
    </vType>
    <flow id="main" type="iidm" begin="0" end="300" vehsPerHour="1700" departLane="0"
          departSpeed="max" from="in" to="side"/>
    <flow id="turn" type="iidm" begin="20" end="300" vehsPerHour="150" departLane="1"
          departSpeed="max" from="in" to="side"/>
</routes>"""


def _turners(tmp_path, sumo_simulation, cooperate: bool):
    from sumo_iidm.sumo.nets import netconvert_binary

    for name, text in (("n.nod.xml", TURN_NODES), ("n.edg.xml", TURN_EDGES),
                       ("n.con.xml", TURN_CONNECTIONS), ("r.rou.xml", TURN_ROUTES)):
        (tmp_path / name).write_text(text)
    net = tmp_path / "n.net.xml"
    subprocess.run([netconvert_binary(), "-n", str(tmp_path / "n.nod.xml"), "-e",
                    str(tmp_path / "n.edg.xml"), "-x", str(tmp_path / "n.con.xml"), "-o",
                    str(net), "--no-warnings", "true"], check=True, capture_output=True)
    args = ["-n", str(net), "-r", str(tmp_path / "r.rou.xml"), "--step-length", "0.1",
            "--step-method.ballistic", "true", "--time-to-teleport", "60", "--seed", "1"]
    arrived = {"main": 0, "turn": 0}
    teleports = 0
    with sumo_simulation(args, seed=1, cooperate=cooperate) as (api, plugin):
        while api.simulation.getTime() < 400.0:
            api.simulationStep()
            plugin.step()
            for vid in api.simulation.getArrivedIDList():
                arrived[vid.split(".")[0]] += 1
            teleports += api.simulation.getStartingTeleportNumber()
        counts = plugin.counts
    return arrived, teleports, counts


def test_a_vehicle_that_must_leave_its_lane_is_let_in_by_the_controlled_stream(
    tmp_path, sumo_simulation
):
    # Measured over seeds 1-3: with yielding 10 of about 12 turners arrive, 0-2 teleports,
    # 558-649 yielding vehicle-steps; without it (no yield to a vehicle whose lane does not
    # end beside another, as before) 4 arrive and 4-5 wait at the lane end until SUMO
    # teleports them. Margins: 2 arrivals, 1-2 teleports.
    (tmp_path / "on").mkdir()
    (tmp_path / "off").mkdir()
    arrived, teleports, counts = _turners(tmp_path / "on", sumo_simulation, True)
    assert arrived["turn"] >= 8 and teleports <= 2, (arrived, teleports)
    assert counts.yield_steps > 300 and counts.collisions == 0
    arrived, teleports, counts = _turners(tmp_path / "off", sumo_simulation, False)
    assert arrived["turn"] <= 5 and teleports >= 3, (arrived, teleports)


def test_a_yield_brakes_no_harder_than_the_models_b_even_where_decel_allows_more():
    """merging.yield_to with a standing merger 12 m ahead of a follower at 15 m/s: the model
    behind it would brake far beyond decel (4.5 m/s^2, SUMO's default cars); the yield is
    reached at b (1.5 m/s^2), not at decel, because SUMO's lane changer judges the gap in
    front of a braking vehicle by that braking alone (a yield at decel let slower mergers in
    7 m in front). The follower's own faster plan is left where it is slower already."""
    from sumo_iidm.models import module, parameters
    from sumo_iidm.plugin.merging import Merger, yield_to
    from sumo_iidm.plugin.vehicles import Vehicles

    P = parameters("2d-iidm", {}).kernel()
    accelerations = module("2d-iidm").accelerations
    V = Vehicles()
    for vid in ("f", "g"):
        V.add(vid, b=P.b, decel=4.5, d0=P.d0, min_gap=1.0, T=1.2)
    v = np.array([15.0, 15.0])
    d = np.array([np.inf, np.inf])
    v_max = np.full(2, P.v_max)

    def acc(idx, v_, d_, dv_, vmax_):
        return accelerations(v_[idx], d_[idx], dv_[idx], V["T"][idx], vmax_[idx], P)

    a = np.array([0.5, -3.0])
    v_next = v + a * 0.1
    v_next[1] = 0.0  # already stopping on its own plan: the yield must not raise it
    mergers = {"f": Merger("m", 12.0, 5.0), "g": Merger("m2", 12.0, 5.0)}
    out = yield_to(mergers, V, v, d, v_max, a, v_next, acc, lambda m: 0.0, 0.1)
    assert acc(np.array([0]), v, np.array([11.0, 11.0]), -v, v_max)[0] < -4.5
    assert out == [(0, "m")]
    assert a[0] == pytest.approx(-P.b) and v_next[0] == pytest.approx(15.0 - 0.1 * P.b)
    assert v_next[1] == 0.0


def test_a_vehicle_beside_a_merger_falls_back_behind_it_at_b():
    """Two controlled vehicles side by side, each needing the other's lane before the lane
    end (a spider network, seed 1: car784 and car774 stood side by side at a light for 300 s
    until SUMO teleported one of them). The one whose front is behind (getNeighbors' distance
    <= 0, where the model has no value) brakes at b to fall back behind the merger; where
    stopping at b from both speeds would not bring it behind (a merger standing beside it),
    it is not a follower and drives on."""
    from sumo_iidm.models import module, parameters
    from sumo_iidm.plugin.merging import Merger, _followers, yield_to
    from sumo_iidm.plugin.vehicles import Vehicles

    P = parameters("2d-iidm", {}).kernel()
    accelerations = module("2d-iidm").accelerations
    V = Vehicles()
    V.add("f", b=P.b, decel=4.5, d0=P.d0, min_gap=1.0, T=1.2)
    v = np.array([7.7])
    d = np.array([40.0])
    v_max = np.full(1, P.v_max)

    def acc(idx, v_, d_, dv_, vmax_):
        # the model is never evaluated at a gap where it has no value
        assert (d_[idx] > 0).all(), d_[idx]
        return accelerations(v_[idx], d_[idx], dv_[idx], V["T"][idx], vmax_[idx], P)

    a = np.array([0.3])
    v_next = v + a * 0.1
    out = yield_to({"f": Merger("m", -2.2, 4.8)}, V, v, d, v_max, a, v_next, acc,
                   lambda m: 8.7, 0.1)  # fmt: skip
    assert out == [(0, "m")]
    assert a[0] == pytest.approx(-P.b) and v_next[0] == pytest.approx(7.7 - 0.1 * P.b)

    class FakeVehicle:
        def __init__(self, speeds):
            self.speeds = speeds

        def getRightFollowers(self, m):
            return [("f", -3.2)]

        def getSpeed(self, vid):
            return self.speeds[vid]

        def getLength(self, vid):
            return 4.8

    found = {}
    _followers(FakeVehicle({"m": 8.7, "f": 7.7}), V, "m", 1, found, beside=True)  # right
    assert found["f"].gap == pytest.approx(-2.2)
    standing = FakeVehicle({"m": 0.0, "f": 7.7})  # a standing merger beside it: it passes
    found = {}
    _followers(standing, V, "m", 1, found, beside=True)
    assert found == {}
    # ... even where it could still drive 30 m: a standing merger may be held
    _followers(standing, V, "m", 1, found, reach=30.0, beside=True)
    assert found == {}
    # a moving controlled merger that can still drive far enough (to its lane end or its
    # leader, `reach`) that the follower stops behind where it gets to: the pair at the same
    # speed (spider, seed 3: car93 beside car66 for three edges)
    pair = FakeVehicle({"m": 7.7, "f": 7.7})
    _followers(pair, V, "m", 1, found, reach=30.0, beside=True)
    assert found["f"].vehicle == "m"
    found = {}
    _followers(pair, V, "m", 1, found, reach=10.0, beside=True)
    assert found == {}
