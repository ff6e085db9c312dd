"""Two features of real city scenarios, against SUMO's IDM on the same files at seed 1:
pedestrians on zebra crossings at lights, and SUMO's sublane model.

Pedestrians (`citynets` "crossings": the 4 x 4 grid with a light at every junction,
sidewalks, a crossing on every arm, 200 cars and 400 walks). At seed 1 (plugin / SUMO's IDM):
0 / 0 collisions with pedestrians, emergency brakings 0 / 5, arrivals 119 / 118, 118 / 118
pedestrians arrived. Over seeds 1-10 (plugin / IDM / SUMO's Krauss, `compare --seeds 1-10`):
collisions with pedestrians 1 / 6 / 2, all collisions 1 / 7 / 10, teleports 0 / 1 / 8,
emergency brakings 1 / 47 / 5, arrivals 1218 / 1161 / 1203. The plugin's one, at seed 8, is
SUMO's junction model: a car waiting inside the junction to turn left, in SAFE mode, was let
go by SUMO's safe speed as a pedestrian stepped onto the crossing (the model asked for
+0.8 m/s^2 throughout).

The sublane model (`processing/lateral-resolution` 0.8 m in the scenario's config; SUMO's
IDM runs the same config). Before the plugin capped the model with SUMO's safe speed on every
lane under it, and relieved braking behind leaders that drift in across the lane border,
seeds 1-5 of the arterial had 15 collisions and 15 teleports (IDM 0 and 0) and the small
city 4 emergency brakings at seeds 1-2 (IDM 0). After: 0 collisions and 0 emergency brakings
on the arterial over seeds 1-5 (IDM 0 and 14), and 0 and 0 in the city at seed 1 (its only
collision over seeds 1-5 is seed 3's junction collision without sublanes too,
test_city.py's docstring). The sums over seeds 1-5 of all six scenarios are in the README.
"""

import xml.etree.ElementTree as ET

import pytest

from sumo_iidm.plugin import compare

# The members keep SUMO's minGap of 2.5 m: the plugin warns that it differs from d0.
pytestmark = pytest.mark.filterwarnings("ignore:vType .* minGap:UserWarning")


def _walked(run_dir) -> int:
    """Pedestrians that arrived by the run's end (SUMO's statistic output)."""
    persons = ET.parse(run_dir / "statistics.xml").getroot().find("persons")
    return int(persons.get("loaded")) - int(persons.get("running"))


# ---- pedestrians at lights ---------------------------------------------------------------------


def test_pedestrians_walk_across_the_crossings_of_the_scenario(cities):
    """The claims below would be empty without pedestrians on the crossings: the walks'
    routes use at least two streets, so they cross at a junction."""
    city = cities("crossings")
    assert city.persons == 400
    net = ET.parse(city.net).getroot()
    crossings = [e for e in net.iter("edge") if e.get("function") == "crossing"]
    assert len(crossings) >= 16 * 4 - 8  # a crossing on (nearly) every arm of every light
    walks = ET.parse(city.routes[-1]).getroot()
    assert sum(len(w.get("edges").split()) >= 2 for w in walks.iter("walk")) >= 300


def test_controlled_cars_hit_no_pedestrian_at_lit_crossings(runs, run_dirs):
    """0 collisions with pedestrians at seed 1 (SUMO's IDM 0; over seeds 1-10 the plugin 1,
    SUMO's IDM 6), none of any other kind, and the pedestrians arrive as under SUMO's IDM
    (118 / 118): the controlled cars do not block the crossings."""
    mine, idm = runs("crossings", "plugin"), runs("crossings", "idm")
    assert mine["collisions"]["with_persons"] == 0, mine["collisions"]
    assert mine["collisions"]["events"] <= idm["collisions"]["events"], mine["collisions"]
    assert mine["teleports"]["all"] <= idm["teleports"]["all"]
    walked = {kind: _walked(run_dirs("crossings", kind)) for kind in ("plugin", "idm")}
    assert walked["plugin"] >= 50, walked  # measured 118
    assert walked["plugin"] >= 0.95 * walked["idm"], walked


