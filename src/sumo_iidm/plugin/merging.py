"""Controlled vehicles let vehicles in that merge from an ending lane.

Why: outside junctions the plugin commands speeds in a mode without SUMO's checks, and SUMO's
cooperative slow-downs for lane changers are not applied then. Without a slow-down, a merger
at the end of an acceleration lane, standing, waits for a gap that dense traffic never leaves
(measured: the bundled on-ramp's ramp delivered 4.5 % of its 800 veh/h beside 1800 veh/h).

A merger is any vehicle (controlled or not) on a lane that ends beside a lane that goes on (an
acceleration lane, a lane drop) and signals a change towards the lanes that go on, or a
controlled vehicle within STRATEGIC_M of the end of a lane its route must leave (a turn
lane it is not on) that signals a change. Without the second, such a vehicle waited at its
lane end until SUMO teleported it (a spider network with lights and priority junctions, three
seeds: 4-5 "wrong lane" and "yield" teleports per run, SUMO's IDM 0-1). Its
follower on the adjacent lane, if controlled, and if the merger fits between it and its own
leader, drives at most the speed the model would drive behind the merger, reached braking
at most with the model's b (`yield_to`). Not harder: SUMO's lane changer judges the gap in
front of a vehicle that is braking by that braking alone (`getSecureGap`), and yields at the
vType's decel (4.5 m/s^2) let slower mergers in 7 m in front of the yielding car, which then
braked at emergencyDecel (small random city, seeds 1-5: 9 of SUMO's emergency brakings at
decel, 2 at b; IDM 5).

A follower beside the merger (its front behind the merger's front: getNeighbors' distance
<= 0, where the model has no value) brakes at b to fall back behind it, where braking at b
stops it behind where the merger gets to (the merger's own stopping distance at b, or for a
moving controlled strategic merger the nearer of its lane end and its leader, less d0);
otherwise it passes.
Only for strategic mergers not on an ending lane (the acceleration lanes' and lane drops'
mergers are let in as before), from BESIDE_M before the lane end. Why: two controlled vehicles
that each need the other's lane drove side by side, at the model's same speeds, for up to
three edges and stood side by side at the lane end until SUMO teleported one of them
("wrong lane"; spider network, seed 1: car784 and car774 at a light, seed 3: car93 and car66
at a priority junction); SUMO's own lane-change model slows one of them down, which the
plugin's FREE mode drops. Spider, seeds 1-5: "wrong lane" teleports 6 -> 0.
"""

from typing import NamedTuple

import numpy as np

from .vehicles import Vehicles

BLINKER_RIGHT, BLINKER_LEFT = 1, 2  # bits of getSignals
STRATEGIC_M = 50.0  # m before the end of a lane the route must leave
BESIDE_M = 150.0  # m before it, for a follower beside the merger (falls back at b)


class Merger(NamedTuple):
    """A vehicle that signals a change from an ending lane in front of a controlled one."""

    vehicle: str
    gap: float  # m, bumper to bumper: the follower's front to the merger's rear
    length: float  # m, the merger's


def ending_lanes(api) -> list[tuple[str, int]]:
    """The lanes that end beside a lane that goes on (acceleration lanes, lane drops), with
    the blinker bit of a change towards the lanes that go on."""
    lane = api.lane
    out = []
    by_edge: dict[str, list[str]] = {}
    for lid in lane.getIDList():
        if not lid.startswith(":"):
            by_edge.setdefault(lane.getEdgeID(lid), []).append(lid)
    for lids in by_edge.values():
        goes_on = {lid: bool(lane.getLinks(lid)) for lid in lids}
        if all(goes_on.values()) or not any(goes_on.values()):
            continue  # no lane ends here, or the whole edge ends (the network's edge)
        index = {lid: int(lid.rsplit("_", 1)[1]) for lid in lids}
        on = [index[lid] for lid, ok in goes_on.items() if ok]
        for lid, ok in goes_on.items():
            if not ok:  # lane indices grow to the left
                out.append((lid, BLINKER_LEFT if min(on) > index[lid] else BLINKER_RIGHT))
    return out


