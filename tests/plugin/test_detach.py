"""Plugin.detach() mid-run hands the vehicles back to SUMO, as a user's own loop needs when it
drives part of a run with the model and the rest with SUMO's own (a warm-up, a switch-over).

On the priority grid at 0.1 s, with the distribution "private" driven wholly (its member
vTypes carry the model's settings) or for a share 0.5 (each controlled vehicle has a copy of
its vType), detached at 120 s while vehicles are in both modes: measured 20-30 controlled
vehicles on the road then, a third to a half of them in SAFE mode (each with a copy of its
vType for tau_safe).
"""

import pytest

from sumo_iidm.plugin import Plugin, sumocfg
from sumo_iidm.plugin.assign import Choice
from sumo_iidm.plugin.constraints import SUMO_SPEED_MODE
from sumo_iidm.sumo import citynets
from sumo_iidm.sumo.tools import sumo_binary

# The members keep SUMO's minGap of 2.5 m: the plugin warns that it differs from d0.
pytestmark = pytest.mark.filterwarnings("ignore:vType .* minGap:UserWarning")

DETACH_S = 120.0
AFTER_S = 30.0  # driven by SUMO alone after the detach
SPEED_FACTOR = 1.13  # set by the user on some vehicles (the members have speedDev 0.1)


def _values(vt, vtype):
    return (vt.getMinGap(vtype), vt.getTau(vtype), vt.getAccel(vtype),
            vt.getActionStepLength(vtype))  # fmt: skip


@pytest.mark.parametrize("share", [1.0, 0.5], ids=["whole", "share"])
def test_detach_hands_every_vehicle_and_vtype_back_to_sumo(cities, tmp_path, share):
    import libsumo

    city = cities("grid_priority")
    res = sumocfg.resolve(sumocfg.Request(str(city.config), tmp_path, seed=1,
                                          mapping={"private": Choice("2d-iidm", share)}))  # fmt: skip
    libsumo.start([sumo_binary(False), "-c", str(res.config), "--no-warnings", "true"])
    V, vt = libsumo.vehicle, libsumo.vehicletype
    members = [m[0] for m in citynets.PRIVATE_MEMBERS]
    try:
        before = {m: _values(vt, m) for m in members}
        plugin = Plugin(libsumo, seed=1, vtypes={"private": f"2d-iidm:{share}"})
        factors, types = {}, {}
        while libsumo.simulation.getTime() < DETACH_S - 1e-9:
            libsumo.simulationStep()
            for vid in libsumo.simulation.getDepartedIDList():
                types[vid] = V.getTypeID(vid)
                if len(types) % 3 == 0:
                    V.setSpeedFactor(vid, SPEED_FACTOR)
                factors[vid] = V.getSpeedFactor(vid)
            plugin.step()
        controlled = list(plugin.V.ids)
        safe = int(plugin.V["safe"][: len(controlled)].sum())
        copies = [vid for vid in controlled if "@" in V.getTypeID(vid)]
        assert len(controlled) >= 10 and safe >= 3 and copies, (len(controlled), safe)
        if share == 1.0:  # the members carry the model's settings while it drives them
            assert all(_values(vt, m) != before[m] for m in members)
        plugin.detach()
        assert not plugin.V.ids
        assert {m: _values(vt, m) for m in members} == before
        for vid in controlled:
            assert V.getSpeedMode(vid) == SUMO_SPEED_MODE, vid
            assert V.getTypeID(vid) == types[vid], vid  # its vType, no copy
            assert V.getSpeedFactor(vid) == factors[vid], vid
        # No commanded speed is left: each vehicle drives at SUMO's own speed from then on.
        end = DETACH_S + AFTER_S
        while libsumo.simulation.getTime() < end - 1e-9:
            libsumo.simulationStep()
            for vid in V.getIDList():
                assert V.getSpeed(vid) == V.getSpeedWithoutTraCI(vid), vid
        assert plugin.counts.controlled_vehicles > len(controlled)  # the plugin drove some
    finally:
        libsumo.close()


def test_detach_after_close_is_harmless(cities, tmp_path):
    """A loop that closes SUMO first and detaches after (as the README's once did) must not
    fail: there is nothing left to hand back."""
    import libsumo

    city = cities("grid_priority")
    res = sumocfg.resolve(sumocfg.Request(str(city.config), tmp_path, seed=1, end=20.0,
                                          mapping={"private": Choice("2d-iidm")}))  # fmt: skip
    libsumo.start([sumo_binary(False), "-c", str(res.config), "--no-warnings", "true"])
    plugin = Plugin(libsumo, seed=1, vtypes={"private": "2d-iidm"})
    plugin.attach()
    for _ in range(100):
        libsumo.simulationStep()
    assert plugin.V.ids
    libsumo.close()
    plugin.detach()
    assert plugin.getID() is None
