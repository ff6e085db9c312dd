"""What SUMO tells the plugin about every controlled vehicle each step.

Three getters per vehicle (speed, lane, lane position), each mapped over the fleet with
libsumo's raw functions, which skip a Python frame per call; the allowed speed is read where
the lane changed, and for every vehicle once a second. The leader: on the
vehicle's own lane it is the next vehicle of the lane's list (`lane.getLastStepVehicleIDs`,
ordered by position), with the gap from the two positions and the leader's length; only the
front vehicle of each lane asks SUMO's `getLeader`, whose search beyond the lane end, across
junctions, costs several times a plain getter (measured in a city: 2.5-4 us against 0.2 us).
On a lane both give the same leader and gap (to rounding: 103 of 103 pairs checked in a
city network). Across junctions the path finds the nearest vehicle on the lanes the vehicle
will drive, where getLeader also reports foes on crossing or merging internal lanes; those
are SUMO's to resolve (speed mode SAFE near such junctions, controller.py). A gap of 0 m or
less across a junction (internal lane shapes overlap, e.g. at a U-turn) is measured by
getLeader, which clamps it at 0. With SUMO's sublane model, where vehicles share lanes side
by side, every vehicle asks getLeader.

A vehicle whose front has entered a junction while its rear is still on the lane before it
is the leader of the vehicle behind on that lane, whichever way each turns (SUMO's too: its
lanes keep such "partial occupators"). The lanes' lists hold a vehicle by its front, so the
sensor puts each such vehicle on the lane it is leaving as well, past that lane's end by
its position in the junction (`entries`: the first internal lane of each link -> the lane
the link leaves).
"""

from typing import NamedTuple

import numpy as np


class Readings(NamedTuple):
    """One step's readings, per controlled vehicle in slot order."""

    v: np.ndarray  # m/s
    allowed: np.ndarray  # m/s: lane limit x speedFactor, capped by the vehicle's maxSpeed
    lanes: list  # lane ids
    pos: np.ndarray  # m, lane positions of the front bumpers
    leaders: np.ndarray  # object: leader id, "" for none within the look-ahead
    d: np.ndarray  # m, bumper-to-bumper gap to the leader; inf without one
    dv: np.ndarray  # m/s, the leader's speed minus the own
    moved: list  # slots whose lane differs from the one their route ahead was read on


def api_functions(api) -> dict:
    """The getters and setters used every step; libsumo's raw functions where available."""
    if getattr(api, "__name__", "") == "libsumo":
        import libsumo._libsumo as raw

        return {
            "speed": raw.vehicle_getSpeed,
            "allowed": raw.vehicle_getAllowedSpeed,
            "leader": raw.vehicle_getLeader,
            "lane": raw.vehicle_getLaneID,
            "lane_pos": raw.vehicle_getLanePosition,
            "length": raw.vehicle_getLength,
            "on_lane": raw.lane_getLastStepVehicleIDs,
            "all": raw.vehicle_getIDList,
            "set_speed": raw.vehicle_setSpeed,
        }
    v = api.vehicle
    return {
        "speed": v.getSpeed,
        "allowed": v.getAllowedSpeed,
        "leader": v.getLeader,
        "lane": v.getLaneID,
        "lane_pos": v.getLanePosition,
        "length": v.getLength,
        "on_lane": api.lane.getLastStepVehicleIDs,
        "all": v.getIDList,
        "set_speed": v.setSpeed,
    }


class Entry(NamedTuple):
    """The lane a junction's first internal lane is entered from."""

    lane: str
    length: float  # m


# No vehicle is longer: farther into a junction, none has its rear on the lane before it.
MAX_LENGTH = 30.0  # m


def junction_entries(api) -> dict[str, Entry]:
    """Each junction's first internal lane -> the normal lane its link leaves from."""
    lane = api.lane
    out = {}
    for ln in lane.getIDList():
        if ln.startswith(":"):
            continue
        for link in lane.getLinks(ln):
            if link[4]:
                out[link[4]] = Entry(ln, lane.getLength(ln))
    return out


