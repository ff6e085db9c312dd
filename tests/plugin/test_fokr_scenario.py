"""A scenario as users have them: SUMO's own fokr_bs_demo (the eclipse-sumo wheel's
tools/game), one hour at a signalised city intersection in Braunschweig: 2,325 vehicle
trips (cars, buses, trucks, vans, motorbikes) with observed departure lanes, positions and
speeds, 10 walks, SUMO's pedestrian insertion checks, a signal plan. Its files are read as
SUMO reads them: the vehicle trips are gzipped, the network too, the begin is "15:0:0"
(54,000 s), and the config names a 0.05 s step, run at 0.1 s with --override-step (the
plugin refused all three before). The cars (vType veh_car) are driven by 2D-IIDM, the rest
stay SUMO's.

Measured, seed 1, the first 1,000 s (plugin / SUMO's IDM with the mapped parameters): no
collisions or teleports in either; SUMO's emergency brakings 3 / 15; arrivals 837 / 811;
546 controlled cars; overrides by SUMO junction 3,003 and light 1,681 vehicle-steps.
"""

import pytest

from sumo_iidm.plugin import compare, run, sumocfg
from sumo_iidm.plugin.assign import Choice

# Its car vType keeps SUMO's minGap of 2.5 m: the plugin warns that it differs from d0.
pytestmark = pytest.mark.filterwarnings("ignore:vType .* minGap:UserWarning")

CARS = ("veh_car",)
END_S = 55000.0  # the first 1,000 s of its hour
SEED = 1


@pytest.fixture(scope="module")
def runs(game_dir, tmp_path_factory, run_sumo_idm):
    config = game_dir / "fokr_bs_demo.sumocfg"
    if not config.is_file():
        pytest.skip("this eclipse-sumo wheel ships no tools/game/fokr_bs_demo scenario")
    root = tmp_path_factory.mktemp("fokr_runs")
    mine = run.run(sumocfg.Request(str(config), root / "plugin", seed=SEED, end=END_S,
                                   mapping={t: Choice("2d-iidm") for t in CARS},
                                   redirect=True, override_step=True))  # fmt: skip
    idm = run_sumo_idm(config, CARS, root / "idm", SEED, END_S, override_step=True)
    return mine, idm


@pytest.mark.slow
def test_the_intersection_runs_as_safely_as_under_sumos_idm(runs):
    mine, idm = runs
    assert mine["complete"] and idm["complete"]
    assert mine["collisions"]["events"] == 0 and mine["teleports"]["all"] == 0
    ours = mine["sumo_statistics"]["emergencyBraking"]
    assert ours <= idm["sumo_statistics"]["emergencyBraking"], ours
    assert compare.arrivals(mine) >= 0.95 * compare.arrivals(idm)
    assert mine["controlled_vehicles"] > 500


@pytest.mark.slow
def test_sumo_holds_the_cars_at_its_lights_and_junction_and_nowhere_else(runs):
    """The lights and the junction's right of way are SUMO's: its safe speed binds there,
    and never where the plugin left a car in FREE mode."""
    mine, _ = runs
    cause = mine["overridden_by_cause"]
    assert cause["light"] > 100 and cause["junction"] > 100, cause
    assert cause["other"] == 0 and cause["leader"] == 0, cause
    assert any("step-length 0.05 s" in w for w in mine["warnings"])
