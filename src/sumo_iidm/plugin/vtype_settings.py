"""SUMO settings of the controlled vehicles: made on their vType, or on a vehicle's own copy.

A setting made on one vehicle (`vehicle.setTau`, `setMinGap`, `setAccel`) gives it a copy of
its vType of its own ("vtype@vehicle"), and SUMO's step over vehicles that each have one took
1.3-1.45 times as long for the same instructions (callgrind and wall time, 5,000 vehicles on a
motorway: 26-27 ms against 18-21 ms a step; the cache misses of 5,000 scattered type records).
So a vType driven wholly by a model carries the settings (`carry`), and a vehicle has a copy
only while SAFE mode needs its own tau (`headway_safe`, `headway_free`); a vType driven for a
share keeps its values for SUMO's own vehicles, and each controlled one has a copy.

Giving a vehicle a new type (its copy, or its vType back) makes SUMO map its speedFactor onto
the new type's distribution, or draw it anew where that has no spread (SUMO 1.28,
`MSBaseVehicle::replaceVehicleType`): a speedFactor from the route file or the user's TraCI
would be lost, so each change keeps it (`speed_factor_kept`).
"""

from contextlib import contextmanager
from typing import NamedTuple

# SUMO's minGap of the controlled vehicles, as a fraction of the model's d0. SUMO registers
# a collision when a gap falls below the follower's minGap: with minGap = d0, every
# undershoot of the model's standstill gap in a queue by a few cm counted as one (measured
# in a city: 293 in 600 s, at 0.00-0.10 m below d0). So they get minGap = d0 / 2 ("half",
# the default): a collision is then a gap below 1 m (d0 = 2 m), which the model never drives
# into on its own. But SUMO also lets a vehicle enter a junction only where the lanes beyond
# have room for it, counted by length + minGap, and with d0 / 2 it finds room that a queue
# standing d0 apart does not have: traced on a spider network, a controlled car stopped
# inside a priority junction behind the queue from the next light, and a crossing car ran
# into it. "d0" gives them minGap = d0, for a run that counts collisions at contact
# (`collision.mingap-factor 0`, which `sumocfg.resolve` then sets unless the config does);
# SUMO's lane changer then asks for the larger gap too. Measured, both ways, in README
# (Known limitations): which is the default is an open decision.
MIN_GAP = {"half": 0.5, "d0": 1.0}

# The decel SUMO plans the controlled vehicles' stops for junctions and lights, and checks
# their insertion, with: "vtype" keeps the vType's own, "b" gives it the model's b (as
# `compare --match-params` gives SUMO's models). Measured, both ways, in README (Known
# limitations): which is the default is an open decision.
PLAN_DECEL = ("vtype", "b")

# How far a controlled vehicle that must let a junction foe pass advances into the junction:
# "0" gives its type SUMO's jmAdvance = 0 (it waits at the stop line while a crossing or
# merging foe passes; the default), "vtype" keeps the vType's (SUMO's default lets it advance
# to the crossing point, following the foe much as it would a leader). With the model's time
# gaps that advance ran into foes: on a random city the plugin was not written for, seeds
# 1-3, junction collisions 6.7 a run against 1.0 with jmAdvance = 0, which is SUMO's own
# IDM's with the same parameters, at the same travel time (README, Known limitations). A
# vType that sets jmAdvance in its files keeps it.
JM_ADVANCE = ("0", "vtype")
JM_ADVANCE_KEY = "junctionModel.jmAdvance"


def counts_at_contact(min_gap: str) -> bool:
    """Whether a run whose controlled vehicles have the minGap `min_gap` (MIN_GAP) counts
    collisions at contact (`collision.mingap-factor 0`): at minGap = d0, SUMO would count
    every gap below the model's d0 as one."""
    return MIN_GAP[min_gap] >= 1.0


@contextmanager
def speed_factor_kept(vehicle, vid: str):
    """Around settings that may give `vid` a new type: its speedFactor stays what it was."""
    factor = vehicle.getSpeedFactor(vid)
    yield
    vehicle.setSpeedFactor(vid, factor)


def min_gap(group) -> float:
    """SUMO's minGap of a controlled vehicle of membership.Group `group`, m."""
    return group.min_gap_fraction * group.params.d0


