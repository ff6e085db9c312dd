"""2D-IIDM through the plugin in small cities, against SUMO's own IDM on the same files.

The scenarios are built once per session by `sumo_iidm.sumo.citynets` (a priority and a
right-before-left grid, a roundabout, a zipper merge, a signalised arterial with turns and a
30 km/h zone, a random city). Each runs twice at seed 1, at 0.1 s with the ballistic update
and junction collisions checked (`plugin.sumocfg` sets all three, as for any user config):
- "plugin": `--vtype private=2d-iidm`, every member of the distribution driven by 2D-IIDM;
- "idm": the same config with the members' carFollowModel="IDM" and 2D-IIDM's parameters
  mapped as `compare --match-params` maps them (`plugin.compare.matched_attributes`: accel
  0.8, decel 1.5, tau 1.2 s (the mean drawn time gap), minGap 2 m, delta 4), run by SUMO.

Measured at seed 1 (plugin / IDM); where a claim does not hold the test is a strict xfail
that says why (`_MORE`, `_CITY_MORE` below):

| scenario      | collisions | teleports | emergency brakings | arrivals  |
|---------------|------------|-----------|--------------------|-----------|
| grid_priority | 0 / 0      | 0 / 0     | 0 / 0              | 162 / 144 |
| grid_rbl      | 0 / 0      | 0 / 0     | 0 / 20             | 151 / 124 |
| roundabout    | 0 / 0      | 0 / 0     | 0 / 0              | 163 / 162 |
| zipper        | 0 / 0      | 0 / 0     | 0 / 1              | 89 / 120  |
| arterial      | 0 / 0      | 0 / 0     | 0 / 3              | 106 / 105 |
| city          | 0 / 0      | 0 / 0     | 0 / 0              | 164 / 150 |

Over seeds 1-5 (scratch; sums, plugin / IDM): emergency brakings city 1 / 5, zipper 2 / 3,
arterial 0 / 12, grid_rbl 0 / 58; collisions: the city's 1 at seed 3 (a junction, SAFE mode,
SUMO's junction model let a bus and a controlled car in together; IDM none), none elsewhere.
The zipper breaks down at seed 1 only (its own test below).

Since controlled vehicles beside a strategic merger fall back behind it (merging.py), the
city at seed 1 has no emergency braking (car125's, SUMO's own in SAFE mode, is gone; it
was a strict xfail) and delivers 164 (154 before). Over seeds 1-5 with the CLI (sums,
before -> after): collisions 3 -> 1, teleports 3 -> 1, SUMO's emergency brakings 3 -> 2,
arrivals 711 -> 720; the other five scenarios unchanged.
"""

import itertools
import math
import xml.etree.ElementTree as ET
from collections import defaultdict, deque
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

from sumo_iidm.models import parameters
from sumo_iidm.plugin import compare, sumocfg
from sumo_iidm.plugin.assign import Choice
from sumo_iidm.sumo import citynets

# The members keep SUMO's minGap of 2.5 m: the plugin warns that it differs from d0.
pytestmark = pytest.mark.filterwarnings("ignore:vType .* minGap:UserWarning")

SEED = 1
DT = 0.1
SMALL = ("grid_priority", "grid_rbl", "roundabout", "zipper", "arterial")
ALL = (*SMALL, "city")
LIGHTS = {"arterial", "city"}  # the scenarios with traffic lights

# ---- the scenarios and their runs: session fixtures in conftest.py (cities, runs, run_dirs) ----


def scenarios(names, slow=("grid_priority", "grid_rbl", "roundabout", "arterial", "city"),
              marks=None):  # fmt: skip
    """pytest params: the costly scenarios marked slow, known defects as strict xfails."""
    out = []
    for name in names:
        m = [pytest.mark.slow] if name in slow else []
        m += (marks or {}).get(name, [])
        out.append(pytest.param(name, marks=m, id=name))
    return out


# ---- the scenarios themselves ------------------------------------------------------------------------


@pytest.mark.parametrize("name", scenarios(ALL))
def test_the_scenarios_are_laid_out_as_real_ones_are(cities, name):
    """A vTypeDistribution "private" of three members that differ in length, accel and
    speedFactor, with SUMO's default minGap (2.5 m: none names one); E1 loops with 60 s
    periods; a config without step length or update rule."""
    city = cities(name)
    root = ET.parse(city.types).getroot()
    dist = root.find("vTypeDistribution[@id='private']")
    members = list(dist.iter("vType"))
    assert len(members) >= 2
    for attr in ("length", "accel", "speedFactor"):
        assert len({m.get(attr) for m in members}) == len(members), attr
    assert all(m.get("minGap") is None for m in members)
    loops = list(ET.parse(city.detectors).getroot().iter("inductionLoop"))
    assert {e.get("id") for e in loops} == set(city.detector_ids) and loops
    assert {float(e.get("period")) for e in loops} == {60.0}
    opts = sumocfg.options(ET.parse(city.config).getroot())
    assert not {"step-length", "step-method.ballistic"} & set(opts)
    assert set(opts["route-files"].split(",")) == {p.name for p in city.routes}


