"""Where the controlled vehicles' SUMO settings live: on their vType, or on each vehicle.

A setting made on one vehicle (TraCI's vehicle.setTau, setMinGap, setAccel) gives it a copy of
its vType of its own, and SUMO's step over 5,000 vehicles that each had one took 1.3-1.45
times as long for the same instructions (README, benchmarks). So a vType that a model drives
wholly carries the settings itself (`plugin.vtype_settings`); a vehicle gets a type of
its own only while it is in SAFE mode near a junction (its tau there is the model's smallest
time gap), and takes its vType back when it leaves. A vType driven for a share of its
vehicles is left as it is, and each controlled vehicle carries its settings.

The network: the priority grid of `citynets` (one-lane streets, priority junctions), whose
junctions put vehicles into SAFE mode and out of it again.
"""

import dataclasses
import hashlib
import shutil
import xml.etree.ElementTree as ET

import pytest

from sumo_iidm.plugin.vtype_settings import MIN_GAP
from sumo_iidm.sumo import citynets

pytestmark = pytest.mark.filterwarnings("ignore:vType .* minGap:UserWarning")

USER_FACTOR = 1.17  # a speedFactor a user's own loop gives each departing vehicle


@pytest.fixture(scope="module")
def grid(tmp_path_factory):
    return citynets.build("grid_priority", tmp_path_factory.mktemp("grid"), seed=1)


def _args(city, end_s: float) -> list[str]:
    return ["-c", str(city.config), "--step-length", "0.1", "--step-method.ballistic", "true",
            "--collision.check-junctions", "true", "--seed", "1", "--end", repr(end_s)]  # fmt: skip


def _members_on_road(vehicle, members):
    """(vehicle id, its member vType) of the distribution's vehicles on the road (not the
    buses); a vehicle with a copy of its vType ("m@vid") counts as its member's."""
    for vid in vehicle.getIDList():
        m = vehicle.getTypeID(vid).split("@")[0]
        if m in members:
            yield vid, m


def test_a_wholly_driven_vtype_carries_the_settings_and_only_safe_vehicles_get_own_types(
    grid, sumo_simulation
):
    with sumo_simulation(_args(grid, 200.0), seed=1, vtypes={"private": "2d-iidm"}) as (
        api, plugin,
    ):  # fmt: skip
        V, vehicle = plugin.V, api.vehicle
        members = plugin.distributions["private"]
        group = V.groups[0]
        # No spread: a new type would then make SUMO draw each vehicle's speedFactor anew.
        for m in members:
            api.vehicletype.setSpeedDeviation(m, 0.0)
        was_safe: dict[str, bool] = {}
        safe_steps = back_to_free = free_checked = 0
        while api.simulation.getMinExpectedNumber() > 0 and api.simulation.getTime() < 200.0:
            api.simulationStep()
            for vid in api.simulation.getDepartedIDList():
                vehicle.setSpeedFactor(vid, USER_FACTOR)
            plugin.step()
            for i, vid in enumerate(V.ids):
                safe = bool(V["safe"][i])
                assert vehicle.getSpeedFactor(vid) == USER_FACTOR, vid
                if safe:
                    assert vehicle.getTau(vid) == group.tau_safe, vid
                    safe_steps += 1
                else:
                    # its vType's own record, not a copy of it ("member@vehicle")
                    assert vehicle.getTypeID(vid) in members, vid
                    assert vehicle.getTau(vid) == group.tau_free, vid
                    free_checked += 1
                    back_to_free += was_safe.get(vid, False)
                was_safe[vid] = safe
        for m in members:
            assert api.vehicletype.getTau(m) == group.tau_free
            assert api.vehicletype.getMinGap(m) == MIN_GAP["half"] * group.params.d0
            assert api.vehicletype.getAccel(m) == group.params.a_max
    # The junctions did put vehicles into SAFE mode and let them out again.
    assert safe_steps > 1000 and free_checked > 10000
    assert back_to_free >= 20, back_to_free


def test_a_vtype_driven_for_a_share_keeps_its_settings_for_sumos_own_vehicles(
    grid, sumo_simulation
):
    with sumo_simulation(_args(grid, 150.0), seed=1, vtypes={"private": "2d-iidm:0.5"}) as (
        api, plugin,
    ):  # fmt: skip
        V, vehicle, vtype = plugin.V, api.vehicle, api.vehicletype
        members = plugin.distributions["private"]
        # SUMO's default tau and minGap, each member's own accel (as citynets writes them)
        original = {m[0]: (1.0, 2.5, m[2]) for m in citynets.PRIVATE_MEMBERS}
        assert set(original) == set(members)
        group = V.groups[0]
        own = sumo = 0
        while api.simulation.getTime() < 150.0:
            plugin.step()
            api.simulationStep()
        for vid, m in _members_on_road(vehicle, members):
            if vid in V:
                assert vehicle.getMinGap(vid) == MIN_GAP["half"] * group.params.d0
                assert vehicle.getAccel(vid) == group.params.a_max
                assert vehicle.getTau(vid) in (group.tau_free, group.tau_safe)
                own += 1
            else:
                assert (vehicle.getTau(vid), vehicle.getMinGap(vid), vehicle.getAccel(vid)) \
                    == original[m], vid  # fmt: skip
                sumo += 1
        for m in members:
            assert (vtype.getTau(m), vtype.getMinGap(m), vtype.getAccel(m)) == original[m]
    assert own >= 5 and sumo >= 5, (own, sumo)


