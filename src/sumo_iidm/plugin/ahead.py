"""What lies ahead of each controlled vehicle on its route, read from SUMO when its lane changes.

A vehicle's route ahead only changes when it changes lanes (onto the next lane of its route,
or sideways), so `refresh` asks SUMO then, and stores what it found as lane positions on the
current lane (they may lie beyond its end) in the vehicle's slot (`vehicles.FIELDS`):
- `lane_end_at`: the end of a lane that the route must leave before it ends (getBestLanes);
- `stop_at`: where the next stop ends (getStops);
- `tls_at`, `tls`, `tls_link`: the next traffic light's stop line, the light, the link;
- `conflict_at`, `in_conflict`: the stop line of the next link that has foes (a traffic
  light, a minor or equal link, a zipper, or a crossing inside the junction), and whether
  the vehicle is on such a junction's internal lane now;
- `limit_at`, `limit_lane`: the start of the lane ahead whose lower speed limit asks for the
  earliest braking.

What changes while a vehicle drives along its lane is read again: the state of the lights
it may meet each step (once per light), the speed limit of its limit lane each step where
it may need to brake, and the limits of all the lanes its route ahead was read with once a
second, with the route itself (`check`): a light's programme, or a limit set through TraCI
or by a variable speed sign, or a new route, takes effect at once or within 1 s
(tests/plugin/test_ahead.py).
A stop added through TraCI to the lane a vehicle is on is seen on its next lane change.
"""

import itertools
import math
from typing import NamedTuple

import numpy as np

from .vehicles import Vehicles

# Link states (SUMO's LinkState letters) that a vehicle may meet as a stop: red and
# red-yellow, and yellow; and the one state that never has foes to yield to.
RED = frozenset("rRu")
YELLOW = frozenset("yY")
MAJOR = "M"
GO_CODE, YELLOW_CODE, RED_CODE = 0, 1, 2  # what a light's state is to the vehicle
_CODE = np.zeros(256, dtype=np.int8)
for _c in RED:
    _CODE[ord(_c)] = RED_CODE
for _c in YELLOW:
    _CODE[ord(_c)] = YELLOW_CODE


class Lights:
    """The traffic lights the controlled vehicles meet, each with an index (the `tls` field),
    and the codes of its link states as last read (GO_CODE past its links). `get_state`:
    trafficlight.getRedYellowGreenState."""

    def __init__(self, get_state, batch=None):
        self.get_state = get_state
        self.batch = batch  # the compiled calls (sumo/compiled.py), or None
        self.ids: list[str] = []  # index -> id
        self._index: dict[str, int] = {}
        self._state: list[str] = []  # index -> its state as last read
        self._table = np.zeros((16, 16), dtype=np.int8)  # index -> that state's codes by link

    def index(self, tls: str) -> int:
        k = self._index.get(tls)
        if k is None:
            k = self._index[tls] = len(self.ids)
            self.ids.append(tls)
            self._state.append("")
            if k == self._table.shape[0]:
                self._table = np.concatenate((self._table, np.zeros_like(self._table)))
        return k

    def codes(self, V: Vehicles, near: np.ndarray) -> np.ndarray:
        """GO_CODE, YELLOW_CODE or RED_CODE per vehicle for its next light (GO_CODE without
        one), reading the state of each light that a vehicle in `near` refers to, once."""
        out = np.zeros(len(V), dtype=np.int8)
        tls = V["tls"]
        idx = np.flatnonzero(near & (tls >= 0))
        if not idx.size:
            return out
        k_of = tls[idx]
        which = list(set(k_of.tolist()))
        if self.batch is not None:  # the same reads in one call
            changed = self.batch.light_states(self.ids, self._state, which)
        else:
            changed = []
            for k in which:
                state = self.get_state(self.ids[k])
                if state != self._state[k]:
                    self._state[k] = state
                    changed.append(k)
        for k in changed:  # rows are rewritten only where a state changed
            self._write(k)
        links = V["tls_link"][idx]
        valid = links < self._table.shape[1]
        out[idx[valid]] = self._table[k_of[valid], links[valid]]
        return out

    def _write(self, k: int) -> None:
        """The codes of light k's state as last read, by link."""
        state = self._state[k]
        self._fit(len(state))
        self._table[k] = GO_CODE  # a link beyond its light's state: no light
        self._table[k, : len(state)] = _CODE[np.frombuffer(state.encode("ascii"), np.uint8)]

    def _fit(self, links: int) -> None:
        """Room for a state of `links` links (a programme may have more than the last)."""
        rows, width = self._table.shape
        if links > width:
            wider = np.full((rows, links), GO_CODE, dtype=np.int8)
            wider[:, :width] = self._table
            self._table = wider