def test_a_seed_gives_the_same_bytes_and_another_seed_another_city(tmp_path):
    """netgenerate --seed and randomTrips --seed; the tools' dated headers are dropped."""
    a = citynets.build("city", tmp_path / "a", seed=3)
    b = citynets.build("city", tmp_path / "b", seed=3)
    c = citynets.build("city", tmp_path / "c", seed=4)
    for x, y in ((a.net, b.net), *zip(a.routes, b.routes, strict=True), (a.config, b.config)):
        assert x.read_bytes() == y.read_bytes(), x.name
    assert a.net.read_bytes() != c.net.read_bytes()
    assert a.routes[0].read_bytes() != c.routes[0].read_bytes()
    assert a.buses > 0 and a.vehicles > 200


@pytest.mark.parametrize("bad, words", [
    ({"name": "nosuch"}, "unknown city scenario"),
    ({"name": "zipper", "size": "city"}, "size 'city'"),
    ({"name": "zipper", "seed": -1}, "non-negative"),
], ids=["name", "size", "seed"])  # fmt: skip
def test_a_bad_scenario_request_names_the_problem(tmp_path, bad, words):
    from sumo_iidm.errors import InputError

    args = {"name": "zipper", "seed": 1, "size": "test", **bad}
    with pytest.raises(InputError, match=words):
        citynets.build(args["name"], tmp_path, seed=args["seed"], size=args["size"])


# What does not hold, and why (strict: a change that makes one hold must update it).
_MORE = pytest.mark.xfail(strict=True, reason=(
    "at unsignalised junctions the plugin delivers more than SUMO's IDM with the mapped "
    "parameters (seeds 1-5, sums: grid_priority 789 against 706, grid_rbl 751 against 633; "
    "re-measured on a568b3e with each network built at its seed: 800 against 721, 763 against "
    "605). It is the coupling's, not 2D-IIDM's: the package's IDM at the same parameters "
    "through the plugin delivers 786 and 757 (test_the_arrivals_above_sumos_idm_are_the_"
    "couplings_not_the_models). Part of it (most on the priority grid) is the decel SUMO plans "
    "junction stops with (the members' 4.5 against the mapped 1.5): `--plan-decel b` brings "
    "the grids to 738 and 710 (+2.4 % and +17 %), but SUMO's safe speed then overrides a "
    "quarter of the controlled vehicle-steps and the zipper loses 9 % of its arrivals "
    "(README, known limitations). "
    "Whether b becomes the default is a decision left open"))  # fmt: skip

_CITY_MORE = pytest.mark.xfail(strict=True, reason=(
    "the small random city at seed 1 delivers 164 against SUMO's IDM's 150 (+9.3 %) since "
    "controlled vehicles beside a strategic merger fall back behind it (merging.py): 154 "
    "before, 166 before any yield to strategic mergers. Its priority junctions add what "
    "_MORE says of the grids; over seeds 1-5 the plugin delivers 720 (711 before)"))  # fmt: skip


# ---- safety against SUMO's IDM ---------------------------------------------------------------------


@pytest.mark.parametrize("name", scenarios(ALL))
def test_no_more_collisions_on_lanes_or_in_junctions_than_sumos_idm(runs, name):
    """Measured at seed 1: 0 and 0 in every scenario, on lanes and in junctions. Margin 0."""
    mine, idm = runs(name, "plugin")["collisions"], runs(name, "idm")["collisions"]
    assert mine["on_lanes"] <= idm["on_lanes"], (mine, idm)
    assert mine["in_junctions"] <= idm["in_junctions"], (mine, idm)
    assert mine["controlled_rear_ends"] == 0, mine


@pytest.mark.parametrize("name", scenarios(ALL))
def test_no_more_teleports_than_sumos_idm(runs, name):
    """Measured at seed 1: 0 and 0 in every scenario. Margin 0."""
    mine, idm = runs(name, "plugin"), runs(name, "idm")
    assert mine["teleports"]["all"] <= idm["teleports"]["all"], (mine["teleports"], idm)


@pytest.mark.parametrize("name", scenarios(ALL))
def test_no_more_emergency_brakings_than_sumos_idm(runs, name):
    """SUMO's own count (statistic-output), all vehicles; SUMO counts the controlled ones
    too (at emergencyDecel, where the plugin caps the model's braking). Measured at seed 1
    (plugin / IDM): grid_priority 0 / 0, grid_rbl 0 / 20, roundabout 0 / 0, zipper 0 / 1,
    arterial 0 / 3, city 0 / 0 (1 / 0 before vehicles beside a strategic merger fell back
    behind it). Margin 0."""
    mine = compare.outcome(runs(name, "plugin"))["emergency_brakings"]
    idm = compare.outcome(runs(name, "idm"))["emergency_brakings"]
    assert mine <= idm, (mine, idm)


# ---- throughput ------------------------------------------------------------------------------------

