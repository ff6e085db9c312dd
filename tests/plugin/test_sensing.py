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

import pytest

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
