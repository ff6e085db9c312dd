"""Which vehicles the plugin drives, and how they enter and leave its control.

A vehicle is taken when it departs (or is on the road when the plugin starts), if its vType
maps to a model and the vehicle falls within the vType's share; it leaves when it arrives
or is removed; a stop, parking or teleport pauses it (SUMO drives it meanwhile) and it
comes back with its state (its time gap T, its random-number key).
"""

import warnings
from typing import NamedTuple

import numpy as np

from .. import rng
from ..engine.step import stepper
from . import vtype_settings
from .assign import Assignment, assign, chosen, declared_params
from .constraints import FREE_MODE, SUMO_SPEED_MODE
from .options import DEFAULTS, Options
from .vehicles import Vehicles
from .vtype_settings import MIN_GAP, carry, headway_free, min_gap, on_vehicle


class Group:
    """The vehicles of one (model, parameter set) share one compiled `control` call.

    `tau_free` and `tau_safe` are the SUMO headways (`tau`) its vehicles get in FREE and
    SAFE mode. SUMO's lane changer accepts a gap in front of a vehicle, and behind the new
    leader of its own change, by that vehicle's secure gap; for a vType of SUMO's IDM that
    is v tau + v (v - vL) / (2 sqrt(accel decel)), eq. (2)'s desired gap less d0 at T = tau.
    In FREE mode tau is the largest time gap the model draws (1.9 s for 2D-IIDM's preset),
    so that a vehicle is not put, nor puts itself, where the model would brake hard once eq.
    (5) redraws its time gap. Measured on `mixed` (the literal reading), seeds 1-6: with
    tau = the vehicle's current T, 2D-IIDM drivers changed lanes 1-4 m behind faster
    leaders and, their T then redrawn, braked at emergencyDecel in 3 of 6 runs; with the
    largest T, in none. In SAFE mode SUMO's safe speed caps the model's, and its leader term
    binds wherever the model follows closer than tau: there tau is the smallest time gap the
    model draws (0.5 s for 2D-IIDM), so that the cap does not bind in the model's own
    following, while SUMO's lane changer still keeps that headway in front of a controlled
    vehicle near junctions. Measured in a random city over 900 s (seed 0), tau in SAFE mode
    against SUMO's overrides behind the leader and SUMO's count of emergency brakings: the
    vType's 1 s, 750 overrides in 600 s; 0.25 s, none and 48; 0.5 s, none and 36; 1.9 s,
    47,348 and 33 (SUMO's IDM with the model's parameters in their place: 31).
    """

    def __init__(self, assignment: Assignment, decel: float | None = None,
                 min_gap_fraction: float = MIN_GAP["half"], jm_advance: str | None = "0"):  # fmt: skip
        self.assignment = assignment
        self.decel = decel  # SUMO's decel for its vehicles; None: their vType's own
        self.min_gap_fraction = min_gap_fraction  # SUMO's minGap of its vehicles / d0
        # SUMO's jmAdvance for its vehicles' types; None: their vType's own (JM_ADVANCE)
        self.jm_advance = jm_advance
        self.module = assignment.module
        self.params = assignment.params
        self.P = P = assignment.P
        self.control = stepper(self.module).control
        self.accelerations = self.module.accelerations
        r = np.linspace(0.0, 1.0, 101)
        drawn = [self.module.new_time_gap(v, x, P) for v in (0.0, P.v_max) for x in r]
        self.tau_free = float(max(drawn))
        self.tau_safe = float(min(drawn))


class Entry(NamedTuple):
    """How the vehicles of one vType are driven (Membership.group_of)."""

    group: int  # index into Vehicles.groups
    share: float  # the share of its vehicles the model drives (assign.Choice)
    # Index into Vehicles.vtypes when the vType itself carries the controlled vehicles' SUMO
    # settings (share 1: all its vehicles are controlled); -1: each vehicle carries them.
    vtype: int