# IDM's own spread of arrivals over seeds 1-3 (relative standard deviation): grid_priority 2.6 %,
# grid_rbl 6.7 %, roundabout 2.7 %, arterial 0 %, city 5.4 %. Two runs at one seed differ by
# both spreads: "a few percent" is 5 % here.
ARRIVALS_TOL = 0.05
# The zipper's merge can break down under 2D-IIDM (below): its arrivals are a distribution.
FLOWING = tuple(n for n in ALL if n != "zipper")


@pytest.mark.parametrize("name", scenarios(FLOWING))
def test_arrivals_are_no_fewer_than_sumos_idm(runs, name):
    """Nothing jams or is held back: at seed 1 the plugin delivered 109 (arterial) to 169
    (roundabout) vehicles, +3 % to +23 % against SUMO's IDM."""
    mine = compare.arrivals(runs(name, "plugin"))
    idm = compare.arrivals(runs(name, "idm"))
    assert mine >= (1.0 - ARRIVALS_TOL) * idm, (mine, idm)


@pytest.mark.parametrize("name", scenarios(FLOWING, marks={
    "grid_priority": [_MORE], "grid_rbl": [_MORE], "city": [_CITY_MORE]}))  # fmt: skip
def test_arrivals_are_within_a_few_percent_of_sumos_idm(runs, name):
    """Seed 1: roundabout 163 / 162 (+0.6 %), arterial 106 / 105 (+1.0 %); city 164 / 150
    (`_CITY_MORE`)."""
    mine = compare.arrivals(runs(name, "plugin"))
    idm = compare.arrivals(runs(name, "idm"))
    assert abs(mine - idm) <= ARRIVALS_TOL * idm, (mine, idm)


@pytest.mark.parametrize("name", scenarios(("grid_priority", "grid_rbl")))
def test_the_arrivals_above_sumos_idm_are_the_couplings_not_the_models(runs, name):
    """`_MORE`'s excess at unsignalised junctions comes with the plugin, whichever model it
    drives: the package's own IDM at SUMO's mapped IDM's parameters (T = tau = 1.2 s)
    through the plugin delivers within 5 % of 2D-IIDM through it, and more than 5 % above
    SUMO's IDM. Seeds 1-5, summed (2D-IIDM / the plugin's IDM / SUMO's IDM):
    grid_priority 789 / 786 / 706, grid_rbl 751 / 757 / 633; seed 1: 162 / 164 / 144 and
    151 / 155 / 124."""
    mine = compare.arrivals(runs(name, "plugin"))
    same = compare.arrivals(runs(name, "plugin_idm"))
    idm = compare.arrivals(runs(name, "idm"))
    assert abs(mine - same) <= ARRIVALS_TOL * same, (mine, same)
    assert same > (1.0 + ARRIVALS_TOL) * idm, (same, idm)


@pytest.mark.slow
def test_the_zipper_merge_breaks_down_under_2d_iidm_only_with_a_probability(tmp_path, run_city):
    """At 2 x 650 veh/h into one lane the zipper flows at the demand under SUMO's IDM in
    every seed, while under 2D-IIDM the merge can break down into a queue that crawls
    through it at 1-3 m/s and discharges about 950 veh/h (a stochastic model's breakdown at
    a bottleneck, which a deterministic one at this demand does not show). Measured over
    seeds 1-5 (plugin / IDM arrivals): 89/120, 120/119, 120/119, 120/119, 121/121. Asserted:
    IDM within 5 % of its own median in 5 of 5 seeds, the plugin within 5 % of IDM in at
    least 3 of 5 (measured 4: P(3 or more breakdowns) = 0.06 at the measured 1 in 5), and
    no seed where the plugin delivers more than 5 % above IDM."""
    mine, idm = [], []
    for seed in range(1, 6):
        city = citynets.build("zipper", tmp_path / f"net{seed}", seed=seed)
        mine.append(compare.arrivals(run_city(city, "plugin", tmp_path / f"p{seed}", seed)))
        idm.append(compare.arrivals(run_city(city, "idm", tmp_path / f"i{seed}", seed)))
    ref = float(np.median(idm))
    assert all(abs(x - ref) <= ARRIVALS_TOL * ref for x in idm), idm
    flowing = [abs(m - i) <= ARRIVALS_TOL * i for m, i in zip(mine, idm, strict=True)]
    assert sum(flowing) >= 3, (mine, idm)
    assert all(m <= (1 + ARRIVALS_TOL) * i for m, i in zip(mine, idm, strict=True)), (mine, idm)


# ---- overrides by cause ----------------------------------------------------------------------------


