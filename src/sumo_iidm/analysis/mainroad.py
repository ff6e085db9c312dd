"""The main road of a SUMO network with an on-ramp: its lanes along a route, where the ramp
joins, its loops as cross-sections, and the scatter of its congested loop data.

Main-road lanes. Along the route's edges, the main road is every lane of the first edge,
then every lane that a main-road lane connects to. An acceleration lane, fed only by the
ramp, is therefore not part of it: its vehicles drive at the ramp's speed whatever the
traffic on the main road, and would mark every cell beside it as congested. A ramp vehicle
joins the main road's field when it changes onto a through lane. Each lane's start along
the road (`offset_m`) is its predecessor's start plus that lane's length and the length of
the junction's internal lane between them, so positions are distances along the route (the
internal lanes themselves, a few metres, are not sampled).

The bottleneck is the merge: the start of the first edge of the route with a lane that is
not a main-road lane (the acceleration lane begins there), as the rubbernecking bottleneck
is the start of its zone.
"""

import itertools
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import InputError
from .scatter import ScatterThresholds, congested_scatter, loop_position_m


@dataclass(frozen=True)
class MainRoad:
    edges: tuple  # the route's edge ids, upstream first
    offset_m: dict  # main-road lane id -> where it starts along the road (m)
    merge_m: float  # where the ramp joins (m): the bottleneck
    length_m: float  # to the end of the last edge's longest main lane

    def position(self, lane: str, pos: float) -> float:
        return self.offset_m[lane] + pos


def main_road(net_path: Path, route: list[str]) -> MainRoad:
    """The main road along `route` (edge ids) of the SUMO network at `net_path`."""
    import sumolib

    try:
        net = sumolib.net.readNet(str(net_path), withInternal=True)
        edges = [net.getEdge(e) for e in route]
    except (OSError, KeyError, ValueError) as err:
        raise InputError(f"cannot read route {route} in SUMO network {net_path}: {err}") from None
    offset = {lane.getID(): 0.0 for lane in edges[0].getLanes()}
    merge = None
    for here, there in itertools.pairwise(edges):
        for lane in here.getLanes():
            if lane.getID() not in offset:
                continue
            for c in lane.getOutgoing():
                to = c.getToLane()
                if to.getEdge() is not there:
                    continue
                via = c.getViaLaneID()
                step = lane.getLength() + (net.getLane(via).getLength() if via else 0.0)
                offset.setdefault(to.getID(), offset[lane.getID()] + step)
        starts = [offset[lane.getID()] for lane in there.getLanes() if lane.getID() in offset]
        if not starts:
            raise InputError(f"route {route}: no main-road lane continues onto {there.getID()}")
        if merge is None and len(starts) < len(there.getLanes()):
            merge = min(starts)
    if merge is None:
        raise InputError(f"route {route} has no lane that joins the main road (no merge)")
    length = max(offset[lane.getID()] + lane.getLength() for lane in edges[-1].getLanes())
    return MainRoad(tuple(route), offset, float(merge), float(length))


def cross_sections(iv: pd.DataFrame) -> pd.DataFrame:
    """E1 intervals of the lanes of one cross-section as one loop per interval.

    Loop ids are `loop_<x>_<lane>` (x along the road, m); the result's are `loop_<x>`, with
    the counts, flows and occupancies summed (so that flow / speed and occupancy both give
    the section's density), and the harmonic and arithmetic mean speeds of all the
    section's vehicles, so that `fundamental.loop_points` reads them as one loop.
    """
    iv = iv.assign(section=iv["id"].str.rsplit("_", n=1).str[0])
    n = iv["nVehContrib"].to_numpy(float)
    has = n > 0
    vh = iv["harmonicMeanSpeed"].to_numpy(float)
    iv = iv.assign(
        _inv=np.where(has, n / np.where(has, vh, 1.0), 0.0),
        _sum=np.where(has, n * iv["speed"].to_numpy(float), 0.0),
    )
    g = iv.groupby(["begin", "end", "section"], sort=True)
    out = g.agg(
        nVehContrib=("nVehContrib", "sum"),
        flow=("flow", "sum"),
        occupancy=("occupancy", "sum"),
        _inv=("_inv", "sum"),
        _sum=("_sum", "sum"),
    ).reset_index()
    n = out["nVehContrib"].to_numpy(float)
    has = n > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        out["harmonicMeanSpeed"] = np.where(has, n / out["_inv"].to_numpy(), -1.0)
        out["speed"] = np.where(has, out["_sum"].to_numpy() / n, -1.0)
    return out.drop(columns=["_inv", "_sum"]).rename(columns={"section": "id"})


def upstream_scatter(
    jam: np.ndarray,
    f,
    loops: pd.DataFrame,
    merge_m: float,
    v_free_kmh: float,
    th: ScatterThresholds | None = None,
    L_veh: float = 5.0,
) -> dict:
    """`scatter.scatter` of the congested loop data upstream of the merge: intervals with a
    harmonic mean speed below the run's free-flow threshold and no wide moving jam cell
    (mask `jam` on the run's field `f`) within `th.jam_margin_m` of the loop meanwhile."""
    x = np.array([loop_position_m(i) for i in loops["id"]])
    return congested_scatter(loops[x < merge_m], jam, f, False, v_free_kmh, th, L_veh)
