"""Small city scenarios built with SUMO's own tools, to test and benchmark the plugin on.

Each builder writes one scenario into its own directory and returns a `CityScenario` whose
`config` is a .sumocfg laid out as real scenarios are:
- private cars come from a `vTypeDistribution` "private" of member vTypes that differ in
  length, accel, decel and speedFactor, with SUMO's defaults otherwise (Krauss, minGap 2.5 m,
  speedDev 0.1); buses (vType "bus", SUMO's bus defaults) where the scenario has them;
- E1 detectors (`inductionLoop`, 60 s periods) in an additional file, writing `e1.xml`;
- the config names no step length (SUMO's 1 s default) and no update rule (Euler), as the
  published city scenarios do: the plugin's command sets 0.1 s and the ballistic update.

The scenarios (`SCENARIOS`):
- `grid_priority`, `grid_rbl`: a 4 x 4 `netgenerate --grid` of one-lane streets with
  priority or right-before-left junctions, trips from SUMO's randomTrips.py;
- `roundabout`: four one-lane arms around a one-lane ring of radius 25 m (netconvert's
  `<roundabout>`: the ring has priority), written flows;
- `zipper`: a two-lane road that narrows to one lane at a `zipper` node, written flows;
- `arterial`: a two-lane arterial with two signalised crossings, left and right turns, a bus
  stop and a 30 km/h zone at its east end, written flows and a bus line;
- `city`: a random network (`netgenerate --rand`) with guessed lights, priority junctions
  and one- and two-lane streets, trips and bus trips from randomTrips.py;
- `crossings`: the 4 x 4 grid with a light at every junction, sidewalks and a zebra
  crossing on every arm (netgenerate's `--sidewalks.guess`, `--crossings.guess`), cars and
  pedestrians (walks of up to 500 m) from randomTrips.py.

Sizes: "test" (140-340 vehicles departing over the 400 s a config runs: a few to tens of
seconds per run at 0.1 s; departures go on to the end, so that arrivals measure throughput)
and "city" (`city` only: 300 nodes, 48 of them lights, 3,000 private cars and 60 buses in an
hour, for tools/bench_city.py).

Deterministic given the seed (netgenerate --seed, randomTrips.py --seed): the same seed gives
the same bytes, since the tools' header comments (dates, paths) are dropped and the route
files are rewritten by this module. The tools run as argument lists, never through a shell.
"""

import json
import math
import re
import sys
import xml.etree.ElementTree as ET
from collections import Counter
from dataclasses import dataclass, replace
from pathlib import Path

from .. import io
from ..errors import InputError
from . import tools
from .nets import netconvert_binary

SCENARIOS = ("grid_priority", "grid_rbl", "roundabout", "zipper", "arterial", "city",
             "crossings")
SIZES = ("test", "city")
PRIVATE = "private"  # the vTypeDistribution of the private cars
BUS = "bus"
E1_PERIOD_S = 60.0
# s: the test scenarios' end; vehicles depart until then, so that arrivals measure throughput
END_S = 400.0
URBAN = 13.89  # m/s, 50 km/h
ZONE_30 = 8.33  # m/s, 30 km/h
# The private cars: (id, length m, accel m/s^2, decel m/s^2, speedFactor, probability).
PRIVATE_MEMBERS = (
    ("private_compact", 4.2, 2.9, 4.5, 1.05, 0.5),
    ("private_sedan", 4.8, 2.6, 4.5, 1.0, 0.35),
    ("private_van", 6.0, 1.8, 4.0, 0.95, 0.15),
)
RECORD = "scenario.json"  # written last by a complete build
_HEADER = re.compile(r"<!-- generated on .*?-->\s*", re.DOTALL)


@dataclass(frozen=True)
class CityScenario:
    """One built scenario; paths are absolute."""

    name: str
    size: str
    seed: int
    directory: Path
    config: Path  # the .sumocfg
    net: Path
    routes: tuple[Path, ...]
    types: Path  # additional file: the vTypeDistribution "private" and the vType "bus"
    detectors: Path  # additional file: the E1 loops
    detector_ids: tuple[str, ...]
    end_s: float  # the config's end time
    vehicles: int  # vehicles (and flows' vehicles) in the route files
    buses: int
    persons: int = 0