@pytest.mark.parametrize("name", scenarios(ALL))
def test_sumo_overrides_the_model_only_for_the_causes_the_scenario_has(runs, name):
    """Every scenario has junctions with foes: SUMO overrides the model there ('junction').
    Lights only where there are lights; 'other' (an override in FREE mode) never. Measured
    at seed 1: junction 1,103 (arterial) to 23,357 (city) vehicle-steps, light 143 and 219
    (arterial, city), speed_limit 0-6, leader 0, other 0 (1 in grid_priority and the city
    while the step's SAFE flags were a view of the per-slot column, which moves rows when a
    vehicle leaves)."""
    s = runs(name, "plugin")
    by = s["overridden_by_cause"]
    assert set(by) == {"leader", "junction", "light", "speed_limit", "other"}
    assert sum(by.values()) == s["overridden_speeds"]
    assert by["junction"] + by["light"] > 0, by
    if name not in LIGHTS:
        assert by["light"] == 0, by
    assert by["other"] == 0, by
    # SAFE mode is where SUMO gets a say: every override happened in one of its steps.
    assert s["safe_mode_steps"] >= s["overridden_speeds"] - by["other"]


# ---- what a real scenario brings ---------------------------------------------------------------------


def test_a_config_without_a_step_length_runs_at_the_models_step(runs, cities, run_dirs):
    """The scenarios' configs name no step length (SUMO's default 1 s) and no update rule:
    the run gets 0.1 s and the ballistic update, each with a warning."""
    city = cities("zipper")
    opts = sumocfg.options(ET.parse(city.config).getroot())
    assert "step-length" not in opts and "step-method.ballistic" not in opts
    s = runs("zipper", "plugin")
    assert s["complete"]
    assert any("names no step-length" in w for w in s["warnings"])
    assert any("ballistic update is set" in w for w in s["warnings"])
    # 400 s at 0.1 s; at SUMO's 1 s default it would be 400 steps.
    assert s["steps"] == round(city.end_s / DT)
    resolved = sumocfg.options(ET.parse(run_dirs("zipper", "plugin") / "run.sumocfg").getroot())
    assert float(resolved["step-length"]) == DT
    assert resolved["step-method.ballistic"] == "true"


def test_a_distribution_name_drives_all_its_members(runs, cities):
    """`--vtype private=2d-iidm` names the vTypeDistribution: each of its three member vTypes
    is driven, and every private car (all of the zipper's vehicles) is controlled."""
    s = runs("zipper", "plugin")
    members = {m[0] for m in citynets.PRIVATE_MEMBERS}
    per = s["controlled_per_vtype"]
    assert set(per) == members and all(n > 0 for n in per.values()), per
    assert sum(per.values()) == s["controlled_vehicles"] == s["sumo_statistics"]["vehicles_inserted"]


# ---- a TraCI loop around the Plugin: leaders, red lights, speed limits ahead --------------------


@dataclass
class Trace:
    """What one run read back from SUMO each step, around the Plugin."""

    counts: dict = field(default_factory=dict)
    # every controlled vehicle-step with a leader SUMO's getLeader sees within the look-ahead
    leader_checks: int = 0
    # SUMO's leader, not the plugin's, by where it was: on the second internal lane of a
    # turn, or with its rear on the follower's own lane (its front beyond)
    second_part: list = field(default_factory=list)
    second_part_checks: int = 0
    partial: list = field(default_factory=list)
    partial_checks: int = 0
    other_leader: list = field(default_factory=list)  # others, the follower in SAFE mode
    other_in_free: list = field(default_factory=list)  # others, the follower in FREE mode
    gap_mismatch: list = field(default_factory=list)  # same leader, gap off by > 1e-6 m
    crossings: int = 0  # stop lines of lights passed
    red_runs: list = field(default_factory=list)  # passed on red, could have stopped
    entries: list = field(default_factory=list)  # Entry records (lower limits ahead)


@dataclass(frozen=True)
class Entry:
    """A controlled vehicle entering a lane with a lower limit than the one it left."""

    vehicle: str
    t: float
    lane: str
    limit: float  # m/s, the new lane's
    max_decel: float  # m/s^2, the largest over the 8 s before the entry and 1 s after, of
    # the steps that began free: no leader within FOLLOW_S seconds + FOLLOW_M, no light
    # to stop for (where the model brakes for those, the limit is not what it brakes for)
    decel: float  # the vType's
    free_steps: int  # steps of the window that began free
    speed: float  # m/s on entering
    allowed: float  # m/s: the new lane's limit x the vehicle's speedFactor (getAllowedSpeed)


WINDOW_BEFORE, WINDOW_AFTER = 80, 10  # steps
SAFE = 25  # the plugin's speed mode near junctions with foes
GAP_TOL = 0.01  # m: SUMO reports internal lanes' lengths to the centimetre in getLinks
FOLLOW_S, FOLLOW_M = 3.0, 10.0  # a leader closer than v * 3 s + 10 m may be braked for