def find_mergers(api, ending, V: Vehicles, strategic=None) -> dict[str, Merger]:
    """Controlled follower -> the nearest `Merger` in front of it. `strategic`: controlled
    vehicles within BESIDE_M of the end of a lane their route must leave, merging by either
    blinker -> (m to that end, m the vehicle can still drive: the nearer of that end and its
    own gap). Between STRATEGIC_M and BESIDE_M only a vehicle beside such a merger yields."""
    vehicle, on_lane = api.vehicle, api.lane.getLastStepVehicleIDs
    out: dict[str, Merger] = {}
    on_ending = set()
    for lane, blinker in ending:
        for m in on_lane(lane):
            on_ending.add(m)
            if vehicle.getSignals(m) & blinker:
                _followers(vehicle, V, m, blinker, out)
    for m, (rest, reach) in (strategic or {}).items():
        if m in on_ending:
            continue  # an acceleration lane's or lane drop's merger: as above, not beside
        signals = vehicle.getSignals(m)
        for blinker in (BLINKER_LEFT, BLINKER_RIGHT):
            if signals & blinker:
                _followers(vehicle, V, m, blinker, out, reach=reach,
                           beside_only=rest > STRATEGIC_M, beside=True)
    return out


def _followers(vehicle, V: Vehicles, m: str, blinker: int, out: dict, *, reach: float = 0.0,
               beside_only: bool = False, beside: bool = False) -> None:  # fmt: skip
    """The controlled followers of merger `m` on the side it signals, into `out`. With
    `beside`, a follower beside it (its front behind the merger's front) is one too where,
    braking at b, it stops behind where the merger gets to: the merger's stopping distance
    at b, or, while it moves, `reach` m. `beside_only`: no follower behind it."""
    side = vehicle.getLeftFollowers if blinker == BLINKER_LEFT else vehicle.getRightFollowers
    min_gap, b = V.state["min_gap"], V.state["b"]
    for fid, dist in side(m):
        if fid not in V:
            continue
        # getNeighbors' distance excludes the follower's minGap, as getLeader's
        gap = dist + min_gap[V.slot[fid]]
        if dist <= 0:  # beside the merger
            if not beside:
                continue
            v_m, v_f = vehicle.getSpeed(m), vehicle.getSpeed(fid)
            b_f = b[V.slot[fid]]
            # a standing merger may be held (a junction, its own queue): no reach then
            ahead = max(reach if v_m > 0 else 0.0, v_m * v_m / (2.0 * b_f))
            if dist + ahead - v_f * v_f / (2.0 * b_f) <= 0:
                continue  # it cannot fall back behind the merger at b: it passes
        elif beside_only:
            continue
        if fid not in out or gap < out[fid].gap:
            out[fid] = Merger(m, gap, vehicle.getLength(m))


def yield_to(mergers: dict[str, Merger], V: Vehicles, v, d, v_max, a, v_next, accelerations,
             speed, dt: float) -> list[tuple[int, str]]:  # fmt: skip
    """Slow controlled vehicles down for their mergers where that is slower than the model's
    own speed `v_next` (changed in place, with `a`); returns (slot, merger) of those that did.

    `accelerations(idx, v, d, dv, v_max)` evaluates each vehicle's own model; `speed(id)` is
    SUMO's getter. Only where the merger fits between the vehicle and its own leader (gap
    `d`): yielding beside a queue would only park the main road beside the waiting mergers.
    Behind the merger by the vType's minGap more than the model would stand, so that SUMO's
    gap acceptance (which wants minGap free behind the merger) lets it in.
    """
    idx = np.array([V.slot[f] for f in mergers], dtype=np.int64)
    ahead = list(mergers.values())
    gap = np.array([m.gap for m in ahead])
    length = np.array([m.length for m in ahead])
    fits = d[idx] >= gap + length + V["d0"][idx]
    if not fits.any():
        return []
    idx, gap = idx[fits], gap[fits]
    ahead = [m for m, ok in zip(ahead, fits, strict=True) if ok]
    n = v.shape[0]
    d_m = np.full(n, np.inf)
    dv_m = np.zeros(n)
    d_m[idx] = gap - V["min_gap"][idx]
    dv_m[idx] = np.array([speed(m.vehicle) for m in ahead]) - v[idx]
    # Beside the merger (d_m <= 0, where the model has no value): fall back behind it at b.
    beside = d_m[idx] <= 0.0
    a_m = np.full(idx.size, -np.inf)
    if not beside.all():
        a_m[~beside] = accelerations(idx[~beside], v, d_m, dv_m, v_max)
    a_m = np.maximum(a_m, -V["b"][idx])
    v_m = np.maximum(v[idx] + a_m * dt, 0.0)
    use = v_m < v_next[idx]
    pick = idx[use]
    v_next[pick] = v_m[use]
    a[pick] = (v_m[use] - v[pick]) / dt
    return [(int(i), m.vehicle) for i, m, u in zip(idx.tolist(), ahead, use.tolist(),
                                                   strict=True) if u]  # fmt: skip