def settings(setter, target: str, group) -> None:
    """The controlled vehicles' settings of membership.Group `group`, made through `setter`
    (api.vehicletype for a vType, api.vehicle for one vehicle) on `target`."""
    setter.setMinGap(target, min_gap(group))
    setter.setTau(target, group.tau_free)
    # SUMO plans junction crossings (when it arrives at a link, when it has left it) with
    # the vehicle's accel: the model's, so that foes are let go by what it will do.
    setter.setAccel(target, group.params.a_max)
    # decel: SUMO plans stops for junctions and lights, and checks insertions, with it. The
    # vType's own unless the plugin was asked to plan with the model's b (PLAN_DECEL).
    if group.decel is not None:
        setter.setDecel(target, group.decel)


def junction_settings(vt, type_id: str, group) -> None:
    """Give the type `type_id` (a wholly controlled vType, or one vehicle's copy, which has
    its vType's values) the junction model settings of membership.Group `group`
    (`jm_advance`), through api.vehicletype `vt`, unless it sets them itself (SUMO reports
    an unset jmAdvance as ""). Only a type can carry them: libsumo's vehicle.setParameter
    refuses junctionModel.jmAdvance."""
    if group.jm_advance is not None and vt.getParameter(type_id, JM_ADVANCE_KEY) == "":
        vt.setParameter(type_id, JM_ADVANCE_KEY, group.jm_advance)


class Saved(NamedTuple):
    """A vType's values before the plugin changed them, for `restore`."""

    min_gap: float
    tau: float
    accel: float
    decel: float
    action_step_length: float
    jm_advance: str  # "" where the vType does not set it


def saved(api, vtype: str) -> Saved:
    vt = api.vehicletype
    return Saved(vt.getMinGap(vtype), vt.getTau(vtype), vt.getAccel(vtype), vt.getDecel(vtype),
                 vt.getActionStepLength(vtype),
                 vt.getParameter(vtype, JM_ADVANCE_KEY))  # fmt: skip


def restore(api, vtype: str, values: Saved) -> None:
    """Give a vType back the values it had before the plugin (`saved`)."""
    vt = api.vehicletype
    vt.setMinGap(vtype, values.min_gap)
    vt.setTau(vtype, values.tau)
    vt.setAccel(vtype, values.accel)
    vt.setDecel(vtype, values.decel)
    vt.setActionStepLength(vtype, values.action_step_length, True)
    if vt.getParameter(vtype, JM_ADVANCE_KEY) != values.jm_advance:
        # SUMO cannot unset it; 1 does what an unset jmAdvance does (MSLink reads it with
        # the default 1 and acts only on 0)
        vt.setParameter(vtype, JM_ADVANCE_KEY, values.jm_advance or "1")


def carry(api, V, vtype: str, group) -> int:
    """Make the settings on a wholly controlled vType; returns its index into V.vtypes."""
    settings(api.vehicletype, vtype, group)
    junction_settings(api.vehicletype, vtype, group)
    V.vtypes.append(vtype)
    return len(V.vtypes) - 1


def on_vehicle(api, vid: str, group) -> None:
    """Make the settings on one vehicle (its vType is driven for a share only): they give
    it a copy of its vType, which takes the junction settings."""
    with speed_factor_kept(api.vehicle, vid):
        settings(api.vehicle, vid, group)
    junction_settings(api.vehicletype, api.vehicle.getTypeID(vid), group)


def headway_safe(api, V, i: int) -> None:
    """The SAFE mode headway (membership.Group.tau_safe) for the vehicle in slot `i`."""
    vid = V.ids[i]
    with speed_factor_kept(api.vehicle, vid):
        api.vehicle.setTau(vid, V.groups[V["group"][i]].tau_safe)


def back_to(vehicle, vid: str, vtype: str) -> None:
    """Give `vid` its vType `vtype` again in place of its copy, its speedFactor kept."""
    if vehicle.getTypeID(vid) != vtype:
        with speed_factor_kept(vehicle, vid):
            vehicle.setType(vid, vtype)


def headway_free(api, V, i: int) -> None:
    """The FREE mode headway (membership.Group.tau_free) for the vehicle in slot `i`: where
    its vType carries it, by giving the vehicle its vType back."""
    vehicle, vid, vtype = api.vehicle, V.ids[i], V["vtype"][i]
    if vtype < 0:
        vehicle.setTau(vid, V.groups[V["group"][i]].tau_free)
    else:
        back_to(vehicle, vid, V.vtypes[vtype])