@pytest.mark.parametrize("share", [1.0, 0.5], ids=["whole", "share"])
def test_plan_decel_b_gives_the_controlled_vehicles_the_models_b_and_detach_takes_it_back(
    grid, sumo_simulation, share
):
    """`plan_decel="b"`: SUMO plans the controlled vehicles' stops (and the plugin's own
    checks at decel, V["decel"]) with the model's b, 1.5 m/s², instead of the members'
    own decel; SUMO's own vehicles of a shared vType keep theirs; detach() gives the vTypes
    their decel back. The default keeps the vType's decel (the first run below)."""
    from sumo_iidm.errors import InputError
    from sumo_iidm.plugin import Plugin

    checked = 0
    original = {}  # the members' decel, read where the plugin leaves it as it is
    for plan in ("vtype", "b"):
        with sumo_simulation(_args(grid, 60.0), seed=1, vtypes={"private": f"2d-iidm:{share}"},
                             plan_decel=plan) as (api, plugin):  # fmt: skip
            V, vehicle, vtype = plugin.V, api.vehicle, api.vehicletype
            members = plugin.distributions["private"]
            b = V.groups[0].params.b
            if plan == "vtype":
                original = {m: vtype.getDecel(m) for m in members}
            assert all(d > b + 1.0 for d in original.values()), original
            while api.simulation.getTime() < 60.0:
                api.simulationStep()
                plugin.step()
            for vid, m in _members_on_road(vehicle, members):
                # b for the controlled ones; SUMO's own keep their member's decel (a
                # wholly driven member has none of SUMO's own)
                want = b if plan == "b" and (vid in V or share == 1.0) else original[m]
                assert vehicle.getDecel(vid) == pytest.approx(want), (plan, vid)
                if vid in V:
                    assert V["decel"][V.ids.index(vid)] == pytest.approx(want)
                    checked += 1
            for m in members:
                assert vtype.getDecel(m) == pytest.approx(
                    b if plan == "b" and share == 1.0 else original[m]
                )
            plugin.detach()
            assert {m: vtype.getDecel(m) for m in members} == original
    assert checked >= 10, checked
    with pytest.raises(InputError, match="plan_decel"):
        Plugin(api=None, plan_decel="comfortable")


@pytest.mark.parametrize("share", [1.0, 0.5], ids=["whole", "share"])
def test_min_gap_d0_gives_the_controlled_vehicles_minGap_d0_and_detach_takes_it_back(
    grid, sumo_simulation, share
):
    """`min_gap="d0"`: the controlled vehicles get SUMO's minGap = d0 (2 m) instead of
    d0 / 2, both in SUMO and in the sensor's getLeader correction (V["min_gap"]); SUMO's
    own vehicles of a shared vType keep the members' 2.5 m; detach() gives the vTypes
    their minGap back. Without collision.mingap-factor 0 the plugin warns that every gap
    below d0 then counts as a collision; with it, it does not."""
    from sumo_iidm.errors import InputError
    from sumo_iidm.plugin import Plugin

    checked = 0
    for factor in ("-1", "0"):
        args = [*_args(grid, 60.0), "--collision.mingap-factor", factor]
        with sumo_simulation(args, seed=1, vtypes={"private": f"2d-iidm:{share}"},
                             min_gap="d0") as (api, plugin):  # fmt: skip
            V, vehicle, vtype = plugin.V, api.vehicle, api.vehicletype
            members = plugin.distributions["private"]
            d0 = V.groups[0].params.d0
            assert MIN_GAP["d0"] * d0 == d0 != MIN_GAP["half"] * d0
            while api.simulation.getTime() < 60.0:
                api.simulationStep()
                plugin.step()
            for vid, _m in _members_on_road(vehicle, members):
                if vid in V:
                    assert vehicle.getMinGap(vid) == d0, vid
                    assert V["min_gap"][V.ids.index(vid)] == d0
                    checked += 1
                else:  # SUMO's own: the members' 2.5 m (a whole vType carries d0)
                    assert vehicle.getMinGap(vid) == (d0 if share == 1.0 else 2.5), vid
            for m in members:
                assert vtype.getMinGap(m) == (d0 if share == 1.0 else 2.5)
            warned = [w for w in plugin.warnings if "mingap-factor" in w]
            assert len(warned) == (1 if factor == "-1" else 0), plugin.warnings
            plugin.detach()
            assert all(vtype.getMinGap(m) == 2.5 for m in members)
    assert checked >= 10, checked
    with pytest.raises(InputError, match="min_gap"):
        Plugin(api=None, min_gap="tight")