def trace(city, out: Path, end: float | None = None, check_leaders=True) -> Trace:
    import libsumo

    from sumo_iidm.plugin import Plugin
    from sumo_iidm.sumo.tools import sumo_binary

    res = sumocfg.resolve(sumocfg.Request(str(city.config), out,
                                          mapping={"private": Choice("2d-iidm")}, seed=SEED,
                                          redirect=True, end=end))  # fmt: skip
    libsumo.start([sumo_binary(False), "-c", str(res.config), "--no-warnings", "true"])
    tr = Trace()
    try:
        plugin = Plugin(libsumo, seed=SEED, vtypes={"private": "2d-iidm"},
                        distributions=res.distributions)  # fmt: skip
        V, lane_api = libsumo.vehicle, libsumo.lane
        # The second internal lane of a turn that waits at an internal junction -> the
        # first one (whose link leads through it).
        second = {k[4]: ln for ln in lane_api.getIDList() if ln.startswith(":")
                  for k in lane_api.getLinks(ln) if k[4]}  # fmt: skip
        vias = {}
        limit = {}
        length = {}

        def lim(ln):
            if ln not in limit:
                limit[ln] = lane_api.getMaxSpeed(ln)
            return limit[ln]

        def lane_length(ln):
            if ln not in length:
                length[ln] = lane_api.getLength(ln)
            return length[ln]

        approach = {}  # vehicle -> (tls, link, lane, state, could stop at red's onset)
        history = defaultdict(lambda: deque(maxlen=WINDOW_BEFORE + WINDOW_AFTER + 2))
        pending = []  # (vehicle, step of entry, lane, limit)
        last_lane = {}
        entered = {}
        step = 0
        t_end = res.end
        while libsumo.simulation.getMinExpectedNumber() > 0 and (
            libsumo.simulation.getTime() < t_end - 1e-9
        ):
            libsumo.simulationStep()
            plugin.step()
            step += 1
            rec = plugin.last
            if rec is None:
                continue
            for k, vid in enumerate(rec.ids):
                lane = V.getLaneID(vid)
                v = float(rec.v[k])
                ld = V.getLeader(vid, FOLLOW_S * v + FOLLOW_M)
                free = not (ld and ld[0]) and not np.isfinite(rec.light_gap[k])
                history[vid].append((step, v, free))
                if check_leaders:
                    if lane not in vias:  # the lanes a vehicle enters from `lane`
                        vias[lane] = ({k[4] for k in lane_api.getLinks(lane)}
                                      | {k[0] for k in lane_api.getLinks(lane)} | {lane})  # fmt: skip
                    _check_leader(tr, V, vid, lane, rec, k, second, vias[lane], lane_length,
                                  plugin)  # fmt: skip
                _check_light(tr, V, vid, lane, v, approach)
                before = last_lane.get(vid)
                if before is not None and lane != before and lim(lane) < lim(before) - 1e-9:
                    pending.append((vid, step, lane, lim(lane)))
                    entered[vid] = (V.getDecel(vid), v, V.getAllowedSpeed(vid))
                last_lane[vid] = lane
            still = []
            for vid, at, lane, lane_limit in pending:
                if step < at + WINDOW_AFTER and vid in plugin.V:
                    still.append((vid, at, lane, lane_limit))
                    continue
                window = [h for h in history[vid] if at - WINDOW_BEFORE <= h[0] <= at + WINDOW_AFTER]
                steps = [(a[1] - b[1]) / DT for a, b in itertools.pairwise(window)
                         if a[2] and b[0] == a[0] + 1]  # fmt: skip
                tr.entries.append(Entry(vid, at * DT, lane, lane_limit, max(steps, default=0.0),
                                        entered[vid][0], len(steps), *entered[vid][1:]))  # fmt: skip
            pending = still
        tr.counts = plugin.counts.summary()
        plugin.detach()
    finally:
        libsumo.close()
    return tr


def _check_leader(tr, V, vid, lane, rec, k, second, vias, lane_length, plugin):
    got = V.getLeader(vid, plugin.options.lookahead)
    if not got or not got[0]:
        return
    lid, gap = got
    gap += float(rec.min_gap[k])  # getLeader's gap excludes the follower's minGap
    if gap > plugin.options.lookahead:
        return
    tr.leader_checks += 1
    mine = rec.leaders[k]
    t = round(rec.step * DT, 1)
    leader_lane = V.getLaneID(lid)
    where = None
    if leader_lane in vias and leader_lane != lane and gap < lane_length(lane) - V.getLanePosition(vid):
        tr.partial_checks += 1  # its front on the way out of this lane, its rear still on it
        where = tr.partial
    elif second.get(leader_lane) in vias and second[leader_lane] in {
            k[4] for k in V.getNextLinks(vid)[:2]}:
        # on the second internal lane of the follower's own way through the junction (a
        # leader there on another turn from the same lane is a foe: right of way, SUMO's)
        tr.second_part_checks += 1
        where = tr.second_part
    if mine != lid:
        if where is None:
            # A foe on a lane that merges with the follower's path: right of way is SUMO's,
            # in SAFE mode, wherever the plugin does not follow it.
            where = tr.other_leader if V.getSpeedMode(vid) == SAFE else tr.other_in_free
        where.append((t, vid, lid, mine, round(gap, 2)))
    elif abs(float(rec.leader_gap[k]) - gap) > GAP_TOL:
        tr.gap_mismatch.append((t, vid, lid, round(float(rec.leader_gap[k]) - gap, 3)))


