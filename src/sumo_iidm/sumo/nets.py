"""The SUMO networks: a single-lane ring and a single-lane straight road, built with netconvert.

Positions in this package are unwrapped front-bumper positions in metres. `Road` maps them to
SUMO's (edge, lane position) and back.

Ring. At least 100 edges (a vehicle with a junction ahead scans the next lane, so few long
edges are slow) and `--no-internal-links` (internal lanes would add length). Every edge has an
explicit `length`, so the circumference is exact and independent of the drawn geometry.

Straight road. Three edges: upstream, the 300 m rubbernecking edge, downstream. SUMO arrives a
vehicle once its lane position exceeds `arrivalPos - POSITION_EPS` (0.1 m, MSVehicle::hasArrived),
and arrivalPos can not exceed the last lane's length. Were the last edge to end exactly at the
road end, SUMO would remove vehicles 0.1 m early. So the last edge runs `RUNOFF` metres beyond
the road end, and the controller removes each vehicle itself in the step the shared stepper
drops it (x > road end); SUMO's own models get an arrivalPos 0.1 m beyond the road end, which
makes SUMO's criterion `x > road end` too.

The bundled nets (5 km ring, 700 km road) live in `sumo_nets/`; other sizes are built on demand
into a cache directory.
"""

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import io
from ..errors import InputError
from ..record.detectors import detector_id
from . import tools

RING_EDGES = 100
RUNOFF = 10.0  # m of lane beyond the road end (see the module docstring)
POSITION_EPS = 0.1  # SUMO's POSITION_EPS
BUNDLED_RING = 5000.0
BUNDLED_ROAD = 700000.0
BUNDLED_BOTTLENECK = 630000.0
BOTTLENECK_LENGTH = 300.0
EDGE_SPEED = 100.0  # m/s; never binds: the vehicle's maxSpeed carries v_max
# Plain netconvert, no defaults that would reshape the road.
_NETCONVERT_OPTIONS = (
    "--no-internal-links",
    "true",
    "--no-turnarounds",
    "true",
    "--offset.disable-normalization",
    "true",
    "--geometry.remove",
    "false",
)


@dataclass(frozen=True)
class Road:
    """A built network and where its edges lie along the road."""

    net: Path
    edges: tuple[str, ...]
    offsets: np.ndarray  # unwrapped start of each edge, m
    lengths: np.ndarray  # m
    ring_length: float = 0.0  # > 0 on a ring
    road_end: float = math.inf  # straight road: where vehicles leave

    @property
    def is_ring(self) -> bool:
        return self.ring_length > 0.0

    def locate(self, x) -> tuple[np.ndarray, np.ndarray]:
        """(edge index, lane position) of unwrapped positions x (wrapped onto the ring)."""
        x = np.asarray(x, dtype=np.float64)
        if self.is_ring:
            x = np.mod(x, self.ring_length)
        k = np.clip(np.searchsorted(self.offsets, x, side="right") - 1, 0, len(self.edges) - 1)
        return k, x - self.offsets[k]

    def lane_of(self, x: float) -> tuple[str, float]:
        k, pos = self.locate(x)
        return f"{self.edges[int(k)]}_0", float(pos)

    def position(self, edge: str, lane_pos: float) -> float:
        """Unwrapped position on the first lap (ring) of a lane position."""
        return float(self.offsets[self.edges.index(edge)]) + lane_pos


# ---- sources -----------------------------------------------------------------------------


def _cm(value: float, what: str) -> int:
    """Lengths are written with netconvert's 2 decimals; refuse what would be rounded."""
    cm = round(value * 100.0)
    if cm <= 0 or abs(cm - value * 100.0) > 1e-6:
        raise InputError(f"{what} must be a positive multiple of 0.01 m (got {value})")
    return cm


def ring_sources(circumference: float, n_edges: int = RING_EDGES) -> tuple[str, str]:
    """Node and edge XML of a ring of n_edges edges whose lengths add up to circumference."""
    total = _cm(circumference, "ring circumference")
    if n_edges < RING_EDGES:
        raise InputError(f"a ring needs at least {RING_EDGES} edges (got {n_edges})")
    # Lengths in whole centimetres: the first `extra` edges are 1 cm longer.
    base, extra = divmod(total, n_edges)
    if base < 100:
        raise InputError(f"ring circumference {circumference} m is too short for {n_edges} edges")
    radius = circumference / (2.0 * math.pi)
    nodes = ET.Element("nodes")
    edges = ET.Element("edges")
    for k in range(n_edges):
        phi = 2.0 * math.pi * k / n_edges
        ET.SubElement(
            nodes,
            "node",
            id=f"n{k}",
            x=f"{radius * math.cos(phi):.2f}",
            y=f"{radius * math.sin(phi):.2f}",
            type="priority",
        )
        ET.SubElement(
            edges,
            "edge",
            id=f"r{k}",
            attrib={"from": f"n{k}", "to": f"n{(k + 1) % n_edges}"},
            numLanes="1",
            speed=f"{EDGE_SPEED:.2f}",
            length=f"{(base + (k < extra)) / 100.0:.2f}",
        )
    return io.xml_text(nodes), io.xml_text(edges)