class Membership:
    """The controlled vehicles `V` and the vTypes' assignments.

    choices: vType -> assign.Choice (distributions already expanded); settings: vType ->
    {parameter: value}; `counts` (accounting.Counts) gets the vehicles and vTypes taken;
    of the plugin's `options` (options.Options) it uses plan_decel, min_gap and jm_advance.
    """

    def __init__(self, api, seed: int, choices: dict, settings: dict, counts, dt: float,
                 options: Options = DEFAULTS):  # fmt: skip
        self.api = api
        self.options = options
        self.seed = seed
        self.choices = choices
        self.settings = settings
        self.counts = counts
        self.dt = dt
        self.V = Vehicles()
        self.warnings: list[str] = []
        self._types: dict[str, Entry | None] = {}
        self._paused: dict[str, dict] = {}  # stopped, parking or teleporting: their rows
        self._type_of: dict[str, str] = {}  # controlled or paused vehicle -> its vType
        self._saved: dict = {}  # mapped vType -> its values before the plugin (Saved)

    def warn(self, message: str) -> None:
        self.warnings.append(message)
        warnings.warn(message, stacklevel=3)

    def group_of(self, vtype: str) -> Entry | None:
        """How a vType's vehicles are driven, or None when no model drives it."""
        if vtype in self._types:
            return self._types[vtype]
        choice = self.choices.get(vtype)
        mapping = {vtype: choice.model} if choice is not None else None
        a = assign(vtype, declared_params(self.api, vtype, mapping), mapping,
                   self.settings.get(vtype))  # fmt: skip
        entry = None
        if a is not None:
            groups = self.V.groups
            g = next((k for k, grp in enumerate(groups) if grp.assignment.group == a.group),
                     None)  # fmt: skip
            if g is None:
                g = len(groups)
                o = self.options
                groups.append(Group(a, a.params.b if o.plan_decel == "b" else None,
                                    MIN_GAP[o.min_gap],
                                    None if o.jm_advance == "vtype" else o.jm_advance))  # fmt: skip
            share = choice.share if choice is not None else 1.0
            self.counts.per_vtype.setdefault(vtype, 0)
            self._saved[vtype] = vtype_settings.saved(self.api, vtype)
            self._check_vtype(vtype, a)
            carried = carry(self.api, self.V, vtype, groups[g]) if share >= 1.0 else -1
            entry = Entry(g, share, carried)
        self._types[vtype] = entry
        return entry

    def _check_vtype(self, vtype: str, a: Assignment) -> None:
        vt = self.api.vehicletype
        asl = vt.getActionStepLength(vtype)
        if abs(asl - self.dt) > 1e-9:
            # An action step longer than the step would let SUMO update the speed only every
            # few steps; the model is defined at every step.
            vt.setActionStepLength(vtype, self.dt, True)
            self.warn(
                f"vType {vtype!r}: action-step-length {asl:g} s set to the step length "
                f"{self.dt:g} s for the model"
            )
        min_gap = vt.getMinGap(vtype)
        if abs(min_gap - a.params.d0) > 1e-9:
            self.warn(
                f"vType {vtype!r}: minGap {min_gap:g} m differs from the model's d0 "
                f"{a.params.d0:g} m; the model keeps d0 (its controlled vehicles get minGap "
                + ("= d0 / 2 for SUMO's collision check and gap acceptance)"
                   if self.options.min_gap == "half" else "= d0)")
            )

    def take(self, vid: str) -> None:
        """Take control of a vehicle on the road if its vType maps to a model (and the
        vehicle falls within the vType's share)."""
        vehicle = self.api.vehicle
        vtype = vehicle.getTypeID(vid)
        entry = self.group_of(vtype)
        if entry is None or not chosen(self.seed, vid, entry.share):
            return
        group = self.V.groups[entry.group]
        params = group.params
        key = np.uint64(rng.vehicle_key(np.uint64(self.seed), rng.id_hash(vid)))
        v0 = vehicle.getSpeed(vid)
        if entry.vtype < 0:  # some of the vType's vehicles stay SUMO's
            on_vehicle(self.api, vid, group)
        self.V.add(
            vid, group=entry.group, key=key, vtype=entry.vtype,
            # The initial time gap as the reference engine draws it (engine/fleet.py).
            T=group.module.new_time_gap(v0, rng.draw(key, 0, rng.INIT), group.P),
            min_gap=min_gap(group), d0=params.d0, b=params.b,
            decel=vehicle.getDecel(vid),
            emergency=vehicle.getEmergencyDecel(vid), speed_factor=vehicle.getSpeedFactor(vid),
            length=vehicle.getLength(vid), v_cap=min(vehicle.getMaxSpeed(vid), group.P.v_max),
        )  # fmt: skip
        vehicle.setSpeedMode(vid, FREE_MODE)
        self._type_of[vid] = vtype
        self.counts.controlled_vehicles += 1
        self.counts.per_vtype[vtype] = self.counts.per_vtype.get(vtype, 0) + 1

    def drop(self, vid: str) -> None:
        if vid in self.V:
            self.V.remove(vid)
        self._paused.pop(vid, None)
        self._type_of.pop(vid, None)

    def release(self, errors) -> None:
        """Hand every controlled vehicle, the paused ones too, back to SUMO's own model: no
        commanded speed, SUMO's default speed mode, its own vType (not a copy), its
        speedFactor kept; and give the mapped vTypes back the values they had before.
        `errors`: the API's exceptions for a vehicle that has gone."""
        vehicle = self.api.vehicle
        for vid, vtype in self._type_of.items():
            try:
                vehicle.setSpeed(vid, -1.0)
                vehicle.setSpeedMode(vid, SUMO_SPEED_MODE)
                vtype_settings.back_to(vehicle, vid, vtype)
            except errors:
                continue
        for vtype, values in self._saved.items():
            vtype_settings.restore(self.api, vtype, values)
        for vid in list(self.V.ids):
            self.V.remove(vid)
        self._paused.clear()
        self._type_of.clear()
        self._types.clear()
        self._saved.clear()
        self.V.vtypes.clear()

    def pause(self, vid: str) -> None:
        """SUMO holds a stopped, parked or teleporting vehicle; control resumes after."""
        if vid not in self.V:
            return
        self._paused[vid] = self.V.row(vid)
        self.V.remove(vid)
        self.api.vehicle.setSpeed(vid, -1.0)  # SUMO's own stop / teleport logic drives it

    def resume(self, vid: str) -> None:
        row = self._paused.pop(vid, None)
        if row is None or vid in self.V:
            return
        if self.api.vehicle.getStopState(vid) & 1:  # still stopped (another stop begins)
            self._paused[vid] = row
            return
        row.update(sent=np.nan, v_seen=np.nan, safe=False, was_virtual=False, easing=False)
        i = self.V.add(vid, **row)
        self.api.vehicle.setSpeedMode(vid, FREE_MODE)
        headway_free(self.api, self.V, i)

    def sync(self) -> None:
        """Departures enter control; arrivals leave; stops, parking and teleports pause it."""
        sim = self.api.simulation
        c = self.counts
        for vid in sim.getArrivedIDList():
            self.drop(vid)
        teleporting = sim.getStartingTeleportIDList()
        c.teleports += len(teleporting)
        c.controlled_teleports += sum(1 for vid in teleporting if vid in self.V)
        for vid in (*teleporting, *sim.getStopStartingVehiclesIDList(),
                    *sim.getParkingStartingVehiclesIDList()):  # fmt: skip
            self.pause(vid)
        for vid in sim.getDepartedIDList():
            if vid not in self.V:
                self.take(vid)
        for vid in (*sim.getStopEndingVehiclesIDList(), *sim.getEndingTeleportIDList(),
                    *sim.getParkingEndingVehiclesIDList()):  # fmt: skip
            self.resume(vid)

    def drop_vanished(self) -> None:
        """Vehicles removed by someone else's `vehicle.remove` are not in the arrived list."""
        present = set(self.api.vehicle.getIDList())
        for vid in [v for v in self.V.ids if v not in present]:
            self.drop(vid)