@dataclass(frozen=True)
class _Demand:
    """What the route step produced."""

    routes: tuple[Path, ...]
    vehicles: int
    buses: int
    edge_use: Counter  # edge -> vehicles whose route passes it
    persons: int = 0


# ---- small helpers ---------------------------------------------------------------------------


def _write(path: Path, root: ET.Element) -> Path:
    io.atomic_write(path, io.xml_text(root, declaration=True))
    return path


def _strip_header(path: Path) -> None:
    """Drop the tool's header comment (its date and paths would change the bytes)."""
    text = path.read_text()
    io.atomic_write(path, _HEADER.sub("", text, count=1))


def _run_tool(args: list[str], what: str) -> None:
    tools.run([str(a) for a in args], f"{what} failed", user_input=False)


def _netconvert(directory: Path, nodes: ET.Element, edges: ET.Element,
                connections: ET.Element | None = None, extra=()) -> Path:  # fmt: skip
    nod = _write(directory / "net.nod.xml", nodes)
    edg = _write(directory / "net.edg.xml", edges)
    args = [netconvert_binary(), "--node-files", nod, "--edge-files", edg]
    if connections is not None:
        args += ["--connection-files", _write(directory / "net.con.xml", connections)]
    net = directory / "net.net.xml"
    with io.atomic_path(net) as tmp:
        _run_tool([*args, *extra, "--no-turnarounds", "true", "--no-warnings", "true",
                   "--output-file", tmp], "netconvert")  # fmt: skip
    _strip_header(net)
    return net


def _netgenerate(directory: Path, args: list[str]) -> Path:
    net = directory / "net.net.xml"
    with io.atomic_path(net) as tmp:
        _run_tool([tools.binary("netgenerate"), *args, "--no-turnarounds", "true",
                   "--no-warnings", "true", "--output-file", tmp], "netgenerate")  # fmt: skip
    _strip_header(net)
    return net


def _node(parent, nid: str, x: float, y: float, kind: str = "priority") -> None:
    ET.SubElement(parent, "node", id=nid, x=f"{x:.2f}", y=f"{y:.2f}", type=kind)


def _edge(parent, eid: str, a: str, b: str, lanes: int, speed: float, **extra) -> None:
    attrib = {"id": eid, "from": a, "to": b, "numLanes": str(lanes), "speed": f"{speed:.2f}"}
    attrib.update(extra)
    ET.SubElement(parent, "edge", attrib=attrib)


def _two_way(parent, a: str, b: str, lanes: int, speed: float) -> None:
    _edge(parent, f"{a}{b}", a, b, lanes, speed)
    _edge(parent, f"{b}{a}", b, a, lanes, speed)


def types_file(path: Path) -> Path:
    """The vTypeDistribution "private" and the vType "bus" (SUMO's bus defaults)."""
    root = ET.Element("additional")
    dist = ET.SubElement(root, "vTypeDistribution", id=PRIVATE)
    for vid, length, accel, decel, speed_factor, p in PRIVATE_MEMBERS:
        ET.SubElement(dist, "vType", id=vid, length=repr(length), accel=repr(accel),
                      decel=repr(decel), speedFactor=repr(speed_factor),
                      probability=repr(p))  # fmt: skip
    ET.SubElement(root, "vType", id=BUS, vClass="bus")
    return _write(path, root)


def _detectors(path: Path, net: Path, edges: list[str]) -> tuple[Path, tuple[str, ...]]:
    """E1 loops on every car lane of `edges` (not the sidewalks), halfway along, 60 s
    periods, into e1.xml."""
    import sumolib

    network = sumolib.net.readNet(str(net))
    root = ET.Element("additional")
    ids = []
    for eid in edges:
        for lane in network.getEdge(eid).getLanes():
            if not lane.allows("passenger"):
                continue
            did = f"e1_{lane.getID()}"
            ET.SubElement(root, "inductionLoop", id=did, lane=lane.getID(),
                          pos=f"{lane.getLength() / 2:.2f}", period=repr(E1_PERIOD_S),
                          file="e1.xml")  # fmt: skip
            ids.append(did)
    return _write(path, root), tuple(ids)