def road_edges(length: float, bottleneck: float | None) -> list[tuple[str, float, float]]:
    """(id, start, end) of the straight road's edges; the last one includes the run-off."""
    _cm(length, "road length")
    if bottleneck is None:
        return [("road", 0.0, length + RUNOFF)]
    _cm(bottleneck, "rubbernecking edge start")
    end = bottleneck + BOTTLENECK_LENGTH
    if not (0.0 < bottleneck and end < length):
        raise InputError(
            f"the rubbernecking edge [{bottleneck}, {end}] m must lie inside the road [0, {length}]"
        )
    return [
        ("upstream", 0.0, bottleneck),
        ("rubberneck", bottleneck, end),
        ("downstream", end, length + RUNOFF),
    ]


def road_sources(length: float, bottleneck: float | None) -> tuple[str, str]:
    """Node and edge XML of a straight road along the x axis."""
    spans = road_edges(length, bottleneck)
    points = [spans[0][1]] + [end for _, _, end in spans]
    nodes = ET.Element("nodes")
    edges = ET.Element("edges")
    for k, p in enumerate(points):
        ET.SubElement(nodes, "node", id=f"p{k}", x=f"{p:.2f}", y="0.00", type="priority")
    for k, (eid, start, end) in enumerate(spans):
        ET.SubElement(
            edges,
            "edge",
            id=eid,
            attrib={"from": f"p{k}", "to": f"p{k + 1}"},
            numLanes="1",
            speed=f"{EDGE_SPEED:.2f}",
            length=f"{end - start:.2f}",
        )
    return io.xml_text(nodes), io.xml_text(edges)


# ---- building ----------------------------------------------------------------------------


def netconvert_binary() -> str:
    return tools.binary("netconvert")


def build(stem: Path, nodes: str, edges: str) -> Path:
    """Write stem.nod.xml / stem.edg.xml and build stem.net.xml; each file appears atomically."""
    stem = Path(stem)
    nod, edg, net = (stem.with_name(stem.name + s) for s in (".nod.xml", ".edg.xml", ".net.xml"))
    net.parent.mkdir(parents=True, exist_ok=True)
    io.atomic_write(nod, nodes)
    io.atomic_write(edg, edges)
    with io.atomic_path(net) as tmp:
        args = [
            netconvert_binary(),
            "--node-files",
            str(nod),
            "--edge-files",
            str(edg),
            "--output-file",
            str(tmp),
            *_NETCONVERT_OPTIONS,
            "--no-warnings",
            "true",
        ]
        tools.run(args, f"netconvert failed for {stem.name}", user_input=False)
    return net


def cache_dir() -> Path:
    """The package cache's nets/ (see sumo_iidm.cache)."""
    from .. import cache

    return cache.root() / "nets"


def bundled_dir() -> Path:
    """The committed nets: the installed package data, or sumo_nets/ in a source checkout."""
    from ..bundled import path

    return path("nets")


def _label(value: float, what: str) -> str:
    return f"{_cm(value, what) / 100.0:.2f}".rstrip("0").rstrip(".") + "m"


def ring_stem(circumference: float) -> str:
    return "ring_" + _label(circumference, "ring circumference")


def road_stem(length: float, bottleneck: float | None) -> str:
    tail = "" if bottleneck is None else "_rb" + _label(bottleneck, "rubbernecking edge start")
    return "road_" + _label(length, "road length") + tail


def _net_path(stem: str, sources, cache: Path | None) -> Path:
    bundled = bundled_dir() / f"{stem}.net.xml"
    if bundled.exists():
        return bundled
    target = Path(cache or cache_dir()) / stem
    net = target.with_name(stem + ".net.xml")
    if not net.exists():
        build(target, *sources())
    return net


