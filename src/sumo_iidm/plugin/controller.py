"""The plugin: drive the vehicles of mapped vTypes in any SUMO simulation with the package's models.

    import libsumo
    from sumo_iidm.plugin import Plugin
    libsumo.start(["sumo", "-c", "my.sumocfg", "--step-method.ballistic", "true"])
    plugin = Plugin(libsumo, seed=1)
    libsumo.addStepListener(plugin)          # or call plugin.step() after each simulationStep()
    while libsumo.simulation.getMinExpectedNumber() > 0:
        libsumo.simulationStep()
    libsumo.close()

`step()` runs after SUMO's step. Everything it reads is the state SUMO's outputs (fcd, E1)
stamp with time t = `simulation.getTime()` - dt (measured: after the k-th `simulationStep()`
getTime() is (k+1)·dt and fcd shows that state at k·dt). It updates the controlled vehicles
from t to t + dt and hands the new speeds to SUMO, which applies them in the next
`simulationStep()`: under `--step-method.ballistic` a vehicle moves by (v + v')/2·dt, the
package's own update. The random numbers of that update are keyed by step = round(t / dt),
the vehicle's key (seed, hash of its SUMO id) and the stream, so a vehicle's draws do not
depend on the other vehicles, their order or the insertion order.

Each step, for every controlled vehicle:
1. departures enter control (speed mode 32, initial time gap drawn from the departure speed
   as the reference engine does), arrivals, removals, teleports and stops leave it;
2. its speed, its lane's allowed speed (lane limit x speedFactor, capped by the vType's
   maxSpeed) and its leader come from SUMO: `getLeader` excludes the follower's minGap, which
   is added back for the bumper-to-bumper gap; a vehicle without a leader within `lookahead`
   drives free (gap = inf);
3. red and yellow lights, the next stop and the end of a lane that does not continue on the
   route are standing virtual leaders; where one is closer in effect than the real leader
   (a lower acceleration from the model's own kernel) its gap is used;
4. one call of the shared compiled `control` per (model, parameter set) updates the batch;
5. a controlled vehicle yields to a vehicle ahead of it on an adjacent ending lane (an
   acceleration lane, a lane drop) that signals a change into its lane: it slows down as it
   would behind that vehicle, braking at most with its vType's decel (`_yield`);
6. new speeds are sent with `setSpeed` (only those that changed: under mode 32 they persist).

Nothing may override the model silently: the speed SUMO applied is read back the next step
and every controlled vehicle-step in which it differs from the commanded one is counted
(`counts.overridden`).
"""

import math
import warnings
from dataclasses import dataclass, field
from itertools import repeat
from typing import NamedTuple

import numpy as np
from traci.step import StepListener  # libsumo's step listeners are traci's class too

from .. import rng
from ..engine.step import NO_BOTTLENECK, Batch, Bottleneck, stepper
from ..errors import InputError, RunError
from .assign import Assignment, assign, declared_params

DT = 0.1  # s: the models are defined at this step (the paper's)
SPEED_MODE = 32  # every SUMO check off: the commanded speed is applied exactly
DEFAULT_LOOKAHEAD = 500.0  # m; see README: beyond it the leader's pull is below 1 % of a_max
TOL_V = 1e-9  # m/s: a speed SUMO applied that differs by more was overridden
# Signal states of SUMO's links: red and red-yellow, and yellow (see _virtual_leaders).
RED = frozenset("rRu")
BLINKER_RIGHT, BLINKER_LEFT = 1, 2  # bits of getSignals
YELLOW = frozenset("yY")


@dataclass(frozen=True)
class Rubberneck:
    """A rubbernecking zone (Section 3.2) on edge `edge`, lane positions [start_m, end_m]:
    inside it a vehicle rubbernecks with chance gamma per step, once per pass, and loses the
    fraction phi of its speed."""

    edge: str
    gamma: float
    phi: float
    start_m: float = 0.0
    end_m: float = math.inf

    def __post_init__(self):
        if not (0.0 <= self.gamma <= 1.0 and 0.0 <= self.phi < 1.0):
            raise InputError(
                f"rubbernecking zone on {self.edge}: gamma must lie in [0, 1] and phi in "
                f"[0, 1) (got gamma {self.gamma}, phi {self.phi})"
            )
        if not self.start_m <= self.end_m:
            raise InputError(
                f"rubbernecking zone on {self.edge}: start {self.start_m} m is after its end "
                f"{self.end_m} m"
            )

    @property
    def bottleneck(self) -> Bottleneck:
        # control() only reads gamma and phi; the zone test is the plugin's (edge, position).
        return Bottleneck(0.0, 0.0, float(self.gamma), float(self.phi))