def _grid_with_jm(grid, directory, values: dict):
    """A copy of the grid whose member vTypes `values` name set jmAdvance in its file."""
    directory = directory / grid.directory.name
    shutil.copytree(grid.directory, directory)
    types = directory / grid.types.name
    root = ET.parse(types).getroot()
    for vt in root.iter("vType"):
        if vt.get("id") in values:
            vt.set("jmAdvance", values[vt.get("id")])
    ET.ElementTree(root).write(types)
    return dataclasses.replace(grid, directory=directory, config=directory / grid.config.name)


@pytest.fixture(scope="module")
def grid_own_jm(grid, tmp_path_factory):
    """The grid with one member, private_compact, setting jmAdvance="0.5" in its file."""
    return _grid_with_jm(grid, tmp_path_factory.mktemp("grid_jm"), {"private_compact": "0.5"})


@pytest.mark.parametrize("share", [1.0, 0.5], ids=["whole", "share"])
def test_jm_advance_0_is_on_every_controlled_vehicles_type_unless_the_vtype_sets_its_own(
    grid_own_jm, sumo_simulation, share
):
    """The default `jm_advance="0"` gives every controlled vehicle's type SUMO's jmAdvance
    = 0 (it waits at the stop line for a junction foe): a wholly driven vType itself, and a
    vehicle's own copy (a share's vehicles, SAFE mode's tau). SUMO's own vehicles of a
    shared vType keep SUMO's default (unset), and the member that sets jmAdvance in its
    file keeps its value. detach() gives the vTypes back what they did (1 where unset: the
    same to SUMO). `jm_advance="vtype"` sets nothing."""
    from sumo_iidm.plugin.vtype_settings import JM_ADVANCE_KEY

    own = "private_compact"
    checked = copies = 0
    for jm in ("0", "vtype"):
        with sumo_simulation(_args(grid_own_jm, 60.0), seed=1, jm_advance=jm,
                             vtypes={"private": f"2d-iidm:{share}"}) as (api, plugin):  # fmt: skip
            V, vehicle, vt = plugin.V, api.vehicle, api.vehicletype
            members = plugin.distributions["private"]
            assert own in members
            unset = "0" if jm == "0" else ""
            while api.simulation.getTime() < 60.0:
                api.simulationStep()
                plugin.step()
            for vid, m in _members_on_road(vehicle, members):
                if m == own:
                    want = "0.5"
                elif vid in V or share == 1.0:
                    want = unset
                else:  # SUMO's own vehicle of a shared vType
                    want = ""
                tid = vehicle.getTypeID(vid)
                assert vt.getParameter(tid, JM_ADVANCE_KEY) == want, (jm, vid, tid)
                checked += vid in V
                copies += vid in V and "@" in tid
            for m in members:
                want = "0.5" if m == own else unset if share == 1.0 else ""
                assert vt.getParameter(m, JM_ADVANCE_KEY) == want, (jm, m)
            plugin.detach()
            after = {m: vt.getParameter(m, JM_ADVANCE_KEY) for m in members}
            assert after.pop(own) == "0.5"
            assert set(after.values()) <= {"", "1"}, after
    assert checked >= 20 and copies >= 5, (checked, copies)


def _fingerprint(city, end_s: float, jm: str, sumo_simulation) -> str:
    """sha256 over every step's ids, speeds and lane positions of all vehicles."""
    h = hashlib.sha256()
    with sumo_simulation(_args(city, end_s), seed=1, vtypes={"private": "2d-iidm"},
                         jm_advance=jm) as (api, plugin):  # fmt: skip
        vehicle = api.vehicle
        while api.simulation.getTime() < end_s:
            plugin.step()
            api.simulationStep()
            for vid in sorted(vehicle.getIDList()):
                h.update(f"{vid} {vehicle.getSpeed(vid)!r} {vehicle.getLanePosition(vid)!r}"
                         .encode())  # fmt: skip
    return h.hexdigest()


def test_jm_advance_0_drives_as_jmadvance_0_in_the_files_and_not_as_sumos_default(
    grid, tmp_path, sumo_simulation
):
    """What the plugin sets at run time, SUMO acts on: the default run on the grid's own
    files is the same, step for step, as a run whose member vTypes have jmAdvance="0" in
    their file (with `jm_advance="vtype"`, which keeps them), and it is not the run with
    SUMO's default jmAdvance (on this grid the two part within 200 s: vehicles that wait
    at a stop line rather than advance)."""
    members = {m[0]: "0" for m in citynets.PRIVATE_MEMBERS}
    in_files = _grid_with_jm(grid, tmp_path, members)
    default = _fingerprint(grid, 200.0, "0", sumo_simulation)
    assert _fingerprint(in_files, 200.0, "vtype", sumo_simulation) == default
    assert _fingerprint(grid, 200.0, "vtype", sumo_simulation) != default