class Sensor:
    """Reads the controlled vehicles each step (see the module docstring). It keeps one
    number per lane it has seen, so that vehicles can be sorted by (lane, position)."""

    def __init__(self, fn: dict, lookahead: float, lane_lists: bool = True, entries=None):
        self.fn = fn
        self.lookahead = lookahead
        self.lane_lists = lane_lists
        self.entries: dict[str, Entry] = entries or {}
        self._code: dict[str, int] = {"": -1}

    def code(self, lane: str) -> int:
        """The lane's number (a new one for a lane not seen before)."""
        c = self._code.get(lane)
        if c is None:
            c = self._code[lane] = len(self._code)
        return c

    def _codes(self, lanes) -> np.ndarray:
        code = self._code
        out = np.empty(len(lanes), dtype=np.int64)
        for k, lane in enumerate(lanes):
            c = code.get(lane)
            if c is None:
                c = code[lane] = len(code)
            out[k] = c
        return out

    def read(self, V, recheck: bool = True, on_moved=None) -> Readings:
        """Read the controlled vehicles `V` (vehicles.Vehicles): their speeds, lanes and
        leaders, and their allowed speeds where their lane changed (every one's if
        `recheck`). Uses their minGap (getLeader's gap excludes the follower's), their
        lengths, their lanes' numbers and paths as read when they entered their lanes
        (ahead.py). `on_moved(moved, lanes, pos)` is called before the leaders are
        searched, with the slots whose lane changed, so that their paths are read first:
        otherwise such a vehicle asked getLeader, which inside a junction also reports a foe
        on a merging internal lane that the path ignores the step before and after (traced
        in a city: one step's leader 2.7 m ahead, eq. (4) braking beyond emergencyDecel)."""
        fn = self.fn
        ids = V.ids
        n = len(ids)
        speed, lane_pos, lane_of = fn["speed"], fn["lane_pos"], fn["lane"]
        v = np.fromiter(map(speed, ids), dtype=np.float64, count=n)
        lanes = list(map(lane_of, ids))
        pos = np.fromiter(map(lane_pos, ids), dtype=np.float64, count=n)
        before = V.lanes
        moved = ([] if lanes == before else
                 [i for i, (now, was) in enumerate(zip(lanes, before, strict=True)) if now != was])  # fmt: skip
        # The allowed speed changes with the lane; a limit or speed factor set through
        # TraCI is seen at the next check (`recheck`, once a second, as the limits ahead).
        allowed, get_allowed = V["allowed"], fn["allowed"]
        if recheck:
            allowed[:] = np.fromiter(map(get_allowed, ids), dtype=np.float64, count=n)
        else:
            for i in moved:
                allowed[i] = get_allowed(ids[i])
        allowed = allowed.copy()
        d = np.full(n, np.inf)
        dv = np.zeros(n)
        leaders = np.full(n, "", dtype=object)
        r = Readings(v, allowed, lanes, pos, leaders, d, dv, moved)
        if on_moved is not None and moved:
            on_moved(moved, lanes, pos)
        if not self.lane_lists:
            self._ask(range(n), V, lanes, v, leaders, d, dv)
            return r
        # Every vehicle on a lane, the controlled ones first, sorted by lane and position.
        code = V["lane_code"].copy()
        for i in moved:
            code[i] = self.code(lanes[i])
        everyone = ids
        lanes_all = lanes
        pos_all = pos
        on_road = fn["all"]()
        if len(on_road) > n:  # others on the road
            slot = V.slot
            others = [x for x in on_road if x not in slot]
            everyone = ids + others
            lanes_all = lanes + list(map(lane_of, others))
            pos_all = np.concatenate((pos, np.fromiter(map(lane_pos, others), np.float64,
                                                       len(others))))  # fmt: skip
            code = np.concatenate((code, self._codes(lanes_all[n:])))
        length = V["length"]
        if self.entries:
            everyone, pos_all, code = self._rears(everyone, lanes_all, pos_all, code, length,
                                                  n)  # fmt: skip
        order = np.lexsort((pos_all, code))
        c = code[order]
        same = c[1:] == c[:-1]
        on_lane = c >= 0
        # A vehicle's leader on its own lane is the next one in that order.
        k = np.flatnonzero(same & on_lane[:-1] & (order[:-1] < n))
        fol, lead = order[k], order[k + 1]
        d[fol] = self._backs(lead, pos_all, length, everyone, n) - pos[fol]
        dv[fol] = self._speeds(lead, v, everyone, n) - v[fol]
        leaders[fol] = np.array(everyone, dtype=object)[lead]
        # The front vehicle of each lane looks along its path, at each lane's rearmost one.
        last = np.ones(c.shape[0], dtype=bool)
        last[:-1] = ~same
        first = np.ones(c.shape[0], dtype=bool)
        first[1:] = ~same
        rearmost = dict(zip(c[first].tolist(), order[first].tolist(), strict=True))
        fronts = order[last & on_lane]
        ask = self._walk(fronts[fronts < n].tolist(), V.paths, V.lanes, lanes, pos_all,
                         length, v, everyone, rearmost, n, leaders, d, dv)  # fmt: skip
        self._ask(ask, V, lanes, v, leaders, d, dv)
        return r

    def _rears(self, everyone, lanes_all, pos_all, code, length, n):
        """Add the vehicles whose rear is still on the lane before the junction they entered
        to that lane, at their position past its end (as others: index >= n)."""
        entries, get_length = self.entries, self.fn["length"]
        extra, extra_pos, extra_code = [], [], []
        for j in np.flatnonzero(pos_all < MAX_LENGTH).tolist():
            entry = entries.get(lanes_all[j])
            if entry is None:
                continue
            vid = everyone[j]
            if pos_all[j] - (length[j] if j < n else get_length(vid)) < 0.0:
                extra.append(vid)
                extra_pos.append(entry.length + pos_all[j])
                extra_code.append(self.code(entry.lane))
        if not extra:
            return everyone, pos_all, code
        return (everyone + extra, np.concatenate((pos_all, extra_pos)),
                np.concatenate((code, np.array(extra_code, dtype=np.int64))))

    def _backs(self, j: np.ndarray, pos_all, length, everyone, n) -> np.ndarray:
        """Back positions of vehicles j (controlled: their lengths; others: SUMO's)."""
        out = pos_all[j].copy()
        mine = j < n
        out[mine] -= length[j[mine]]
        get_length = self.fn["length"]
        for k in np.flatnonzero(~mine).tolist():
            out[k] -= get_length(everyone[j[k]])
        return out

    def _speeds(self, j: np.ndarray, v, everyone, n) -> np.ndarray:
        out = np.empty(j.shape[0])
        mine = j < n
        out[mine] = v[j[mine]]
        get_speed = self.fn["speed"]
        for k in np.flatnonzero(~mine).tolist():
            out[k] = get_speed(everyone[j[k]])
        return out

    def _walk(self, fronts, paths, path_lanes, lanes, pos_all, length, v, everyone, rearmost,
              n, leaders, d, dv) -> list:  # fmt: skip
        """The leaders of the lane-front vehicles `fronts`: the rearmost vehicle on the first
        occupied lane of each one's path within the look-ahead. Returns those SUMO's
        getLeader must find: no path, or a path that ends short of the look-ahead, or a
        gap across overlapping lane shapes."""
        lookahead = self.lookahead
        get_length, get_speed = self.fn["length"], self.fn["speed"]
        pos_l = pos_all.tolist()
        length_l = length[:n].tolist()
        v_l = v.tolist()
        ask = []
        for i in fronts:
            path = paths[i]
            if path is None or lanes[i] != path_lanes[i]:
                ask.append(i)  # just changed lanes: its path is read after this step
                continue
            here = pos_l[i]
            # The first occupied lane of the path (starts ascend: if it lies beyond the
            # look-ahead, so does every later one).
            ln = next(filter(rearmost.__contains__, path.codes), None)
            if ln is None:
                starts = path.starts
                if (not starts or starts[-1] - here <= lookahead) and path.end - here < lookahead:
                    ask.append(i)  # the list ends short of the look-ahead: SUMO searches on
                continue
            start = path.starts[path.codes.index(ln)]
            if start - here > lookahead:
                continue  # nothing within the look-ahead
            j = rearmost[ln]
            lid = everyone[j]
            mine = j < n
            gap = start + pos_l[j] - (length_l[j] if mine else get_length(lid)) - here
            if gap <= 0.0:
                ask.append(i)  # overlapping lane shapes in a junction: SUMO measures
            elif gap <= lookahead:
                leaders[i] = lid
                d[i] = gap
                dv[i] = (v_l[j] if mine else get_speed(lid)) - v_l[i]
        return ask

    def _ask(self, ask, V, lanes, v, leaders, d, dv) -> None:
        """SUMO's getLeader for vehicles `ask` (slots of `V`, on `lanes`). A leader it
        reports on an internal lane off the vehicle's way is a foe on a crossing or merging
        link, SUMO's to resolve as the lane-list search leaves it (SAFE mode near such
        junctions): it is not the model's leader. Traced with the sublane model, where every
        vehicle asks: a car 23 m before a junction took a car entering it from another
        approach as its leader, and braked at emergencyDecel where SUMO's safe speed, already
        yielding, braked at decel."""
        fn = self.fn
        get_leader, speed, lane_of = fn["leader"], fn["speed"], fn["lane"]
        ids, min_gap = V.ids, V["min_gap"]
        slot = V.slot
        for i in ask:
            ld = get_leader(ids[i], self.lookahead)
            if ld is None or not ld[0]:
                continue  # no leader within the look-ahead: a free road
            lid = ld[0]
            j = slot.get(lid)
            lane = lane_of(lid) if j is None else lanes[j]
            if lane.startswith(":") and self._off_way(lane, i, V):
                continue
            leaders[i] = lid
            d[i] = ld[1] + min_gap[i]
            dv[i] = (speed(lid) if j is None else v[j]) - v[i]

    def _off_way(self, internal: str, i: int, V) -> bool:
        """Whether internal lane `internal` is off the way of the vehicle in slot i: neither
        on its path nor its route ahead, nor the first lane of a link from a lane that is
        (a vehicle there may have its rear on the lane before). Unknown ways are on."""
        path, watched = V.paths[i], V.watched[i]
        if path is None or not watched:
            return False

        def on_way(lane: str) -> bool:
            code = self._code.get(lane)
            return lane in watched or (code is not None and code in path.codes)

        if on_way(internal):
            return False
        entry = self.entries.get(internal)
        return entry is None or not on_way(entry.lane)