class Merger(NamedTuple):
    """A vehicle that signals a change from an ending lane in front of a controlled one."""

    vehicle: str
    gap: float  # m, bumper to bumper: the follower's front to the merger's rear
    length: float  # m, the merger's


@dataclass
class Counts:
    """What summary.json reports about control."""

    controlled_vehicles: int = 0
    controlled_vehicle_steps: int = 0
    overridden: int = 0  # vehicle-steps in which SUMO applied another speed than commanded
    emergency_brakings: int = 0  # vehicle-steps the model braked harder than emergencyDecel
    collisions: int = 0  # SUMO's colliding vehicles, summed over steps
    controlled_collisions: int = 0  # ... of them controlled
    teleports: int = 0
    virtual_leaders: int = 0  # vehicle-steps in which a light, stop or lane end was binding
    yields: int = 0  # vehicle-steps in which a controlled vehicle slowed down for a merger
    per_vtype: dict = field(default_factory=dict)  # controlled vehicles per vType
    first_override: dict | None = None


@dataclass(frozen=True)
class StepRecord:
    """What the last step used, per controlled vehicle (for tests and inspection)."""

    step: int
    ids: list
    leaders: list  # leader id, "" for none (a virtual leader is not named)
    v: np.ndarray
    d: np.ndarray  # bumper-to-bumper gap used, m (inf: free)
    dv: np.ndarray
    v_max: np.ndarray
    v_next: np.ndarray
    a: np.ndarray
    virtual: np.ndarray  # bool: a virtual leader's gap was used
    yielded: list  # the merger a vehicle slowed down for, "" for none


class _Group:
    """The controlled vehicles of one (model, parameter set): per-vehicle state in slots."""

    def __init__(self, assignment: Assignment):
        self.module = assignment.module
        self.P = assignment.P
        self.d0 = assignment.params.d0
        self.control = stepper(self.module).control
        self.accelerations = self.module.accelerations
        self.ids: list[str] = []
        self.lanes: list[str] = []
        self.slot: dict[str, int] = {}
        cap = 16
        self.keys = np.zeros(cap, dtype=np.uint64)
        self.T = np.zeros(cap)
        self.rubbed = np.zeros(cap, dtype=np.uint8)
        self.min_gap = np.zeros(cap)
        self.decel = np.zeros(cap)  # vType decel: the yellow-light rule
        self.emergency = np.zeros(cap)  # vType emergencyDecel
        self.sent = np.zeros(cap)  # last commanded speed; NaN: none yet
        self.travelled = np.zeros(cap)  # m since departure, from the commanded speeds
        self.watch_from = np.zeros(cap)  # travelled at which events ahead need checking

    def __len__(self) -> int:
        return len(self.ids)

    def _grow(self) -> None:
        for name in ("keys", "T", "rubbed", "min_gap", "decel", "emergency", "sent",
                     "travelled", "watch_from"):  # fmt: skip
            old = getattr(self, name)
            new = np.zeros(2 * old.shape[0], dtype=old.dtype)
            new[: old.shape[0]] = old
            setattr(self, name, new)

    def add(self, vid: str, key, T, min_gap, decel, emergency) -> None:
        n = len(self.ids)
        if n == self.keys.shape[0]:
            self._grow()
        self.ids.append(vid)
        self.lanes.append("")  # no lane yet: the first step looks at the events ahead
        self.slot[vid] = n
        self.keys[n] = key
        self.T[n] = T
        self.rubbed[n] = 0
        self.min_gap[n] = min_gap
        self.decel[n] = decel
        self.emergency[n] = emergency
        self.sent[n] = np.nan
        self.travelled[n] = 0.0
        self.watch_from[n] = 0.0

    def remove(self, vid: str) -> None:
        """Swap the last vehicle into the freed slot: O(1), order does not matter."""
        i = self.slot.pop(vid)
        last = len(self.ids) - 1
        if i != last:
            moved = self.ids[last]
            self.ids[i] = moved
            self.lanes[i] = self.lanes[last]
            self.slot[moved] = i
            for arr in (self.keys, self.T, self.rubbed, self.min_gap, self.decel,
                        self.emergency, self.sent, self.travelled, self.watch_from):  # fmt: skip
                arr[i] = arr[last]
        self.ids.pop()
        self.lanes.pop()


