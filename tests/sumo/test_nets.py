"""The networks: committed files equal a fresh build, lengths are exact, positions map back."""

import xml.etree.ElementTree as ET

import numpy as np
import pytest

from sumo_iidm import io
from sumo_iidm.errors import InputError
from sumo_iidm.sumo import nets


def _content(path):
    """Every element with its attributes, in document order; comments (netconvert's header with
    its date, version and paths) are not elements and drop out."""
    root = ET.parse(path).getroot()
    return [(e.tag, sorted(e.attrib.items())) for e in root.iter()]


@pytest.mark.parametrize(
    "stem, sources",
    [
        (nets.ring_stem(nets.BUNDLED_RING), lambda: nets.ring_sources(nets.BUNDLED_RING)),
        (
            nets.road_stem(nets.BUNDLED_ROAD, nets.BUNDLED_BOTTLENECK),
            lambda: nets.road_sources(nets.BUNDLED_ROAD, nets.BUNDLED_BOTTLENECK),
        ),
    ],
)
def test_committed_nets_equal_a_fresh_build(tmp_path, stem, sources):
    committed = nets.bundled_dir()
    fresh = nets.build(tmp_path / stem, *sources())
    assert _content(fresh) == _content(committed / f"{stem}.net.xml")
    for suffix in (".nod.xml", ".edg.xml"):
        assert (tmp_path / (stem + suffix)).read_text() == (committed / (stem + suffix)).read_text()


def test_bundled_ring_is_exactly_5000_m_of_100_edges_without_internal_lanes():
    road = nets.ring(5000.0)
    assert len(road.edges) >= 100
    assert road.lengths.sum() == 5000.0
    text = road.net.read_text()
    assert 'function="internal"' not in text


def test_bundled_road_has_the_rubbernecking_edge_at_630_km():
    road = nets.straight(700000.0, 630000.0)
    assert road.edges == ("upstream", "rubberneck", "downstream")
    np.testing.assert_array_equal(road.offsets, [0.0, 630000.0, 630300.0])
    # The last lane runs RUNOFF past the road end (see nets' docstring).
    assert road.offsets[-1] + road.lengths[-1] == 700000.0 + nets.RUNOFF
    assert road.road_end == 700000.0


def test_on_demand_ring_is_built_into_the_cache_with_exact_circumference(tmp_path):
    road = nets.ring(10000.37, cache=tmp_path)
    assert road.net.parent == tmp_path
    assert len(road.edges) == 100
    assert abs(road.lengths.sum() - 10000.37) < 1e-9
    # Built once: a second call reuses the file.
    mtime = road.net.stat().st_mtime_ns
    assert nets.ring(10000.37, cache=tmp_path).net.stat().st_mtime_ns == mtime


def test_positions_map_to_lanes_and_back(tmp_path):
    road = nets.straight(20000.0, 18000.0, cache=tmp_path)
    assert road.lane_of(17999.5) == ("upstream_0", 17999.5)
    assert road.lane_of(18000.0) == ("rubberneck_0", 0.0)
    assert road.lane_of(18300.25) == ("downstream_0", 0.25)
    ring = nets.ring(5000.0)
    edge, pos = ring.lane_of(5000.0 * 3 + 125.0)  # unwrapped, third lap
    assert (edge, pos) == ("r2_0", 25.0)
    assert ring.position("r2", 25.0) == 125.0


def test_detector_file_places_loops_at_the_given_positions(tmp_path):
    road = nets.ring(5000.0)
    path = nets.write_detectors(tmp_path / "d.add.xml", road, nets.ring_detectors(5000.0), "o.xml")
    loops = ET.parse(path).getroot().findall("inductionLoop")
    got = [road.position(e.get("lane")[:-2], float(e.get("pos"))) for e in loops]
    assert got == [0.0, 1000.0, 2000.0, 3000.0, 4000.0]
    assert {e.get("period") for e in loops} == {"60.0"}
    assert len(nets.road_detectors()) == 13  # 626, 626.5, ..., 632 km


def test_lengths_netconvert_would_round_are_refused():
    with pytest.raises(InputError, match="0.01 m"):
        nets.ring_sources(5000.004)
    with pytest.raises(InputError, match="rubbernecking"):
        nets.road_edges(1000.0, 900.0)


def _built(tmp_path, name, edges):
    """A net of one-lane edges (id, from, to, length) along the x axis, built by netconvert."""
    nodes = sorted({n for _, a, b, _ in edges for n in (a, b)})
    nod = ET.Element("nodes")
    for k, n in enumerate(nodes):
        ET.SubElement(nod, "node", id=n, x=f"{100.0 * k:.2f}", y="0.00", type="priority")
    edg = ET.Element("edges")
    for eid, a, b, length in edges:
        attrib = {"from": a, "to": b, "numLanes": "1", "length": f"{length:.2f}"}
        ET.SubElement(edg, "edge", id=eid, attrib=attrib)
    return nets.build(tmp_path / name, io.xml_text(nod), io.xml_text(edg))


def test_road_order_is_read_from_connectivity_not_from_edge_names(tmp_path):
    # Names sorted the other way round from the road: only the connections tell the order.
    net = _built(
        tmp_path, "zig", [("zz", "a", "b", 120.0), ("mm", "b", "c", 30.0), ("aa", "c", "d", 50.0)]
    )
    road = nets._road_from_net(net, road_end=190.0)
    assert road.edges == ("zz", "mm", "aa")
    assert list(road.offsets) == [0.0, 120.0, 150.0] and list(road.lengths) == [120.0, 30.0, 50.0]
    assert road.lane_of(140.0) == ("mm_0", pytest.approx(20.0))


def test_a_branching_net_is_not_a_road(tmp_path):
    net = _built(
        tmp_path, "fork", [("in", "a", "b", 100.0), ("l", "b", "c", 50.0), ("r", "b", "d", 50.0)]
    )
    with pytest.raises(InputError, match="branches"):
        nets._road_from_net(net, road_end=150.0)
