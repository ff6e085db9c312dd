"""What SUMO tells the plugin about every controlled vehicle each step.

Three getters per vehicle (speed, lane, lane position), made for the whole fleet in one
call of the compiled module (sumo/compiled.py), or where it is not available each mapped
over the fleet with libsumo's raw functions, which skip a Python frame per call; the
allowed speed is read where the lane changed, and for every vehicle once a second. The
leader: on the vehicle's own lane it is the next vehicle in front, all vehicles on the road
sorted by lane and position in one compiled pass (`lane_leaders`), with the gap from the two
positions and the leader's length; only the front vehicle of each lane asks SUMO's `getLeader`,
whose search beyond the lane end, across junctions, costs several times a plain getter
(measured in a city: 2.5-4 us against 0.2 us).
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

import itertools
from typing import NamedTuple

import numba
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
    """The getters and setters used every step; libsumo's raw functions where available,
    and under "batch" its compiled calls for a fleet (sumo/compiled.py; None where there are
    none), with "calls" saying which are used."""
    if getattr(api, "__name__", "") == "libsumo":
        import libsumo._libsumo as raw

        from ..sumo import compiled

        batch = compiled.load()
        return {
            "batch": batch,
            "calls": "compiled" if batch is not None else f"python: {compiled.reason()}",
            "speed": raw.vehicle_getSpeed,
            "allowed": raw.vehicle_getAllowedSpeed,
            "leader": raw.vehicle_getLeader,
            "lane": raw.vehicle_getLaneID,
            "lane_pos": raw.vehicle_getLanePosition,
            "length": raw.vehicle_getLength,
            "on_lane": raw.lane_getLastStepVehicleIDs,
            "all": raw.vehicle_getIDList,
            "set_speed": raw.vehicle_setSpeed,
            "route_id": raw.vehicle_getRouteID,
            "max_speed": raw.lane_getMaxSpeed,
            "light_state": raw.trafficlight_getRedYellowGreenState,
        }
    v = api.vehicle
    return {
        "batch": None,
        "calls": "python: a TraCI connection",
        "speed": v.getSpeed,
        "allowed": v.getAllowedSpeed,
        "leader": v.getLeader,
        "lane": v.getLaneID,
        "lane_pos": v.getLanePosition,
        "length": v.getLength,
        "on_lane": api.lane.getLastStepVehicleIDs,
        "all": v.getIDList,
        "set_speed": v.setSpeed,
        "route_id": v.getRouteID,
        "max_speed": api.lane.getMaxSpeed,
        "light_state": api.trafficlight.getRedYellowGreenState,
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


# first_on_path's verdicts besides a leader's index
NOTHING, ASK = -1, -2


@numba.njit(cache=True, error_model="numpy")
def first_on_path(fronts, code, lane_code, lo, hi, ends, codes, starts, pos_all, length, rear,
                  lookahead):  # fmt: skip
    """For each controlled vehicle of `fronts` (slots; each the front one on its lane): the
    rearmost vehicle on the first occupied lane of its path within the look-ahead. A path
    (vehicles.Vehicles.set_path) is the lanes `codes[lo[i]:hi[i]]`, starting at `starts` as
    positions on the vehicle's lane, read on lane `lane_code[i]` (it is on `code[i]` now),
    all there is up to `ends[i]`; `rear`: a lane's number -> its rearmost vehicle (an index
    into the positions `pos_all`, the controlled ones first, with their `length`; -1:
    none). Returns per vehicle (found, gap): the leader's index and the bumper-to-bumper gap
    for a controlled leader; for another one the start of its lane (SUMO tells its length);
    NOTHING within the look-ahead; or ASK, SUMO's getLeader must search (no path, or one
    read on another lane; the lanes end short of the look-ahead; or lane shapes overlap in
    a junction: a gap <= 0)."""
    n = length.shape[0]
    m = fronts.shape[0]
    found = np.full(m, NOTHING, dtype=np.int64)
    gap = np.zeros(m)
    for k in range(m):
        i = fronts[k]
        if lo[i] < 0 or code[i] != lane_code[i]:
            found[k] = ASK  # just changed lanes: its path is read after this step
            continue
        here = pos_all[i]
        first = -1
        for q in range(lo[i], hi[i]):
            if rear[codes[q]] >= 0:
                first = q
                break
        if first < 0:
            # starts ascend: the last one within the look-ahead means so is the lanes' end
            if (hi[i] == lo[i] or starts[hi[i] - 1] - here <= lookahead) and (
                ends[i] - here < lookahead
            ):
                found[k] = ASK
            continue
        start = starts[first]
        if start - here > lookahead:
            continue
        j = rear[codes[first]]
        if j >= n:
            found[k], gap[k] = j, start
            continue
        g = start + pos_all[j] - length[j] - here
        if g <= 0.0:
            found[k] = ASK
        elif g <= lookahead:
            found[k], gap[k] = j, g
    return found, gap


@numba.njit(cache=True, error_model="numpy")
def rears_on_entry(code, pos_all, length, entry_code):
    """The indices of the vehicles whose front is on a junction's first internal lane
    (`entry_code[lane] >= 0`), within MAX_LENGTH of its start, and whose rear is still on
    the lane before it (front position - `length` < 0), ascending."""
    out = np.empty(code.shape[0], dtype=np.int64)
    k = 0
    for j in range(code.shape[0]):
        c = code[j]
        if pos_all[j] < MAX_LENGTH and c >= 0 and entry_code[c] >= 0 and pos_all[j] - length[j] < 0.0:
            out[k] = j
            k += 1
    return out[:k]


@numba.njit(cache=True, error_model="numpy")
def lane_leaders(code, pos_all, v_all, length, n, n_codes, d, dv, lead):
    """Every vehicle sorted by (lane number `code`, position), ties in index order; -1: on
    no lane. Each controlled vehicle (index < n) behind another on its lane gets that one
    as its leader, in place: `lead` its index, `d` the gap from the leader's back
    (position - `length`), `dv` the speed difference. Returns the controlled lane fronts in
    that order and each lane number's rearmost vehicle (-1: none)."""
    by_pos = np.argsort(pos_all, kind="mergesort")  # stable: as np.lexsort((pos, code))
    order = by_pos[np.argsort(code[by_pos], kind="mergesort")]
    m = order.shape[0]
    rearmost = np.full(n_codes, -1, dtype=np.int64)
    fronts = np.empty(m, dtype=np.int64)
    k = 0
    for t in range(m):
        i = order[t]
        c = code[i]
        if c < 0:
            continue
        if t == 0 or code[order[t - 1]] != c:
            rearmost[c] = i
        if t + 1 < m and code[order[t + 1]] == c:
            if i < n:
                j = order[t + 1]
                d[i] = (pos_all[j] - length[j]) - pos_all[i]
                dv[i] = v_all[j] - v_all[i]
                lead[i] = j
        elif i < n:
            fronts[k] = i
            k += 1
    return fronts[:k], rearmost