def _api_functions(api):
    """The getters and setters used every step; libsumo's raw functions skip a Python frame."""
    fast = getattr(api, "__name__", "") == "libsumo"
    if fast:
        import libsumo._libsumo as raw

        return {
            "speed": raw.vehicle_getSpeed,
            "allowed": raw.vehicle_getAllowedSpeed,
            "leader": raw.vehicle_getLeader,
            "lane": raw.vehicle_getLaneID,
            "set_speed": raw.vehicle_setSpeed,
            "lane_pos": raw.vehicle_getLanePosition,
        }
    v = api.vehicle
    return {
        "speed": v.getSpeed,
        "allowed": v.getAllowedSpeed,
        "leader": v.getLeader,
        "lane": v.getLaneID,
        "set_speed": v.setSpeed,
        "lane_pos": v.getLanePosition,
    }


class Plugin(StepListener):
    """Drives every vehicle whose vType maps to a model; see the module docstring.

    api: the `libsumo` or `traci` module (or a traci connection) of a started simulation.
    seed: keys the random numbers with the vehicles' ids.
    vtypes: vType -> model name, over the vTypes' own `sumo-iidm.model` params.
    settings: vType -> {parameter: value}, over the vTypes' own params.
    rubberneck: `Rubberneck` zones.
    lookahead: m; a vehicle without a leader (or light, stop, lane end) this close drives free.
    cooperate: controlled vehicles yield to vehicles merging from an ending lane (`_yield`).
    """

    def __init__(
        self,
        api=None,
        seed: int = 0,
        vtypes: dict[str, str] | None = None,
        settings: dict[str, dict[str, float]] | None = None,
        rubberneck=(),
        lookahead: float = DEFAULT_LOOKAHEAD,
        cooperate: bool = True,
    ):
        if api is None:
            import libsumo as api
        if not (isinstance(seed, int) and seed >= 0):
            raise InputError(f"seed must be a non-negative integer (got {seed!r})")
        if not (lookahead > 0 and math.isfinite(lookahead)):
            raise InputError(f"lookahead must be a positive number of metres (got {lookahead})")
        self.api = api
        self.seed = seed
        self.mapping = dict(vtypes or {})
        self.settings = {k: dict(v) for k, v in (settings or {}).items()}
        self.zones = tuple(rubberneck)
        self.zone_edges = {z.edge for z in self.zones}
        self.lookahead = float(lookahead)
        self.cooperate = bool(cooperate)
        self._ending: list[tuple[str, int]] | None = None  # (lane, blinker towards the road)
        self._mergers: dict[str, Merger] = {}  # controlled follower -> the merger ahead
        self.counts = Counts()
        self.warnings: list[str] = []
        self.last: StepRecord | None = None
        self._types: dict[str, Assignment | None] = {}
        self._groups: dict[tuple, _Group] = {}
        self._where: dict[str, _Group] = {}  # controlled vehicle -> its group
        self._paused: dict[str, _Group] = {}  # stopped, parking or teleporting
        self._fn = _api_functions(api)
        self._errors = (api.TraCIException, getattr(api, "FatalTraCIError", RuntimeError))
        self._has_tls = None
        self._lane_edge: dict[str, str] = {}
        self._check_options()
        self.setID(None)
        # Vehicles already on the road (a plugin attached mid-run) are taken over at once.
        for vid in api.vehicle.getIDList():
            self._take(vid)

    # ---- the StepListener protocol ---------------------------------------------------------

    def step(self, t=0) -> bool:
        """Update all controlled vehicles by one step; True keeps a step listener active."""
        try:
            self._step()
        except self._errors as err:
            raise RunError(f"SUMO failed at t = {self._time():.1f} s: {err}") from None
        return True

    def attach(self):
        """Add this plugin as a step listener of its api; returns the listener id."""
        return self.api.addStepListener(self)

    def detach(self) -> None:
        """Remove the step listener. libsumo keeps listeners across close() and start(), so
        a plugin left attached would drive the next simulation's vehicles of the same ids."""
        if self.getID() is not None:
            self.api.removeStepListener(self.getID())
            self.setID(None)

    # ---- set-up ---------------------------------------------------------------------------

    def _check_options(self) -> None:
        sim = self.api.simulation
        dt = sim.getDeltaT()
        if abs(dt - DT) > 1e-9:
            raise InputError(
                f"SUMO's step length is {dt:g} s; the models are defined at {DT:g} s: start "
                f"SUMO with --step-length {DT:g}"
            )
        self.dt = DT
        if str(sim.getOption("step-method.ballistic")).lower() not in ("true", "1"):
            raise InputError(
                "SUMO runs the Euler update; the models use the ballistic one: start SUMO with "
                "--step-method.ballistic true"
            )

    def _time(self) -> float:
        return self.api.simulation.getTime() - self.dt

    def assignment(self, vtype: str) -> Assignment | None:
        """The model assignment of a vType (resolved once, on its first vehicle)."""
        if vtype not in self._types:
            declared = declared_params(self.api, vtype, self.mapping)
            a = assign(vtype, declared, self.mapping, self.settings.get(vtype))
            self._types[vtype] = a
            if a is not None:
                self.counts.per_vtype.setdefault(vtype, 0)
                asl = self.api.vehicletype.getActionStepLength(vtype)
                if abs(asl - self.dt) > 1e-9:
                    # An action step longer than the step would let SUMO update the speed
                    # only every few steps; the model is defined at every step.
                    self.api.vehicletype.setActionStepLength(vtype, self.dt, True)
                    self._warn(
                        f"vType {vtype!r}: action-step-length {asl:g} s set to the step length "
                        f"{self.dt:g} s for the model"
                    )
        return self._types[vtype]

    def _warn(self, message: str) -> None:
        self.warnings.append(message)
        warnings.warn(message, stacklevel=3)

    # ---- each step --------------------------------------------------------------------------

    def _step(self) -> None:
        sim = self.api.simulation
        t = self._time()
        step = round(t / self.dt)
        self._membership(sim)
        c = self.counts
        colliding = sim.getCollidingVehiclesIDList()
        if colliding:
            c.collisions += len(colliding)
            c.controlled_collisions += sum(1 for vid in colliding if vid in self._where)
        c.teleports += sim.getStartingTeleportNumber()
        speeds = self._read_speeds()
        self._mergers = self._find_mergers() if self.cooperate else {}
        records = [self._update(g, step, speeds) for g in self._groups.values() if len(g)]
        self.last = _merge(step, records)

    def _membership(self, sim) -> None:
        """Departures enter control; arrivals leave; stops and teleports pause it."""
        for vid in sim.getArrivedIDList():
            self._drop(vid)
        for vid in sim.getStartingTeleportIDList():
            self._pause(vid)
        for vid in sim.getStopStartingVehiclesIDList():
            self._pause(vid)
        for vid in sim.getParkingStartingVehiclesIDList():
            self._pause(vid)
        for vid in sim.getDepartedIDList():
            if vid not in self._where:
                self._take(vid)
        for vid in (*sim.getStopEndingVehiclesIDList(), *sim.getEndingTeleportIDList()):
            self._resume(vid)
        for vid in sim.getParkingEndingVehiclesIDList():
            self._resume(vid)

    def _take(self, vid: str) -> None:
        """Take control of a vehicle on the road if its vType maps to a model."""
        vehicle = self.api.vehicle
        vtype = vehicle.getTypeID(vid)
        a = self.assignment(vtype)
        if a is None:
            return
        group = self._groups.get(a.group)
        if group is None:
            group = self._groups[a.group] = _Group(a)
        key = np.uint64(rng.vehicle_key(np.uint64(self.seed), rng.id_hash(vid)))
        v0 = vehicle.getSpeed(vid)
        # The initial time gap as the reference engine draws it (engine/fleet.py).
        T0 = a.module.new_time_gap(v0, rng.draw(key, 0, rng.INIT), a.P)
        group.add(
            vid, key, T0, vehicle.getMinGap(vid), vehicle.getDecel(vid),
            vehicle.getEmergencyDecel(vid),
        )  # fmt: skip
        vehicle.setSpeedMode(vid, SPEED_MODE)
        self._where[vid] = group
        self.counts.controlled_vehicles += 1
        self.counts.per_vtype[vtype] = self.counts.per_vtype.get(vtype, 0) + 1

    def _drop(self, vid: str) -> None:
        group = self._where.pop(vid, None)
        if group is not None:
            group.remove(vid)
        self._paused.pop(vid, None)

    def _pause(self, vid: str) -> None:
        """SUMO holds a stopped, parked or teleporting vehicle; control resumes after."""
        group = self._where.pop(vid, None)
        if group is None:
            return
        i = group.slot[vid]
        state = (group.keys[i], group.T[i], group.min_gap[i], group.decel[i],
                 group.emergency[i])  # fmt: skip
        group.remove(vid)
        self._paused[vid] = (group, state)
        self.api.vehicle.setSpeed(vid, -1.0)  # SUMO's own stop / teleport logic drives it

    def _resume(self, vid: str) -> None:
        entry = self._paused.pop(vid, None)
        if entry is None or vid in self._where:
            return
        group, state = entry
        if self.api.vehicle.getStopState(vid) & 1:  # still stopped (another stop begins)
            self._paused[vid] = entry
            return
        group.add(vid, *state)
        self.api.vehicle.setSpeedMode(vid, SPEED_MODE)
        self._where[vid] = group

    def _read_speeds(self) -> dict[str, float]:
        """Every controlled vehicle's speed: the ego speeds and most leaders' speeds."""
        speed = self._fn["speed"]
        out = {}
        for g in self._groups.values():
            if not len(g):
                continue
            try:
                speeds = list(map(speed, g.ids))
            except self._errors:
                # Removed by someone else's `vehicle.remove`: not in the arrived list.
                present = set(self.api.vehicle.getIDList())
                for vid in [v for v in g.ids if v not in present]:
                    self._drop(vid)
                speeds = list(map(speed, g.ids))
            out.update(zip(g.ids, speeds, strict=True))
        return out

    def _update(self, g: _Group, step: int, speeds: dict) -> StepRecord:
        f = self._fn
        ids = g.ids
        n = len(ids)
        v = np.fromiter((speeds[vid] for vid in ids), dtype=np.float64, count=n)
        v_max = np.fromiter(map(f["allowed"], ids), dtype=np.float64, count=n)
        np.minimum(v_max, g.P.v_max, out=v_max)
        leaders = list(map(f["leader"], ids, repeat(self.lookahead)))
        lanes = list(map(f["lane"], ids))
        d = np.full(n, np.inf)
        dv = np.zeros(n)
        leader_ids = [""] * n
        min_gap = g.min_gap
        get_speed = f["speed"]
        for i, ld in enumerate(leaders):
            if ld is None or not ld[0]:
                continue  # no leader within the look-ahead: free road
            lid = ld[0]
            leader_ids[i] = lid
            # getLeader's gap excludes the follower's minGap: add it back (bumper to bumper).
            d[i] = ld[1] + min_gap[i]
            lv = speeds.get(lid)
            dv[i] = (get_speed(lid) if lv is None else lv) - v[i]
        # Count the steps in which SUMO applied another speed than the one commanded.
        sent = g.sent[:n]
        off = np.abs(v - sent) > TOL_V  # NaN (nothing commanded yet) compares False
        if off.any():
            self._overridden(ids, v, sent, off, step)
        changed = [i for i, (a, b) in enumerate(zip(lanes, g.lanes, strict=True)) if a != b]
        if changed:
            self._look_ahead(g, changed, lanes)
        virtual = np.zeros(n, dtype=bool)
        watch = np.flatnonzero(g.travelled[:n] >= g.watch_from[:n])
        if watch.size:
            self._virtual_leaders(g, watch, lanes, v, v_max, d, dv, virtual)
        in_zone = self._in_zone(g, lanes) if self.zones else np.zeros(n, dtype=bool)
        a = np.empty(n)
        v_next = np.empty(n)
        self._control(g, step, v, d, dv, v_max, in_zone, a, v_next)
        yielded = [""] * n
        if self._mergers:
            self._yield(g, v, d, v_max, speeds, a, v_next, yielded)
        # Send what changed; under mode 32 a commanded speed persists.
        todo = np.flatnonzero(v_next != sent)
        set_speed = f["set_speed"]
        if todo.size:
            for i in todo.tolist():
                set_speed(ids[i], float(v_next[i]))
        sent[:] = v_next
        g.travelled[:n] += (v + v_next) * (0.5 * self.dt)
        g.lanes = lanes
        c = self.counts
        c.controlled_vehicle_steps += n
        c.emergency_brakings += int(np.count_nonzero(a < -g.emergency[:n]))
        c.virtual_leaders += int(np.count_nonzero(virtual))
        return StepRecord(step, list(ids), leader_ids, v, d, dv, v_max, v_next, a, virtual,
                          yielded)  # fmt: skip

    # ---- merging: controlled vehicles make room ---------------------------------------------

    def _ending_lanes(self) -> list[tuple[str, int]]:
        """The lanes that end beside a lane that goes on (acceleration lanes, lane drops),
        with the blinker bit of a change towards the lanes that go on."""
        lane = self.api.lane
        out = []
        by_edge: dict[str, list[str]] = {}
        for lid in lane.getIDList():
            if not lid.startswith(":"):
                by_edge.setdefault(lane.getEdgeID(lid), []).append(lid)
        for lids in by_edge.values():
            goes_on = {lid: bool(lane.getLinks(lid)) for lid in lids}
            if all(goes_on.values()) or not any(goes_on.values()):
                continue  # no lane ends here, or the whole edge ends (the network's edge)
            index = {lid: int(lid.rsplit("_", 1)[1]) for lid in lids}
            on = [index[lid] for lid, ok in goes_on.items() if ok]
            for lid, ok in goes_on.items():
                if not ok:  # lane indices grow to the left
                    out.append((lid, BLINKER_LEFT if min(on) > index[lid] else BLINKER_RIGHT))
        return out

    def _find_mergers(self) -> dict[str, Merger]:
        """Controlled follower -> the nearest `Merger` in front of it, for every vehicle on an
        ending lane that signals a change towards the lanes that go on."""
        if self._ending is None:
            self._ending = self._ending_lanes()
        if not self._ending:
            return {}
        vehicle, on_lane = self.api.vehicle, self.api.lane.getLastStepVehicleIDs
        out: dict[str, tuple[str, float]] = {}
        for lane, blinker in self._ending:
            for m in on_lane(lane):
                if not vehicle.getSignals(m) & blinker:
                    continue
                side = vehicle.getLeftFollowers if blinker == BLINKER_LEFT else (
                    vehicle.getRightFollowers)  # fmt: skip
                for fid, dist in side(m):
                    group = self._where.get(fid)
                    if group is None:
                        continue
                    # getNeighbors' distance excludes the follower's minGap, as getLeader's
                    gap = dist + group.min_gap[group.slot[fid]]
                    if dist > 0 and (fid not in out or gap < out[fid].gap):
                        out[fid] = Merger(m, gap, vehicle.getLength(m))
        return out

    def _yield(self, g: _Group, v, d, v_max, speeds, a, v_next, yielded) -> None:
        """Make room for a merger ahead: the speed the model would drive behind it, reached
        braking at most with the vType's decel, where that is slower than the model's own,
        and only where the merger fits between the vehicle and its own leader (gap d):
        yielding beside a queue would only park the main road beside the waiting mergers.

        Why: under speed mode 32 SUMO's cooperative slow-downs for lane changers are not
        applied, and without one a merger at the end of an acceleration lane, standing,
        waits for a gap that dense traffic never leaves (measured: the bundled on-ramp's
        ramp delivered 4.5 % of its 800 veh/h beside 1800 veh/h)."""
        mergers = self._mergers
        idx = np.array([g.slot[fid] for fid in mergers if self._where.get(fid) is g], dtype=int)
        if not idx.size:
            return
        ahead = [mergers[g.ids[i]] for i in idx]
        gap = np.array([m.gap for m in ahead])
        fits = d[idx] >= gap + np.array([m.length for m in ahead]) + g.d0
        if not fits.any():
            return
        idx, gap = idx[fits], gap[fits]
        get_speed = self._fn["speed"]
        ids = [m.vehicle for m, ok in zip(ahead, fits, strict=True) if ok]
        vm = np.array([speeds[m] if m in speeds else get_speed(m) for m in ids])
        T = g.T[: v.shape[0]]
        # Behind the merger by the vType's minGap more than the model would stand, so that
        # SUMO's gap acceptance (which wants minGap free behind the merger) lets it in.
        gap = gap - g.min_gap[idx]
        a_m = g.accelerations(v[idx], gap, vm - v[idx], T[idx], v_max[idx], g.P)
        a_m = np.maximum(a_m, -g.decel[idx])
        v_m = np.maximum(v[idx] + a_m * self.dt, 0.0)
        use = v_m < v_next[idx]
        if use.any():
            pick = idx[use]
            v_next[pick] = v_m[use]
            a[pick] = (v_m[use] - v[pick]) / self.dt
            self.counts.yields += int(use.sum())
            for i, m in zip(pick.tolist(), np.array(ids, dtype=object)[use], strict=True):
                yielded[i] = m

    def _control(self, g, step, v, d, dv, v_max, in_zone, a, v_next) -> None:
        """One compiled call per rubbernecking (gamma, phi); one call without zones."""
        n = v.shape[0]
        T, rubbed, keys = g.T[:n], g.rubbed[:n], g.keys[:n]
        if not self.zones:
            parts = [(NO_BOTTLENECK, None)]
        else:
            parts = self._zone_parts(in_zone)
        for bottleneck, idx in parts:
            if idx is None:
                batch = Batch(v, d, dv, v_max, in_zone, T, rubbed, keys, a, v_next)
            else:
                batch = Batch(v[idx], d[idx], dv[idx], v_max[idx], in_zone[idx], T[idx],
                              rubbed[idx], keys[idx], a[idx], v_next[idx])  # fmt: skip
            bad = g.control(batch, g.P, step, self.dt, bottleneck)
            if idx is not None:
                T[idx], rubbed[idx], a[idx], v_next[idx] = (
                    batch.T,
                    batch.rubbed,
                    batch.a,
                    batch.v_next,
                )
            if bad >= 0:
                k = bad if idx is None else int(idx[bad])
                raise RunError(
                    f"non-finite acceleration or speed of vehicle {g.ids[k]} at step {step} "
                    f"(t = {step * self.dt:.1f} s, v = {v[k]:.3g} m/s, gap = {d[k]:.3g} m)"
                )

    def _zone_parts(self, in_zone):
        """Vehicles grouped by their zone's (gamma, phi); the rest ride with the first."""
        zone_of = self._zone_of
        keys = sorted({(z.gamma, z.phi) for z in self.zones})
        if len(keys) == 1:
            return [(self.zones[0].bottleneck, None)]
        parts = []
        for k, (gamma, phi) in enumerate(keys):
            idx = np.flatnonzero([(zone_of[i] == (gamma, phi)) or (k == 0 and not in_zone[i])
                                  for i in range(in_zone.shape[0])])  # fmt: skip
            if idx.size:
                parts.append((Bottleneck(0.0, 0.0, gamma, phi), idx))
        return parts

    def _in_zone(self, g: _Group, lanes: list[str]) -> np.ndarray:
        n = len(lanes)
        in_zone = np.zeros(n, dtype=bool)
        self._zone_of = [None] * n
        lane_pos = self._fn["lane_pos"]
        for i, lane in enumerate(lanes):
            edge = self._edge_of(lane)
            if edge not in self.zone_edges:
                continue
            pos = lane_pos(g.ids[i])
            for z in self.zones:
                if z.edge == edge and z.start_m <= pos <= z.end_m:
                    in_zone[i] = True
                    self._zone_of[i] = (z.gamma, z.phi)
                    break
        # Once per pass: the flag clears when the vehicle is outside every zone.
        g.rubbed[:n][~in_zone] = 0
        return in_zone

    def _edge_of(self, lane: str) -> str:
        edge = self._lane_edge.get(lane)
        if edge is None:
            edge = self._lane_edge[lane] = self.api.lane.getEdgeID(lane) if lane else ""
        return edge

    def _overridden(self, ids, v, sent, off, step) -> None:
        idx = np.flatnonzero(off)
        self.counts.overridden += idx.size
        if self.counts.first_override is None:
            i = int(idx[0])
            self.counts.first_override = {
                "vehicle": ids[i], "step": step, "t_s": round(step * self.dt, 6),
                "commanded_ms": float(sent[i]), "applied_ms": float(v[i]),
            }  # fmt: skip

    # ---- lights, stops and lane ends: standing virtual leaders ------------------------------

    def _look_ahead(self, g: _Group, changed: list[int], lanes: list[str]) -> None:
        """After a lane change: from where on must the events ahead be checked every step?"""
        for i in changed:
            dist = self._nearest_event(g.ids[i], lanes[i])
            g.watch_from[i] = g.travelled[i] + dist - self.lookahead

    def _nearest_event(self, vid: str, lane: str) -> float:
        """Distance to the nearest light, stop or lane end on the route (inf: none)."""
        vehicle = self.api.vehicle
        best = math.inf
        if self._has_tls is None:
            self._has_tls = self.api.trafficlight.getIDCount() > 0
        if self._has_tls:
            for tls in vehicle.getNextTLS(vid):
                best = min(best, tls[2])
                break
        stop = self._stop_distance(vid)
        best = min(best, stop)
        best = min(best, self._lane_end(vid, lane))
        return best

    def _stop_distance(self, vid: str) -> float:
        """Driving distance from the front bumper to where the next stop ends (inf: none)."""
        vehicle = self.api.vehicle
        stops = vehicle.getStops(vid, 1)
        if not stops:
            return math.inf
        s = stops[0]
        edge = self._edge_of(s.lane)
        dist = vehicle.getDrivingDistance(vid, edge, s.endPos)
        return dist if dist >= 0 else math.inf

    def _lane_end(self, vid: str, lane: str) -> float:
        """Distance to the end of the current lane if the route needs another lane first."""
        if not lane or lane.startswith(":"):
            return math.inf  # on a junction: the lane ahead is checked once on it
        for best in self.api.vehicle.getBestLanes(vid):
            if best[0] == lane:
                offset, continues = best[3], best[4]
                if offset == 0 and continues:
                    return math.inf
                return best[1] - self._fn["lane_pos"](vid)
        return math.inf

    def _virtual_leaders(self, g, watch, lanes, v, v_max, d, dv, virtual) -> None:
        """Where a standing virtual leader brakes harder than the real one, use its gap."""
        vehicle = self.api.vehicle
        gaps = np.full(watch.size, np.inf)
        for k, i in enumerate(watch.tolist()):
            vid = g.ids[i]
            gap = self._lane_end(vid, lanes[i])
            stop = self._stop_distance(vid)
            if stop < math.inf:
                # The model stands d0 behind a standing leader: place it d0 past the stop's
                # end so that the front bumper comes to rest at the stop position.
                gap = min(gap, stop + g.d0)
            if self._has_tls:
                for tls in vehicle.getNextTLS(vid):
                    dist, state = tls[2], tls[3]
                    if dist > self.lookahead:
                        break
                    # Yellow stops a vehicle that can brake to the line with its decel, red
                    # one that can with its emergencyDecel; a vehicle that can not is past
                    # the point of no return and drives on, as SUMO's own vehicles do.
                    vv = v[i] * v[i] * 0.5
                    if (state in RED and vv <= g.emergency[i] * dist) or (
                        state in YELLOW and vv <= g.decel[i] * dist
                    ):
                        gap = min(gap, dist)
                        break
            gaps[k] = gap
        near = gaps <= self.lookahead
        if not near.any():
            return
        idx = watch[near]
        gv = gaps[near]
        T = g.T[: v.shape[0]]
        real = g.accelerations(v[idx], d[idx], dv[idx], T[idx], v_max[idx], g.P)
        ghost = g.accelerations(v[idx], gv, -v[idx], T[idx], v_max[idx], g.P)
        use = ghost < real
        pick = idx[use]
        d[pick] = gv[use]
        dv[pick] = -v[pick]
        virtual[pick] = True


def _merge(step: int, records: list[StepRecord]) -> StepRecord:
    if len(records) == 1:
        return records[0]
    empty = np.zeros(0)
    if not records:
        return StepRecord(step, [], [], empty, empty, empty, empty, empty, empty,
                          np.zeros(0, dtype=bool), [])  # fmt: skip
    cat = np.concatenate
    return StepRecord(
        step,
        [i for r in records for i in r.ids],
        [i for r in records for i in r.leaders],
        *(cat([getattr(r, name) for r in records])
          for name in ("v", "d", "dv", "v_max", "v_next", "a", "virtual")),
        [i for r in records for i in r.yielded],
    )  # fmt: skip