class Passage(NamedTuple):
    """How a route passes from one edge to the next through their junction."""

    via: str  # the slowest internal lane of the connections ("" without internal lanes)
    length: float  # m through the junction along it
    lane: str  # a lane of the next edge (its first)
    foes: bool  # any of the connections has foes


class Path(NamedTuple):
    """The lanes a leader search passes from a vehicle's lane (`Ahead._lane_path`)."""

    starts: tuple  # m, where each lane starts, as positions on the vehicle's lane (ascending)
    codes: tuple  # each lane's number (sense.Sensor.code)
    end: float  # m, up to here the lanes are all there is (inf: to the horizon or route's end)


def _path(pairs: list, end: float) -> Path:
    return Path(tuple(s for s, _ in pairs), tuple(c for _, c in pairs), end)


class Ahead:
    """Route-ahead facts of the controlled vehicles, and the registries they index."""

    def __init__(self, api, horizon: float, code, fn: dict):
        self.api = api
        self._fn = fn  # the getters (sense.api_functions)
        self.code = code  # lane id -> the sensor's lane number (sense.Sensor.code)
        self.horizon = float(horizon)  # m: nothing farther than this ahead is looked for
        self.has_tls = api.trafficlight.getIDCount() > 0
        self.lights = Lights(self._fn["light_state"], self._fn["batch"])
        self._lane_index: dict[str, int] = {}  # a limit lane's id -> its limit_lane index
        self._lane_speed = np.empty(64)  # limit_lane index -> its limit, as in _speed
        self._length: dict[str, float] = {}
        self._foes: dict[str, bool] = {}
        self._links: dict[str, tuple] = {}
        self._vias: dict[tuple[str, str], tuple | None] = {}
        self._speed: dict[str, float] = {}  # speed limits as the last refresh read them
        self._passages: dict[tuple[str, str], Passage | None] = {}

    # ---- static facts of the network, cached per lane -----------------------------------------

    def length(self, lane: str) -> float:
        out = self._length.get(lane)
        if out is None:
            out = self._length[lane] = self.api.lane.getLength(lane)
        return out

    def has_foes(self, internal_lane: str) -> bool:
        """Whether a junction's internal lane crosses or merges with another one."""
        out = self._foes.get(internal_lane)
        if out is None:
            out = self._foes[internal_lane] = bool(self.api.lane.getInternalFoes(internal_lane))
        return out

    def links(self, lane: str) -> tuple:
        out = self._links.get(lane)
        if out is None:
            out = self._links[lane] = tuple(self.api.lane.getLinks(lane))
        return out

    def junction(self, edge: str, to_edge: str):
        """How the route passes from `edge` to `to_edge`: a `Passage`, or None without one."""
        key = (edge, to_edge)
        if key not in self._passages:
            self._passages[key] = self._passage(edge, to_edge)
        return self._passages[key]

    def _passage(self, edge: str, to_edge: str):
        lane_api = self.api.lane
        found = []
        for k in range(self.api.edge.getLaneNumber(edge)):
            for link in self.links(f"{edge}_{k}"):
                if lane_api.getEdgeID(link[0]) == to_edge:
                    found.append(link)
        if not found:
            return None
        foes = any(self.link_has_foes(link[5], link[4]) for link in found)
        # The slowest way through the junction: the limit any of the route's lanes meets.
        link = min(found, key=lambda k: lane_api.getMaxSpeed(k[4]) if k[4] else math.inf)
        return Passage(link[4], link[7] if link[4] else 0.0, f"{to_edge}_0", foes)

    def link_has_foes(self, state: str, via: str) -> bool:
        """A link with foes: anything but a major link whose way through the junction crosses
        nothing (the ring's and the road's junctions, a motorway's lane continuations)."""
        return state != MAJOR or (bool(via) and self.has_foes(via))

    def _lane(self, lane: str) -> int:
        k = self._lane_index.get(lane)
        if k is None:
            k = self._lane_index[lane] = len(self._lane_index)
            if k == self._lane_speed.shape[0]:
                self._lane_speed = np.concatenate((self._lane_speed, np.empty(k)))
            self._lane_speed[k] = self._max_speed(lane)
        return k

    def lane_limits(self) -> np.ndarray:
        """Each limit lane's max speed (by the `limit_lane` field), as the last refresh or
        check read it (a change through TraCI is seen within 1 s)."""
        return self._lane_speed

    # ---- one vehicle, when its lane changes ---------------------------------------------------

    def refresh(self, V: Vehicles, i: int, lane: str, pos: float, v_cap: float,
                speed_factor: float, b: float) -> None:  # fmt: skip
        """Read what lies ahead of the vehicle in slot i (on `lane` at `pos`)."""
        vid = V.ids[i]
        st = V.state
        veh = self.api.vehicle
        best_lanes = veh.getBestLanes(vid)
        route = veh.getRoute(vid)
        st["lane_end_at"][i] = self._lane_end(best_lanes, lane)
        V.set_path(i, self._lane_path(best_lanes, lane, route, veh.getRouteIndex(vid)))
        st["stop_at"][i] = self._stop(vid, lane, pos)
        st["tls"][i], st["tls_link"][i], st["tls_at"][i] = -1, -1, math.inf
        if self.has_tls:
            for tls_id, link, dist, _state in veh.getNextTLS(vid):
                if dist <= self.horizon:
                    st["tls"][i], st["tls_link"][i] = self.lights.index(tls_id), link
                    st["tls_at"][i] = pos + dist
                break
        st["in_conflict"][i] = lane.startswith(":") and self.has_foes(lane)
        conflict_at = limit_at = math.inf
        limit_lane = -1
        here = min(self._max_speed(lane) * speed_factor, v_cap)
        best = math.inf  # vL^2 + 2 b s: the lower, the earlier the braking for it starts
        watched = [lane]
        for start, ln, foes in self._route_ahead(vid, route, lane):
            if foes and conflict_at == math.inf:
                conflict_at = start
            watched.append(ln)
            v_limit = min(self._max_speed(ln) * speed_factor, v_cap)
            if v_limit < here and v_limit * v_limit + 2.0 * b * start < best:
                best = v_limit * v_limit + 2.0 * b * start
                limit_at, limit_lane = start, self._lane(ln)
        st["conflict_at"][i] = conflict_at
        st["limit_at"][i] = limit_at
        st["limit_lane"][i] = limit_lane
        V.watched[i] = watched
        V.routes[i] = veh.getRouteID(vid)
        V.lanes[i] = lane
        st["lane_code"][i] = self.code(lane)

    def _max_speed(self, lane: str) -> float:
        # As the last read or check found it: `check` reads every watched lane once a second.
        out = self._speed.get(lane)
        if out is None:
            out = self._speed[lane] = self.api.lane.getMaxSpeed(lane)
        return out

    def check(self, V: Vehicles) -> list[int]:
        """Read again what can change under a vehicle's route ahead while it drives along
        its lane: the speed limits of the lanes it was read with (through TraCI, a variable
        speed sign) and the route itself (a rerouting device, TraCI's changeTarget; SUMO
        names a changed route anew). Returns the slots of the vehicles for which either has
        changed, to be read again (`refresh`). The controller calls this once a second: such
        a change takes effect within 1 s."""
        lanes = list(set(itertools.chain.from_iterable(filter(None, V.watched))))
        batch = self._fn["batch"]  # the compiled calls (sumo/compiled.py), or None
        if batch is not None:
            limits = np.empty(len(lanes))
            batch.lane_max_speeds(lanes, limits)
            now = limits.tolist()
        else:
            now = list(map(self._fn["max_speed"], lanes))
        cached = list(map(self._speed.get, lanes))
        changed = set()
        if now != cached:
            for ln, limit, was in zip(lanes, now, cached, strict=True):
                if limit != was:
                    self._speed[ln] = limit
                    changed.add(ln)
                    k = self._lane_index.get(ln)
                    if k is not None:
                        self._lane_speed[k] = limit
        routes = (batch.route_ids(V.ids, V.routes) if batch is not None
                  else list(map(self._fn["route_id"], V.ids)))  # fmt: skip
        stale = [i for i, (w, route, was) in enumerate(zip(V.watched, routes, V.routes,
                                                           strict=True))
                 if w and (route != was or not changed.isdisjoint(w))]  # fmt: skip
        return stale

    def _route_ahead(self, vid: str, route, lane: str):
        """(start, lane, its junction has foes) of the lanes ahead on the route within the
        horizon, starts as positions on `lane`. Junctions are taken by the route's edges,
        not by the current lane's links: a vehicle that will still change lanes to turn
        meets the turn's internal lane (and its lower limit) all the same."""
        j = self.api.vehicle.getRouteIndex(vid) + 1
        at = self.length(lane)
        # Inside a junction: the rest of its internal lanes, then the route's next edge.
        cur = lane
        while cur.startswith(":"):
            links = self.links(cur)
            if not links:
                return
            nxt = links[0][0]
            for internal in self.via(cur, nxt) or ():
                yield at, internal, self.has_foes(internal)
                at += self.length(internal)
            cur = nxt
            yield at, cur, cur.startswith(":") and self.has_foes(cur)
            at += self.length(cur)
            if not cur.startswith(":"):
                j += 1
        reach = self.length(lane) + self.horizon  # far enough for every position on `lane`
        while j < len(route) and at <= reach:
            step = self.junction(route[j - 1], route[j])
            if step is None:
                return  # the route does not continue from here (SUMO will reroute or end)
            if step.via:
                yield at, step.via, step.foes
            yield at + step.length, step.lane, step.foes
            at += step.length + self.length(step.lane)
            j += 1

    def _lane_end(self, best_lanes, lane: str) -> float:
        """Where the lane ends if the route needs another lane first (inf: it goes on)."""
        if lane.startswith(":"):
            return math.inf  # inside a junction: the lane after it is checked once on it
        for best in best_lanes:
            if best[0] == lane:
                offset, continues = best[3], best[4]
                return math.inf if offset == 0 and continues else best[1]
        return math.inf

    def _lane_path(self, best_lanes, lane: str, route, index: int):
        """The lanes a leader search from `lane` passes within the horizon, as a `Path`, the
        way SUMO's getLeader searches: the rest of a junction's internal lanes, then the
        lane's best continuation (getBestLanes), then on along the route's edges (`route`,
        the vehicle at `index`) by the first link to each, with the internal lanes between.
        None where the continuation is unknown. Lanes are numbered by the sensor (`code`)."""
        path = []
        at = self.length(lane)
        reach = at + self.horizon  # far enough for every position on `lane`
        code = self.code
        cur = lane
        while cur.startswith(":"):
            links = self.links(cur)
            if not links:
                return _path(path, at)
            nxt = links[0][0]
            # An internal junction (e.g. a left turn's waiting position) has internal lanes
            # of its own between this one and the next.
            for internal in self.via(cur, nxt) or ():
                path.append((at, code(internal)))
                at += self.length(internal)
            path.append((at, code(nxt)))
            at += self.length(nxt)
            cur = nxt
            if not cur.startswith(":"):
                index += 1
        cont = next((b[5] for b in best_lanes if b[0] == cur), None)
        if not cont or cont[0] != cur:
            return None
        lanes = list(cont[1:])
        prev = cur
        j = index + len(cont)  # the route's edge after the continuation's last lane
        while True:
            if at > reach:
                return _path(path, math.inf)
            if lanes:
                nxt = lanes.pop(0)
            elif j < len(route):
                nxt = self._next_lane(prev, route[j])
                j += 1
                if not nxt:
                    # No link from this lane to the route's next edge: SUMO's search ends
                    # here too (MSLane::succLinkSec), the vehicle must change lanes first.
                    return _path(path, math.inf)
            else:
                return _path(path, math.inf)  # the route ends: nothing lies beyond
            via = self.via(prev, nxt) if nxt else None
            if via is None:
                return _path(path, at)  # no link between them: SUMO's search may know more
            for internal in via:
                path.append((at, code(internal)))
                at += self.length(internal)
            path.append((at, code(nxt)))
            at += self.length(nxt)
            prev = nxt

    def _next_lane(self, lane: str, edge: str) -> str:
        """The lane of `edge` that `lane`'s first link to that edge leads to ("" : none)."""
        edge_of = self.api.lane.getEdgeID
        return next((link[0] for link in self.links(lane) if edge_of(link[0]) == edge), "")

    def via(self, lane: str, to_lane: str):
        """The internal lanes from `lane` to `to_lane` (a tuple, empty without internal
        lanes), or None if no link joins them."""
        key = (lane, to_lane)
        if key not in self._vias:
            chain = None
            for link in self.links(lane):
                if link[0] == to_lane:
                    chain = []
                    cur = link[4]
                    while cur and cur != to_lane and len(chain) < 8:
                        chain.append(cur)
                        # An internal lane's link names the lane after the junction and,
                        # where the turn waits at an internal junction, the second internal
                        # lane it passes first (its via).
                        nxt = self.links(cur)
                        cur = (nxt[0][4] or nxt[0][0]) if nxt else ""
                    chain = tuple(chain)
                    break
            self._vias[key] = chain
        return self._vias[key]

    def _stop(self, vid: str, lane: str, pos: float) -> float:
        """Where the next stop ends, as a position on `lane` (inf: no stop ahead)."""
        stops = self.api.vehicle.getStops(vid, 1)
        if not stops:
            return math.inf
        s = stops[0]
        if s.lane == lane:
            return s.endPos
        dist = self.api.vehicle.getDrivingDistance(vid, self.api.lane.getEdgeID(s.lane),
                                                   s.endPos)  # fmt: skip
        return pos + dist if 0 <= dist <= self.horizon else math.inf
