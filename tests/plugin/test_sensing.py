"""A vehicle that enters a new lane finds its leader along its path in that very step.

The sensor finds leaders along each vehicle's path of lanes (`sense.Sensor.read`), read when
the vehicle enters a lane (`ahead.Ahead.refresh`). Before, a vehicle on a new lane asked
SUMO's getLeader in the step it entered, since its path was read only after the leader
search. Inside a junction getLeader also reports a foe on a merging internal lane, which the
path ignores in the steps before and after: traced in the small random city (seed 1), a car
entering a junction took such a foe as its leader at 2.7 m for one step, and eq. (4) asked
for more than its emergencyDecel. Now the paths of the vehicles whose lane changed are read
before the leader search.

Measured on the priority grid of `citynets` over 200 s: 816 lane entries; getLeader asked
for 666 of them in their entry step before, for none now.
"""

import numpy as np
import pytest

from sumo_iidm.plugin.ahead import Path
from sumo_iidm.plugin.sense import ASK, NOTHING, first_on_path, lane_leaders
from sumo_iidm.plugin.vehicles import PATH_STORE, Vehicles
from sumo_iidm.sumo import citynets

pytestmark = pytest.mark.filterwarnings("ignore:vType .* minGap:UserWarning")


def test_a_vehicle_on_a_new_lane_finds_its_leader_along_its_path_not_by_getleader(
    tmp_path, sumo_simulation
):
    city = citynets.build("grid_priority", tmp_path, seed=1)
    args = ["-c", str(city.config), "--step-length", "0.1", "--step-method.ballistic", "true",
            "--collision.check-junctions", "true", "--seed", "1", "--end", "200"]  # fmt: skip
    entries = asked_on_entry = 0
    with sumo_simulation(args, seed=1, vtypes={"private": "2d-iidm"}) as (api, plugin):
        sensor, V = plugin._sensor, plugin.V
        asked: list[str] = []
        get_leader, read = sensor.fn["leader"], sensor.read

        def recording_leader(vid, dist):
            asked.append(vid)
            return get_leader(vid, dist)

        def recording_read(*args):
            asked.clear()
            r = read(*args)
            moved = {V.ids[i] for i in r.moved}
            nonlocal entries, asked_on_entry
            entries += len(moved)
            asked_on_entry += len(moved.intersection(asked))
            # Every vehicle's path is the one of the lane it is on now.
            assert all(a == b for a, b in zip(V.lanes, r.lanes, strict=True))
            return r

        sensor.fn["leader"], sensor.read = recording_leader, recording_read
        while api.simulation.getTime() < 200.0:
            plugin.step()
            api.simulationStep()
    assert entries > 500, entries
    assert asked_on_entry == 0, (asked_on_entry, entries)


def _first_on_path_plainly(i, path, same_lane, pos_all, length, rear, lookahead):
    """The path search of one lane front as a plain loop over its path (what
    sense.first_on_path must compute for every front in one call)."""
    if path is None or not same_lane:
        return ASK, 0.0
    starts, codes, end = path
    here = pos_all[i]
    first = next((q for q, c in enumerate(codes) if rear.get(c, -1) >= 0), None)
    if first is None:
        short = (not starts or starts[-1] - here <= lookahead) and end - here < lookahead
        return (ASK if short else NOTHING), 0.0
    if starts[first] - here > lookahead:
        return NOTHING, 0.0
    j = rear[codes[first]]
    if j >= len(length):
        return j, starts[first]
    gap = starts[first] + pos_all[j] - length[j] - here
    if gap <= 0.0:
        return ASK, 0.0
    return (j, gap) if gap <= lookahead else (NOTHING, 0.0)


def test_the_compiled_path_search_finds_what_a_plain_loop_over_each_path_finds():
    """Random fleets of controlled vehicles and others on 40 lanes, random paths from the
    store (vehicles.Vehicles.set_path, compacted along the way): for every lane front the
    compiled search gives the plain loop's leader index, gap and verdict, bit for bit."""
    rng = np.random.default_rng(7)
    lookahead = 150.0
    verdicts = set()
    for _case in range(60):
        n, others = int(rng.integers(1, 40)), int(rng.integers(0, 15))
        V = Vehicles(capacity=4)
        for k in range(n):
            V.add(f"c{k}", length=float(rng.uniform(3.0, 12.0)),
                  lane_code=int(rng.integers(1, 41)))  # fmt: skip
        pos_all = rng.uniform(-3.0, 120.0, n + others)
        paths = []
        for i in range(n):
            for _redo in range(int(rng.integers(1, 4))):  # replaced paths fill the store
                if rng.random() < 0.1:
                    path = None
                else:
                    k = int(rng.integers(0, 8))
                    starts = tuple(np.cumsum(rng.uniform(0.0, 60.0, k)).tolist())
                    codes = tuple(rng.integers(1, 41, k).tolist())
                    end = float(rng.choice([np.inf, rng.uniform(50.0, 400.0)]))
                    path = Path(starts, codes, end)
                V.set_path(i, path)
            paths.append(path)
        code = V["lane_code"].copy()
        code[rng.random(n) < 0.1] = 0  # on another lane than its path was read on
        rear = {int(c): int(rng.integers(0, n + others)) for c in rng.integers(1, 41, 25)}
        rear_array = np.full(41, -1, dtype=np.int64)
        rear_array[list(rear)] = list(rear.values())
        fronts = np.arange(n, dtype=np.int64)
        found, gap = first_on_path(
            fronts, code, V["lane_code"], V["path_lo"], V["path_hi"], V["path_end"],
            V.path_codes, V.path_starts, pos_all, V["length"], rear_array, lookahead)  # fmt: skip
        for i in range(n):
            want = _first_on_path_plainly(i, paths[i], code[i] == V["lane_code"][i], pos_all,
                                          V["length"], rear, lookahead)  # fmt: skip
            assert (int(found[i]), float(gap[i])) == want, (i, paths[i])
            verdicts.add("leader" if want[0] >= 0 else want[0])
    assert verdicts == {"leader", -1, -2}  # every verdict met