def _config(path: Path, net: Path, routes, additional, end_s: float) -> Path:
    """A .sumocfg as real scenarios write it: no step length, no update rule."""
    root = ET.Element("configuration")
    inp = ET.SubElement(root, "input")
    ET.SubElement(inp, "net-file", value=net.name)
    ET.SubElement(inp, "route-files", value=",".join(p.name for p in routes))
    ET.SubElement(inp, "additional-files", value=",".join(p.name for p in additional))
    time = ET.SubElement(root, "time")
    ET.SubElement(time, "begin", value="0")
    ET.SubElement(time, "end", value=repr(float(end_s)))
    report = ET.SubElement(root, "report")
    ET.SubElement(report, "no-step-log", value="true")
    return _write(path, root)


def _finish(name, size, seed, directory, net, demand: _Demand, detector_edges, end_s,
            additional=()) -> CityScenario:  # fmt: skip
    types = types_file(directory / "types.add.xml")
    dets, ids = _detectors(directory / "detectors.add.xml", net, detector_edges)
    cfg = _config(directory / f"{name}.sumocfg", net, demand.routes,
                  (*additional, types, dets), end_s)  # fmt: skip
    scenario = CityScenario(name, size, seed, directory, cfg, net, demand.routes, types, dets,
                            ids, float(end_s), demand.vehicles, demand.buses,
                            demand.persons)  # fmt: skip
    # The record last: its presence marks a complete build.
    io.atomic_write(directory / RECORD, json.dumps(_record(scenario), indent=1) + "\n")
    return scenario


def _record(s: CityScenario) -> dict:
    d = {k: getattr(s, k) for k in CityScenario.__dataclass_fields__}
    for k, v in d.items():
        if isinstance(v, Path):
            d[k] = v.name
        elif isinstance(v, tuple) and v and isinstance(v[0], Path):
            d[k] = [p.name for p in v]
    return d


def _load(directory: Path) -> CityScenario | None:
    try:
        d = json.loads((directory / RECORD).read_text())
    except (OSError, ValueError):
        return None
    paths = {"config", "net", "types", "detectors"}
    d.update({k: directory / d[k] for k in paths})
    d["routes"] = tuple(directory / p for p in d["routes"])
    d["detector_ids"] = tuple(d["detector_ids"])
    return CityScenario(**{**d, "directory": directory})


# ---- demand ------------------------------------------------------------------------------------


def _random_trips(directory: Path, net: Path, stem: str, seed: int, end_s: float,
                  period: float, extra=()) -> ET.Element:  # fmt: skip
    """Routed trips from SUMO's randomTrips.py (run with this interpreter, argument list)."""
    import sumo

    script = Path(sumo.SUMO_HOME) / "tools" / "randomTrips.py"
    trips, routes = directory / f"{stem}.trips.xml", directory / f"{stem}.raw.rou.xml"
    _run_tool([sys.executable, script, "--net-file", net, "--output-trip-file", trips,
               "--route-file", routes, "--seed", str(seed), "--begin", "0",
               "--end", repr(float(end_s)), "--period", repr(float(period)), "--validate",
               "--remove-loops", "--prefix", stem, *extra], "randomTrips.py")  # fmt: skip
    root = ET.parse(routes).getroot()
    for p in directory.glob(f"{stem}.*"):  # the trips and duarouter's alternatives
        p.unlink()
    return root


def _typed_routes(path: Path, root: ET.Element, vtype: str) -> tuple[Path, int, Counter]:
    """duarouter's routes with every vehicle of `vtype`, rewritten without the header."""
    out = ET.Element("routes")
    use: Counter = Counter()
    n = 0
    for veh in root.iter("vehicle"):
        route = veh.find("route")
        if route is None:
            continue
        v = ET.SubElement(out, "vehicle", id=veh.get("id"), type=vtype, depart=veh.get("depart"),
                          departLane="best", departSpeed="max")  # fmt: skip
        ET.SubElement(v, "route", edges=route.get("edges"))
        use.update(route.get("edges").split())
        n += 1
    return _write(path, out), n, use