def _check_light(tr, V, vid, lane, v, approach):
    """A light's stop line passed while the light showed red, where the vehicle could have
    stopped with its emergencyDecel when the red began (SUMO's own rule for its vehicles)."""
    nxt = V.getNextTLS(vid)
    ahead = nxt[0] if nxt else None
    prev = approach.get(vid)
    # A stop line is passed from a normal lane: a left turn's wait inside the junction has a
    # link of the same light of its own, which a vehicle inside may always leave by.
    # A lane change onto another lane of the edge (another link of the light) is not one.
    passed = (prev is not None and not prev[2].startswith(":")
              and lane.rsplit("_", 1)[0] != prev[2].rsplit("_", 1)[0])  # fmt: skip
    if passed and (ahead is None or ahead[:2] != prev[:2]):
        tr.crossings += 1
        if prev[3] in "rRu" and prev[4]:
            tr.red_runs.append((vid, prev[0], prev[1], prev[3]))
    if ahead is None:
        approach.pop(vid, None)
        return
    tls, link, dist, state = ahead
    red = state in "rRu"
    same = prev is not None and prev[:2] == (tls, link)
    if red and not (same and prev[3] in "rRu"):
        could = 0.5 * v * v <= V.getEmergencyDecel(vid) * dist  # the red begins (or is met)
    else:
        could = prev[4] if same else False
    approach[vid] = (tls, link, lane, state, could)


@pytest.fixture(scope="session")
def traces(cities, tmp_path_factory):
    root = tmp_path_factory.mktemp("city_traces")
    done = {}

    def get(name):
        if name not in done:
            done[name] = trace(cities(name), root / name)
        return done[name]

    return get


@pytest.mark.slow
def test_a_leader_on_the_second_internal_lane_of_a_turn_is_seen(traces):
    """SUMO's getLeader is the reference: where the leader is on the second internal lane of
    the follower's own turn (a left turn that waits at an internal junction), the plugin
    follows it too (a leader there on another turn from the same lane is a foe, SUMO's in SAFE
    mode). Measured on the arterial at seed 1: none missed; before `Ahead.via` followed an
    internal lane's via to the second internal lane, 462 of 548 vehicle-steps."""
    tr = traces("arterial")
    assert tr.second_part_checks > 100, tr.second_part_checks
    assert not tr.second_part, tr.second_part[:5]


@pytest.mark.slow
def test_gaps_to_leaders_are_the_distance_along_the_lanes(traces):
    """Where the plugin and getLeader name the same leader, the gaps agree to the centimetre
    (getLinks reports internal lanes to the centimetre). Measured on the arterial at seed
    1: 4,113 of 215,001 vehicle-steps off by -11.29 m or -13.14 m, the lengths of the
    junctions' second internal lanes, before `Ahead.via` put them on the path; none since."""
    tr = traces("arterial")
    assert tr.leader_checks > 10_000
    assert not tr.gap_mismatch, tr.gap_mismatch[:5]


@pytest.mark.slow
def test_a_vehicle_half_inside_a_junction_is_seen_by_the_one_behind(traces):
    """A leader whose rear is still on the follower's lane while its front has entered the
    junction is the follower's leader (SUMO's too). Measured on the arterial at seed 1:
    none missed; 975 of 4,227 vehicle-steps before the sensor put such vehicles on the lane
    they are leaving (`sense.Sensor._rears`)."""
    tr = traces("arterial")
    assert tr.partial_checks > 100, tr.partial_checks
    assert not tr.partial, tr.partial[:5]


@pytest.mark.slow
@pytest.mark.parametrize("name", ["arterial", "city"])
def test_no_controlled_vehicle_passes_a_red_light_it_could_stop_for(traces, name):
    """At each light's stop line, the state the vehicle last saw before it passed, and
    whether it could stop with its emergencyDecel when that red began (SUMO's own rule: a
    vehicle past that point drives on). Measured at seed 1: 249 stop lines passed on the
    arterial, 314 in the city, none on red."""
    tr = traces(name)
    assert tr.crossings > 100, tr.crossings
    assert tr.red_runs == [], tr.red_runs[:5]


@pytest.mark.slow
@pytest.mark.parametrize("name", ["arterial", "city"])
def test_turns_and_lower_limits_are_entered_braking_no_harder_than_decel(traces, name):
    """Every entry into a lane with a lower limit (a turn's internal lane, the arterial's
    30 km/h zone): over the 8 s before it and 1 s after, in the steps that began with no
    leader within 3 s + 10 m and no light to stop for, the deceleration read back from SUMO
    never exceeds the vType's decel. Measured at seed 1: arterial 104 entries, 43 with free
    steps, at most 4.5 m/s^2 (SUMO's own braking at decel, in SAFE mode, for turns at
    junctions with foes); city at most 4.5; before `constraints.ease_standing` car208's 4.87
    (a lane end that appeared 36 m ahead at 14.5 m/s when its leader changed lanes)."""
    tr = traces(name)
    free = [e for e in tr.entries if e.free_steps]
    assert len(free) >= 30, len(free)
    worst = max(free, key=lambda e: e.max_decel - e.decel)
    assert worst.max_decel <= worst.decel + 1e-6, worst