def ring(circumference: float, cache: Path | None = None) -> Road:
    """The ring road of the given circumference (bundled or built into the cache)."""
    net = _net_path(ring_stem(circumference), lambda: ring_sources(circumference), cache)
    # ring_sources puts position 0 at the start of edge r0
    return _road_from_net(net, ring_length=circumference, first_edge="r0")


def straight(length: float, bottleneck: float | None = None, cache: Path | None = None) -> Road:
    """A straight road of the given length, with a rubbernecking edge from `bottleneck` on."""
    net = _net_path(road_stem(length, bottleneck), lambda: road_sources(length, bottleneck), cache)
    return _road_from_net(net, road_end=length)


def read_net(net: Path):
    """The network as sumolib reads it; InputError if it is missing or not valid XML."""
    import xml.sax

    import sumolib

    if not Path(net).is_file():
        raise InputError(f"SUMO network {net} is missing")
    try:
        return sumolib.net.readNet(str(net))
    except (OSError, xml.sax.SAXException, KeyError, ValueError) as err:
        raise InputError(f"SUMO network {net} is not valid XML or not a network: {err}") from None


def _road_from_net(
    net: Path, ring_length: float = 0.0, road_end: float = math.inf, first_edge: str | None = None
) -> Road:
    """The single-lane road of a built net, read with sumolib: SUMO's lane lengths are the
    truth, and the order of the edges is their connectivity, from `first_edge` (on a ring,
    where position 0 lies) or from the one edge nothing leads into (a straight road)."""
    edges = read_net(net).getEdges()
    if not edges:
        raise InputError(f"SUMO network {net} has no edges")
    for e in edges:
        if len(e.getLanes()) != 1:
            raise InputError(f"SUMO network {net}: edge {e.getID()} has not exactly one lane")
    if first_edge is None:
        starts = [e for e in edges if not e.getIncoming()]
        if len(starts) != 1:
            raise InputError(f"SUMO network {net} is not a single road ({len(starts)} starts)")
        first = starts[0]
    else:
        first = next((e for e in edges if e.getID() == first_edge), None)
        if first is None:
            raise InputError(f"SUMO network {net} has no edge {first_edge}")
    chain = [first]
    while len(chain) <= len(edges):
        nxt = list(chain[-1].getOutgoing())
        if len(nxt) > 1:
            raise InputError(f"SUMO network {net}: edge {chain[-1].getID()} branches")
        if not nxt or nxt[0] is first:
            break
        chain.append(nxt[0])
    closed = bool(list(chain[-1].getOutgoing()))
    if len(chain) != len(edges) or closed != (ring_length > 0):
        shape = "a ring" if ring_length > 0 else "a straight road"
        raise InputError(f"SUMO network {net} is not {shape} through all its edges")
    ids = tuple(e.getID() for e in chain)
    lengths = np.array([e.getLanes()[0].getLength() for e in chain])
    offsets = np.concatenate([[0.0], np.cumsum(lengths)[:-1]])
    if ring_length > 0 and abs(lengths.sum() - ring_length) > 1e-6:
        raise InputError(f"SUMO network {net} is {lengths.sum()} m long, expected {ring_length} m")
    return Road(net, ids, offsets, lengths, ring_length, road_end)


# ---- detectors ---------------------------------------------------------------------------


def ring_detectors(circumference: float, spacing: float = 1000.0) -> np.ndarray:
    """One E1 every `spacing` metres around the ring."""
    return np.arange(0.0, circumference - 1e-9, spacing)


def road_detectors(start: float = 626000.0, end: float = 632000.0, spacing: float = 500.0):
    """E1s every `spacing` metres over [start, end] (the paper's window by default)."""
    return np.arange(start, end + 1e-9, spacing)


def detectors_xml(road: Road, positions, output: Path, period: float = 60.0) -> str:
    """An additional file of E1 induction loops at unwrapped `positions`, all writing `output`."""
    root = ET.Element("additional")
    for x in np.asarray(positions, dtype=np.float64):
        if not road.is_ring and not 0.0 <= x <= road.road_end:
            raise InputError(f"detector at {x} m lies outside the road [0, {road.road_end}] m")
        lane, pos = road.lane_of(x)
        ET.SubElement(
            root,
            "inductionLoop",
            id=detector_id(float(x)),
            lane=lane,
            pos=repr(pos),
            period=repr(float(period)),
            file=str(output),
            friendlyPos="true",
        )
    return io.xml_text(root)


def write_detectors(path: Path, road: Road, positions, output: Path, period: float = 60.0):
    io.atomic_write(Path(path), detectors_xml(road, positions, Path(output), period))
    return Path(path)