def _trip_demand(directory, net, seed, end_s, period, bus_period=None, trip_args=()) -> _Demand:
    cars = _random_trips(directory, net, "car", seed, end_s, period, trip_args)
    path, n, use = _typed_routes(directory / "routes.rou.xml", cars, PRIVATE)
    routes, buses = [path], 0
    if bus_period is not None:
        raw = _random_trips(directory, net, "bus", seed + 1000, end_s, bus_period,
                            [*trip_args, "--vclass", "bus"])  # fmt: skip
        bus_path, buses, bus_use = _typed_routes(directory / "buses.rou.xml", raw, BUS)
        routes.append(bus_path)
        use.update(bus_use)
    return _Demand(tuple(routes), n, buses, use)


def _walks(directory: Path, net: Path, seed: int, end_s: float, period: float) -> tuple[Path, int]:
    """Pedestrians from randomTrips.py (walks of up to 500 m), rewritten without the header."""
    raw = _random_trips(directory, net, "ped", seed, end_s, period,
                        ["--pedestrians", "--max-distance", "500"])  # fmt: skip
    out = ET.Element("routes")
    people = list(raw.iter("person"))
    out.extend(people)
    return _write(directory / "persons.rou.xml", out), len(people)


def _flow_demand(path: Path, flows, end_s: float, bus_stops=()) -> _Demand:
    """Written flows: (id, type, from edge, to edge, veh/h, extra attributes)."""
    root = ET.Element("routes")
    n = buses = 0
    use: Counter = Counter()
    for fid, vtype, a, b, rate, extra in flows:
        attrib = {"id": fid, "type": vtype, "begin": "0", "end": repr(float(end_s)),
                  "from": a, "to": b, "vehsPerHour": repr(float(rate)),
                  "departLane": "best", "departSpeed": "max", **extra}  # fmt: skip
        f = ET.SubElement(root, "flow", attrib=attrib)
        for stop in bus_stops if vtype == BUS else ():
            ET.SubElement(f, "stop", busStop=stop, duration="20")
        k = round(rate * end_s / 3600.0)
        n += k if vtype != BUS else 0
        buses += k if vtype == BUS else 0
        use.update({a: k, b: k})
    return _Demand((_write(path, root),), n, buses, use)


def _busiest(use: Counter, count: int) -> list[str]:
    """The `count` edges most routes pass (ties by id), for the detectors."""
    ranked = sorted(use.items(), key=lambda kv: (-kv[1], kv[0]))
    return [e for e, _ in ranked[:count] if not e.startswith(":")]


# ---- the scenarios -------------------------------------------------------------------------------


def grid(directory: Path, seed: int, junction: str, size: str = "test") -> CityScenario:
    """A 4 x 4 grid of one-lane streets (150 m blocks, 100 m arms) with `junction` nodes."""
    name = "grid_priority" if junction == "priority" else "grid_rbl"
    net = _netgenerate(directory, ["--grid", "--grid.number", "4", "--grid.length", "150",
                                   "--grid.attach-length", "100",
                                   "--default-junction-type", junction,
                                   "--default.lanenumber", "1",
                                   "--default.speed", repr(URBAN)])  # fmt: skip
    demand = _trip_demand(directory, net, seed, END_S, 2.0,
                          trip_args=["--fringe-factor", "5", "--min-distance", "300"])
    return _finish(name, size, seed, directory, net, demand, _busiest(demand.edge_use, 3), END_S)