class Sensor:
    """Reads the controlled vehicles each step (see the module docstring). It keeps one
    number per lane it has seen, so that vehicles can be sorted by (lane, position)."""

    def __init__(self, fn: dict, lookahead: float, lane_lists: bool = True, entries=None):
        self.fn = fn
        self.lookahead = lookahead
        self.lane_lists = lane_lists
        self.entries: dict[str, Entry] = entries or {}
        self._code: dict[str, int] = {"": -1}
        # by lane number: the lane its junction is entered from (-1: none), and its length
        self._entry_code = np.full(64, -1, dtype=np.int64)
        self._entry_length = np.zeros(64)

    def code(self, lane: str) -> int:
        """The lane's number (a new one for a lane not seen before)."""
        c = self._code.get(lane)
        return self._new_code(lane) if c is None else c

    def _new_code(self, lane: str) -> int:
        c = self._code[lane] = len(self._code)
        if c == self._entry_code.shape[0]:
            self._entry_code = np.concatenate((self._entry_code, np.full(c, -1)))
            self._entry_length = np.concatenate((self._entry_length, np.zeros(c)))
        entry = self.entries.get(lane)
        if entry is not None:  # a junction's first internal lane: where it is entered from
            self._entry_code[c] = self.code(entry.lane)
            self._entry_length[c] = entry.length
        return c

    def _codes(self, lanes) -> np.ndarray:
        code = self._code
        out = np.empty(len(lanes), dtype=np.int64)
        for k, lane in enumerate(lanes):
            c = code.get(lane)
            out[k] = self._new_code(lane) if c is None else c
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
        lane_pos, lane_of, batch = fn["lane_pos"], fn["lane"], fn["batch"]
        before = V.lanes
        if batch is not None:
            v, pos = np.empty(n), np.empty(n)
            lanes, moved = batch.read(ids, before, v, pos)
        else:
            v = np.fromiter(map(fn["speed"], ids), dtype=np.float64, count=n)
            lanes = list(map(lane_of, ids))
            pos = np.fromiter(map(lane_pos, ids), dtype=np.float64, count=n)
            moved = ([] if lanes == before else
                     list(itertools.compress(range(n), map(str.__ne__, lanes, before))))  # fmt: skip
        # The allowed speed changes with the lane; a limit or speed factor set through
        # TraCI is seen at the next check (`recheck`, once a second, as the limits ahead).
        allowed, get_allowed = V["allowed"], fn["allowed"]
        if recheck and batch is not None:
            batch.allowed_speeds(ids, allowed)
        elif recheck:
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
        everyone, pos_all, v_all, length = ids, pos, v, V["length"]
        if batch is not None:
            others = batch.others(V.slot)
        else:
            on_road = fn["all"]()
            others = (list(itertools.filterfalse(V.slot.__contains__, on_road))
                      if len(on_road) > n else [])  # fmt: skip
        if others:  # others on the road: SUMO's speeds and lengths
            everyone = ids + others
            m = len(others)
            if batch is not None:
                pos_others, v_others, length_others = np.empty(m), np.empty(m), np.empty(m)
                lanes_others, _ = batch.read(others, [], v_others, pos_others)
                batch.lengths(others, length_others)
            else:
                pos_others = np.fromiter(map(lane_pos, others), np.float64, m)
                lanes_others = list(map(lane_of, others))
                v_others = np.fromiter(map(fn["speed"], others), np.float64, m)
                length_others = np.fromiter(map(fn["length"], others), np.float64, m)
            pos_all = np.concatenate((pos, pos_others))
            v_all = np.concatenate((v, v_others))
            length = np.concatenate((length, length_others))
            code = np.concatenate((code, self._codes(lanes_others)))
        if self.entries:
            everyone, pos_all, v_all, length, code = self._rears(everyone, pos_all, v_all,
                                                                 length, code, n)  # fmt: skip
        lead = np.full(n, -1, dtype=np.int64)
        fronts, rearmost = lane_leaders(code, pos_all, v_all, length, n, len(self._code), d,
                                        dv, lead)  # fmt: skip
        names = np.array(everyone, dtype=object)
        fol = np.flatnonzero(lead >= 0)
        leaders[fol] = names[lead[fol]]
        # The front vehicle of each lane looks along its path, at each lane's rearmost one.
        ask = self._walk(fronts, V, code, pos_all, v_all, length, names, rearmost, leaders,
                         d, dv)  # fmt: skip
        self._ask(ask, V, lanes, v, leaders, d, dv)
        return r

    def _rears(self, everyone, pos_all, v_all, length, code, n):
        """Add the vehicles whose rear is still on the lane before the junction they entered
        to that lane, at their position past its end (as others: index >= n, with SUMO's
        length)."""
        j = rears_on_entry(code, pos_all, length, self._entry_code)
        if not j.size:
            return everyone, pos_all, v_all, length, code
        lanes = code[j]
        get_length = self.fn["length"]
        mine = j < n
        length_j = length[j]
        for k in np.flatnonzero(mine).tolist():
            length_j[k] = get_length(everyone[j[k]])
        return (everyone + [everyone[x] for x in j.tolist()],
                np.concatenate((pos_all, self._entry_length[lanes] + pos_all[j])),
                np.concatenate((v_all, v_all[j])),
                np.concatenate((length, length_j)),
                np.concatenate((code, self._entry_code[lanes])))  # fmt: skip

    def _walk(self, fronts, V, code, pos_all, v_all, length, names, rearmost, leaders, d,
              dv) -> list:  # fmt: skip
        """The leaders of the controlled lane fronts `fronts` (slots, on lanes numbered
        `code` now), by `first_on_path` (`rearmost`: each lane's number -> its rearmost
        vehicle, an index into `names`, the controlled ones first; `v_all` and `length`
        their speeds and lengths; -1: none). Returns those SUMO's getLeader must find."""
        n = len(V)
        v = v_all[:n]
        found, gap = first_on_path(
            fronts, code, V["lane_code"], V["path_lo"], V["path_hi"], V["path_end"],
            V.path_codes, V.path_starts, pos_all, V["length"], rearmost, self.lookahead)  # fmt: skip
        ask = fronts[found == ASK].tolist()
        mine = (found >= 0) & (found < n)
        i, j = fronts[mine], found[mine]
        leaders[i], d[i], dv[i] = names[j], gap[mine], v[j] - v[i]
        # another leader: `gap` holds the start of its lane
        for k in np.flatnonzero(found >= n).tolist():
            i, j = int(fronts[k]), int(found[k])
            g = float(gap[k]) + float(pos_all[j]) - float(length[j]) - float(pos_all[i])
            if g <= 0.0:
                ask.append(i)
            elif g <= self.lookahead:
                leaders[i], d[i], dv[i] = names[j], g, float(v_all[j]) - v[i]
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
        path, watched = V.path_codes_of(i), V.watched[i]
        if path is None or not watched:
            return False

        def on_way(lane: str) -> bool:
            code = self._code.get(lane)
            return lane in watched or (code is not None and bool((path == code).any()))

        if on_way(internal):
            return False
        entry = self.entries.get(internal)
        return entry is None or not on_way(entry.lane)