@pytest.mark.slow
def test_the_30_zone_is_reached_at_its_limit_braking_at_b(traces):
    """Into the arterial's 30 km/h zone, whose junction has no foes (FREE mode: the plugin
    alone brakes for it), a free vehicle arrives at its allowed speed (the limit times its
    speedFactor), braking at the model's b. Measured at seed 1: 21 free entries, at most
    1.507 m/s^2 (b = 1.5), none above the allowed speed."""
    tr = traces("arterial")
    zone = [e for e in tr.entries if e.free_steps and e.lane.startswith(("ZE_", ":Z_"))]
    assert len(zone) >= 15, len(zone)
    b = parameters("2d-iidm").b
    assert max(e.max_decel for e in zone) <= 1.05 * b, max(zone, key=lambda e: e.max_decel)
    over = [e for e in zone if e.speed > e.allowed + 1e-6]
    assert not over, over[:3]


# ---- a cut-in to a gap of 0 m ----------------------------------------------------------------------


def _bus_beside_a_car(cities, tmp_path, end: float, *options):
    """The zipper under the plugin to 60 s, a controlled car on `in_0` at over 5 m/s, and a
    bus (SUMO drives it) just inserted on `in_1`: (plugin, car). SUMO stays started."""
    import libsumo

    from sumo_iidm.plugin import Plugin
    from sumo_iidm.sumo.tools import sumo_binary

    city = cities("zipper")
    res = sumocfg.resolve(sumocfg.Request(str(city.config), tmp_path, seed=SEED, end=end,
                                          mapping={"private": Choice("2d-iidm")}))  # fmt: skip
    libsumo.start([sumo_binary(False), "-c", str(res.config), "--no-warnings", "true", *options])
    plugin = Plugin(libsumo, seed=SEED, vtypes={"private": "2d-iidm"})
    V = libsumo.vehicle
    while libsumo.simulation.getTime() < 60.0:
        libsumo.simulationStep()
        plugin.step()
    car = next(v for v in plugin.V.ids if V.getLaneID(v) == "in_0" and V.getSpeed(v) > 5.0
               and 100.0 < V.getLanePosition(v) < 300.0)  # fmt: skip
    libsumo.route.add("cut_in", ["in", "out"])
    V.add("cutter", "cut_in", typeID=citynets.BUS, departLane="1", departPos="0")
    libsumo.simulationStep()
    plugin.step()
    return plugin, car


def test_a_cut_in_to_zero_gap_brakes_at_emergency_decel_and_the_run_goes_on(cities, tmp_path):
    """Mid-run a bus (SUMO drives it, 1 m/s slower than its follower) is put onto the lane of
    a controlled car with its rear exactly at the car's front bumper: after SUMO's next
    step the gap is below 0 m, where the model's equations have no value. With SUMO's
    collision action 'warn' (the vehicles stay where they are) the car brakes at its
    emergencyDecel (9 m/s^2) in each step of overlap, the reaction is counted, no number
    goes non-finite, and the run continues to its end. Measured: 6 steps of overlap, the
    car from 12.46 to 7.06 m/s at 9 m/s^2 exactly, 47 zero-gap reactions in the run (the
    cars behind it met overlaps too), 3 collisions seen by SUMO."""
    import libsumo

    try:
        plugin, car = _bus_beside_a_car(cities, tmp_path, 120.0, "--collision.action", "warn")
        V = libsumo.vehicle
        assert "cutter" not in plugin.V  # a bus: SUMO's own model drives it
        V.setSpeedMode("cutter", 0)
        V.setSpeed("cutter", max(V.getSpeed(car) - 1.0, 0.0))
        V.moveTo("cutter", "in_0", V.getLanePosition(car) + V.getLength("cutter"))
        reactions = []  # (speed read at a gap <= 0, speed SUMO applied in the next step)
        reacting = None  # the speed read at a gap <= 0 in the last step
        gap_zero_steps = 0
        while libsumo.simulation.getMinExpectedNumber() > 0 and libsumo.simulation.getTime() < 120.0:
            libsumo.simulationStep()
            plugin.step()
            present = car in V.getIDList()
            if reacting is not None and present:
                reactions.append((reacting, V.getSpeed(car)))
            reacting = None
            rec = plugin.last
            assert np.isfinite(rec.v_next).all() and np.isfinite(rec.a).all()
            if not present or "cutter" not in V.getIDList():
                continue
            if V.getLaneID("cutter") != V.getLaneID(car):
                continue
            gap = V.getLanePosition("cutter") - V.getLength("cutter") - V.getLanePosition(car)
            if gap <= 0.0:  # as SUMO's positions give it, read after the step
                gap_zero_steps += 1
                reacting = V.getSpeed(car)
        counts = plugin.counts
        end = libsumo.simulation.getTime()
        plugin.detach()
    finally:
        libsumo.close()
    assert end == pytest.approx(120.0)  # the run went on to its end
    assert gap_zero_steps >= 1 and counts.zero_gap_reactions >= gap_zero_steps
    emergency = 9.0  # SUMO's default emergencyDecel of the members (none sets its own)
    assert reactions
    for v, v_next in reactions:
        assert v_next == pytest.approx(max(v - emergency * DT, 0.0), abs=1e-9), (v, v_next)
    assert counts.collisions >= 1  # SUMO saw the overlap (and, with 'warn', left it)