def roundabout(directory: Path, seed: int, size: str = "test") -> CityScenario:
    """Four 250 m one-lane arms around a one-lane ring of radius 25 m."""
    radius, arm = 25.0, 250.0
    nodes, edges = ET.Element("nodes"), ET.Element("edges")
    names = ("e", "n", "w", "s")  # counter-clockwise from the east: right-hand traffic
    for k, c in enumerate(names):
        phi = 0.5 * math.pi * k
        _node(nodes, f"r{c}", radius * math.cos(phi), radius * math.sin(phi))
        _node(nodes, f"o{c}", (radius + arm) * math.cos(phi), (radius + arm) * math.sin(phi))
    ring = []
    for k, c in enumerate(names):
        d = names[(k + 1) % 4]
        arc = [0.5 * math.pi * (k + j / 8) for j in range(9)]
        shape = " ".join(f"{radius * math.cos(p):.2f},{radius * math.sin(p):.2f}" for p in arc)
        _edge(edges, f"ring_{c}{d}", f"r{c}", f"r{d}", 1, ZONE_30, shape=shape)
        ring.append(f"ring_{c}{d}")
        _edge(edges, f"in_{c}", f"o{c}", f"r{c}", 1, URBAN)
        _edge(edges, f"out_{c}", f"r{c}", f"o{c}", 1, URBAN)
    ET.SubElement(edges, "roundabout", nodes=" ".join(f"r{c}" for c in names),
                  edges=" ".join(ring))  # fmt: skip
    net = _netconvert(directory, nodes, edges)
    flows = []
    for k, c in enumerate(names):
        for j, rate in ((1, 200.0), (2, 250.0), (3, 150.0)):  # right, straight, left
            d = names[(k + j) % 4]
            flows.append((f"f_{c}{d}", PRIVATE, f"in_{c}", f"out_{d}", rate, {}))
    demand = _flow_demand(directory / "routes.rou.xml", flows, END_S)
    dets = [f"in_{c}" for c in names] + ring[:1]
    return _finish("roundabout", size, seed, directory, net, demand, dets, END_S)


def zipper(directory: Path, seed: int, size: str = "test") -> CityScenario:
    """A two-lane road of 400 m that narrows to one lane at a zipper node, then 500 m on."""
    nodes, edges, cons = ET.Element("nodes"), ET.Element("edges"), ET.Element("connections")
    _node(nodes, "a", 0.0, 0.0)
    _node(nodes, "z", 400.0, 0.0, "zipper")
    _node(nodes, "c", 900.0, 0.0)
    _edge(edges, "in", "a", "z", 2, URBAN)
    _edge(edges, "out", "z", "c", 1, URBAN)
    for lane in (0, 1):
        ET.SubElement(cons, "connection", attrib={"from": "in", "to": "out",
                                                  "fromLane": str(lane), "toLane": "0"})
    net = _netconvert(directory, nodes, edges, cons)
    flows = [(f"f{lane}", PRIVATE, "in", "out", 650.0, {"departLane": str(lane)})
             for lane in (0, 1)]  # fmt: skip
    demand = _flow_demand(directory / "routes.rou.xml", flows, END_S)
    return _finish("zipper", size, seed, directory, net, demand, ["in", "out"], END_S)


def arterial(directory: Path, seed: int, size: str = "test") -> CityScenario:
    """A two-lane arterial W-J1-J2-Z-E (signals at J1 and J2, 30 km/h from Z to E), one-lane
    side streets at J1 and J2, turning flows, a bus line stopping between J1 and J2."""
    nodes, edges = ET.Element("nodes"), ET.Element("edges")
    for nid, x, y, kind in (("W", 0, 0, "priority"), ("J1", 400, 0, "traffic_light"),
                            ("J2", 800, 0, "traffic_light"), ("Z", 1000, 0, "priority"),
                            ("E", 1500, 0, "priority"), ("N1", 400, 250, "priority"),
                            ("S1", 400, -250, "priority"), ("N2", 800, 250, "priority"),
                            ("S2", 800, -250, "priority")):  # fmt: skip
        _node(nodes, nid, x, y, kind)
    for a, b in (("W", "J1"), ("J1", "J2"), ("J2", "Z")):
        _two_way(edges, a, b, 2, URBAN)
    _two_way(edges, "Z", "E", 2, ZONE_30)
    for a, b in (("N1", "J1"), ("J1", "S1"), ("N2", "J2"), ("J2", "S2")):
        _two_way(edges, a, b, 1, URBAN)
    net = _netconvert(directory, nodes, edges,
                      extra=["--tls.cycle.time", "60", "--tls.default-type", "static"])
    stops = ET.Element("additional")
    ET.SubElement(stops, "busStop", id="stop_J1J2", lane="J1J2_0", startPos="150",
                  endPos="175")  # fmt: skip
    flows = [
        ("f_WE", PRIVATE, "WJ1", "ZE", 600.0, {}),  # through, into the 30 km/h zone
        ("f_EW", PRIVATE, "EZ", "J1W", 400.0, {}),  # out of the zone
        ("f_WN1", PRIVATE, "WJ1", "J1N1", 150.0, {}),  # left turn at J1
        ("f_WS2", PRIVATE, "WJ1", "J2S2", 150.0, {}),  # right turn at J2
        ("f_N1E", PRIVATE, "N1J1", "ZE", 150.0, {}),  # left turn at J1, into the zone
        ("f_S2W", PRIVATE, "S2J2", "J1W", 100.0, {}),  # left turn at J2
        ("f_S1N1", PRIVATE, "S1J1", "J1N1", 100.0, {}),  # across J1
        ("bus_WE", BUS, "WJ1", "ZE", 30.0, {}),
    ]
    demand = _flow_demand(directory / "routes.rou.xml", flows, END_S, ["stop_J1J2"])
    stops_path = _write(directory / "stops.add.xml", stops)
    return _finish("arterial", size, seed, directory, net, demand, ["WJ1", "ZE", "N1J1"],
                   END_S, additional=(stops_path,))  # fmt: skip