def test_lit_crossings_cost_no_more_emergency_brakings_or_arrivals_than_sumos_idm(runs):
    """Seed 1, plugin / IDM: emergency brakings 0 / 5, arrivals 119 / 118."""
    mine = compare.outcome(runs("crossings", "plugin"))
    idm = compare.outcome(runs("crossings", "idm"))
    assert mine["emergency_brakings"] <= idm["emergency_brakings"], (mine, idm)
    assert mine["arrivals"] >= 0.95 * idm["arrivals"], (mine, idm)
    # SUMO's safe speed held the cars for the lights (and the pedestrians' green)
    assert runs("crossings", "plugin")["overridden_by_cause"]["light"] > 0


# ---- the sublane model --------------------------------------------------------------------------

SUBLANE = [pytest.param("arterial:sublane", id="arterial"),
           pytest.param("city:sublane", id="city", marks=pytest.mark.slow)]  # fmt: skip


@pytest.mark.parametrize("name", SUBLANE)
def test_with_sublanes_safe_speed_caps_the_model_on_every_lane(runs, name):
    """SUMO's safe speed sees the vehicles on every sublane a vehicle covers; getLeader
    reports a vehicle drifting across the lane border only once its centre crosses. Where
    SUMO's safe speed binds away from junctions with foes, summary.json counts a `leader`
    override (seed 1: arterial 99 vehicle-steps, city 4), near them a `junction` one."""
    s = runs(name, "plugin")
    assert s["right_of_way"] == "junctions" and s["right_of_way_applied"] == "everywhere"
    assert s["safe_mode_steps"] == s["controlled_vehicle_steps"] > 0
    by_cause = s["overridden_by_cause"]
    assert by_cause["leader"] > 0 and by_cause["junction"] > 0 and by_cause["other"] == 0


@pytest.mark.parametrize("name", SUBLANE)
def test_with_sublanes_no_more_collisions_or_teleports_than_sumos_idm(runs, name):
    """Seed 1, plugin / IDM: arterial 0 / 0 (4 / 0 before the safe speed on every lane),
    city 0 / 0 (1 / 0 before)."""
    mine, idm = runs(name, "plugin"), runs(name, "idm")
    assert mine["collisions"]["events"] <= idm["collisions"]["events"], mine["collisions"]
    assert mine["collisions"]["controlled_rear_ends"] == 0, mine["collisions"]
    assert mine["teleports"]["all"] <= idm["teleports"]["all"], mine["teleports"]


@pytest.mark.parametrize("name", SUBLANE)
def test_with_sublanes_the_model_never_asks_beyond_emergency_decel(runs, name):
    """Seed 1: the model's braking stayed within emergencyDecel (0 capped; 0 at each of seeds
    1-5 of the arterial), and SUMO counts no more emergency brakings than under its IDM
    (arterial 0 / 3, city 0 / 0)."""
    mine, idm = runs(name, "plugin"), runs(name, "idm")
    assert mine["braking_capped"] == 0, mine["braking_capped"]
    ours = compare.outcome(mine)["emergency_brakings"]
    assert ours <= compare.outcome(idm)["emergency_brakings"], ours


@pytest.mark.slow
def test_with_sublanes_junction_foes_are_not_taken_for_new_leaders(runs):
    """getLeader, which every vehicle asks with sublanes, also reports a vehicle on a merging
    or crossing internal lane; the sensor leaves those to SUMO. Each one taken would be a
    new leader, braked for at decel (the relief above). Reliefs in the small city, seeds 1-5:
    1, 12, 4, 0, 5; with such foes taken as leaders 36, 36, 26, 33, 18 (and 2 emergency
    brakings against 0). The threshold 15 lies between the two at every seed."""
    assert runs("city:sublane", "plugin")["cut_in_relief"] <= 15