@pytest.mark.parametrize("faster", [True, False], ids=["faster", "slower"])
def test_a_car_cut_in_close_in_front_is_braked_for_at_decel_only_while_it_draws_away(
    cities, tmp_path, faster
):
    """Mid-run a bus (SUMO drives it at a constant speed) is put 2 m in front of a controlled
    car, 1 m/s faster or 2 m/s slower than it. Eq. (4) at 2 m asks for more than the car's
    decel in both cases. Behind the faster bus, whose gap grows, the car brakes at
    decel and the relief is counted (constraints.relieve_cut_ins); behind the slower one
    the model's own braking holds, up to emergencyDecel, with no relief for it."""
    import libsumo

    try:
        plugin, car = _bus_beside_a_car(cities, tmp_path, 80.0)
        V = libsumo.vehicle
        V.setSpeedMode("cutter", 0)
        V.setSpeed("cutter", V.getSpeed(car) + (1.0 if faster else -2.0))
        V.moveTo("cutter", "in_0", V.getLanePosition(car) + 2.0 + V.getLength("cutter"))
        before = plugin.counts.cut_in_relief
        decel = V.getDecel(car)
        speeds = []
        for _ in range(20):
            libsumo.simulationStep()
            plugin.step()
            speeds.append(V.getSpeed(car))
        relief = plugin.counts.cut_in_relief - before
        plugin.detach()
    finally:
        libsumo.close()
    braking = -np.diff(speeds).min() / DT
    if faster:
        assert relief >= 1 and braking <= decel + 1e-6, (relief, braking, decel)
    else:
        assert braking > decel + 1.0, (relief, braking, decel)


# ---- penetration shares ------------------------------------------------------------------------------


def _controlled_ids(city, out: Path, share: float, seed: int, end: float) -> tuple[set, set]:
    """(controlled vehicle ids, all private vehicle ids) of a run with `private` at `share`."""
    import libsumo

    from sumo_iidm.plugin import Plugin
    from sumo_iidm.sumo.tools import sumo_binary

    out.mkdir()
    res = sumocfg.resolve(sumocfg.Request(str(city.config), out, seed=seed, end=end,
                                          mapping={"private": Choice("2d-iidm", share)}))  # fmt: skip
    libsumo.start([sumo_binary(False), "-c", str(res.config), "--no-warnings", "true"])
    controlled, private = set(), set()
    members = {m[0] for m in citynets.PRIVATE_MEMBERS}
    try:
        plugin = Plugin(libsumo, seed=seed, vtypes={"private": f"2d-iidm:{share}"})
        while libsumo.simulation.getTime() < end - 1e-9:
            libsumo.simulationStep()
            plugin.step()
            controlled.update(plugin.V.ids)
            # The plugin's setMinGap and setTau give a controlled vehicle a vType of its own,
            # TYPE@VEHICLE.
            private.update(v for v in libsumo.simulation.getDepartedIDList()
                           if libsumo.vehicle.getTypeID(v).split("@")[0] in members)  # fmt: skip
        plugin.detach()
    finally:
        libsumo.close()
    return controlled, private


def test_a_share_drives_that_fraction_reproducibly_and_nested(cities, tmp_path):
    """`private=2d-iidm:0.3`: each private car is driven when a hash of (seed, vehicle id)
    falls below 0.3. Over the roundabout's first 250 s (172 private cars depart) the share
    driven lies within 3.3 binomial standard deviations of 0.3 (p < 0.001 outside); the
    same seed picks the same cars; the cars picked at 0.3 are among those picked at 0.6.
    Measured at seed 7: 59 and 104 of 172 at 0.3 and 0.6 (bounds 52 +- 20, 103 +- 21)."""
    city = cities("roundabout")
    a, private = _controlled_ids(city, tmp_path / "a", 0.3, 7, 250.0)
    b, _ = _controlled_ids(city, tmp_path / "b", 0.3, 7, 250.0)
    c, _ = _controlled_ids(city, tmp_path / "c", 0.6, 7, 250.0)
    n = len(private)
    assert n >= 150
    for share, chosen in ((0.3, a), (0.6, c)):
        sd = math.sqrt(n * share * (1 - share))
        assert abs(len(chosen) - share * n) <= 3.3 * sd, (share, len(chosen), n)
    assert a == b  # reproducible
    assert a < c  # nested, and 0.6 drives more
    assert a <= private