def city(directory: Path, seed: int, size: str = "test") -> CityScenario:
    """A random network (`netgenerate --rand`) with guessed lights and priority junctions,
    one- and two-lane streets; trips and bus trips from randomTrips.py."""
    iterations, period, end_s = {"test": (60, 1.2, END_S), "city": (300, 1.2, 3600.0)}[size]
    net = _netgenerate(directory, [
        "--rand", "--rand.iterations", str(iterations), "--seed", str(seed),
        "--rand.min-distance", "100", "--rand.max-distance", "250",
        "--default-junction-type", "priority", "--tls.guess", "true",
        # lights where the incoming lanes' speeds sum to 85 m/s or more (about 1 in 6 nodes)
        "--tls.guess.threshold", "85", "--default.lanenumber", "2", "--random-lanenumber",
        "--default.speed", repr(URBAN),
    ])  # fmt: skip
    demand = _trip_demand(directory, net, seed, end_s, period, bus_period=60.0,
                          trip_args=["--fringe-factor", "3", "--min-distance", "500"])
    return _finish("city", size, seed, directory, net, demand, _busiest(demand.edge_use, 4),
                   end_s)  # fmt: skip


def crossings(directory: Path, seed: int, size: str = "test") -> CityScenario:
    """The 4 x 4 grid of one-lane streets with a light at every junction, sidewalks, a zebra
    crossing on every arm, cars and pedestrians."""
    net = _netgenerate(directory, ["--grid", "--grid.number", "4", "--grid.length", "150",
                                   "--grid.attach-length", "100",
                                   "--default-junction-type", "traffic_light",
                                   "--sidewalks.guess", "true", "--crossings.guess", "true",
                                   "--default.lanenumber", "1",
                                   "--default.speed", repr(URBAN)])  # fmt: skip
    cars = _trip_demand(directory, net, seed, END_S, 2.0,
                        trip_args=["--fringe-factor", "5", "--min-distance", "300"])
    walks, persons = _walks(directory, net, seed + 2000, END_S, 1.0)
    demand = replace(cars, routes=(*cars.routes, walks), persons=persons)
    return _finish("crossings", size, seed, directory, net, demand,
                   _busiest(cars.edge_use, 3), END_S)  # fmt: skip


def build(name: str, root: Path, seed: int = 1, size: str = "test") -> CityScenario:
    """Scenario `name` for `seed` and `size`, built under root/<name>_<size>_seed<seed>/, or
    the one already there (a complete build leaves its .sumocfg last)."""
    if name not in SCENARIOS:
        raise InputError(f"unknown city scenario {name!r} (known: {', '.join(SCENARIOS)})")
    if size not in SIZES or (size == "city" and name != "city"):
        raise InputError(f"size {size!r}: 'test' for every scenario, 'city' for city only")
    if not (isinstance(seed, int) and seed >= 0):
        raise InputError(f"seed must be a non-negative integer (got {seed!r})")
    directory = (Path(root) / f"{name}_{size}_seed{seed}").resolve()
    directory.mkdir(parents=True, exist_ok=True)
    with io.directory_lock(directory):
        done = _load(directory)
        if done is not None:
            return done
        if name in ("grid_priority", "grid_rbl"):
            junction = "priority" if name == "grid_priority" else "right_before_left"
            return grid(directory, seed, junction, size)
        return globals()[name](directory, seed, size)