def _lane_leaders_by_lexsort(code, pos_all, v_all, length, n, n_codes):
    """The sort as numpy writes it: np.lexsort, then neighbours in that order."""
    order = np.lexsort((pos_all, code))
    c = code[order]
    same = c[1:] == c[:-1]
    on_lane = c >= 0
    k = np.flatnonzero(same & on_lane[:-1] & (order[:-1] < n))
    fol, lead = order[k], order[k + 1]
    d, dv, leader = np.full(n, np.inf), np.zeros(n), np.full(n, -1)
    d[fol] = (pos_all[lead] - length[lead]) - pos_all[fol]
    dv[fol] = v_all[lead] - v_all[fol]
    leader[fol] = lead
    last = np.ones(c.shape[0], dtype=bool)
    last[:-1] = ~same
    first = np.ones(c.shape[0], dtype=bool)
    first[1:] = ~same
    first &= on_lane
    rearmost = np.full(n_codes, -1, dtype=np.int64)
    rearmost[c[first]] = order[first]
    fronts = order[last & on_lane]
    return d, dv, leader, fronts[fronts < n], rearmost


def test_the_compiled_lane_sort_finds_what_numpys_lexsort_finds():
    """Random fleets of controlled vehicles and others on few lanes, with equal positions
    (ties keep the index order) and vehicles on no lane (-1): the compiled sort gives every
    leader, gap, speed difference, lane front and lane's rearmost vehicle of np.lexsort's
    order, bit for bit."""
    rng = np.random.default_rng(11)
    ties = 0
    for _case in range(200):
        m = int(rng.integers(1, 60))
        n = int(rng.integers(1, m + 1))
        code = rng.integers(-1, 8, m)
        pos_all = np.round(rng.uniform(-5.0, 100.0, m), int(rng.integers(0, 2)))
        v_all = rng.uniform(0.0, 20.0, m)
        length = rng.uniform(3.0, 15.0, m)
        ties += m - len(set(zip(code.tolist(), pos_all.tolist(), strict=True)))
        d, dv, lead = np.full(n, np.inf), np.zeros(n), np.full(n, -1, dtype=np.int64)
        fronts, rearmost = lane_leaders(code, pos_all, v_all, length, n, 9, d, dv, lead)
        want = _lane_leaders_by_lexsort(code, pos_all, v_all, length, n, 9)
        assert d.tobytes() == want[0].tobytes()
        assert dv.tobytes() == want[1].tobytes()
        assert lead.tolist() == want[2].tolist()
        assert fronts.tolist() == want[3].tolist()
        assert rearmost.tolist() == want[4].tolist()
    assert ties > 50, ties  # equal (lane, position) pairs were met


def test_the_path_store_keeps_each_vehicles_last_path_through_removals_and_compaction():
    """Paths replaced many times over (the store compacts), vehicles removed (slots move)
    and one parked and added back (its path is read again with its lane: none until then)."""
    V = Vehicles()
    last = {}
    for k in range(50):
        V.add(f"v{k}")
    for rnd in range(300):  # 300 x 50 paths of 5 lanes: the store fills many times over
        for i, vid in enumerate(V.ids):
            path = Path(tuple(float(rnd + i + q) for q in range(5)),
                        tuple(rnd * 7 + i + q for q in range(5)), float(rnd))  # fmt: skip
            V.set_path(i, path)
            last[vid] = path
        if rnd % 50 == 49:
            V.remove(V.ids[3])
        for i, vid in enumerate(V.ids):  # every round: a compaction falls inside some
            assert V.path_codes_of(i).tolist() == list(last[vid].codes)
            lo, hi = V["path_lo"][i], V["path_hi"][i]
            assert V.path_starts[lo:hi].tolist() == list(last[vid].starts)
            assert V["path_end"][i] == last[vid].end
    assert V.path_codes.shape[0] <= max(PATH_STORE, 4 * 5 * len(V))  # compacted, not grown
    row = V.row("v10")
    V.remove("v10")
    V.add("v10", **row)
    assert V.path_codes_of(V.slot["v10"]) is None
