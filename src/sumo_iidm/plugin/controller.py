"""The plugin: drive the vehicles of mapped vTypes in any SUMO simulation with the package's models.

    import libsumo
    from sumo_iidm.plugin import Plugin
    libsumo.start(["sumo", "-c", "my.sumocfg", "--step-length", "0.1",
                   "--step-method.ballistic", "true"])
    plugin = Plugin(libsumo, seed=1, vtypes={"passenger": "2d-iidm"})
    plugin.attach()                  # or call plugin.step() after each simulationStep()
    while libsumo.simulation.getMinExpectedNumber() > 0:
        libsumo.simulationStep()
    plugin.detach()
    libsumo.close()

SUMO decides right of way, the model decides car-following. Away from junctions with foes a
controlled vehicle runs in speed mode FREE: SUMO applies the commanded speed exactly. Where
its route meets a link with foes (a traffic light, a minor, equal or zipper link, a crossing
inside the junction) it runs in mode SAFE from the distance at which it could still stop
with its vType's decel, and inside such a junction: SUMO then applies
min(commanded, SUMO's safe speed), which holds the vehicle for right of way, red lights and
foes, and the model drives wherever SUMO's safe speed does not bind. Every vehicle-step in
which the applied speed differs from the commanded one is counted by cause (accounting.py).

`step()` runs after SUMO's step, and once per SUMO time (a second call at the same time does
nothing). It reads the state SUMO's outputs stamp with t = getTime() - dt, updates the
controlled vehicles from t to t + dt and hands the new speeds to SUMO, which applies them in
its next step: under `--step-method.ballistic` a vehicle moves by (v + v')/2 dt, the
package's own update. Random numbers are keyed by step = round(t / dt), the vehicle's key
(seed, hash of its SUMO id) and the stream, so a vehicle's draws do not depend on the other
vehicles or on the insertion order. Vehicles already on the road when the plugin starts
(a loaded state, a plugin attached mid-run) are taken over and commanded at once, so SUMO's
own model never moves them.

Each step, for every controlled vehicle:
1. departures enter control (membership.py; the initial time gap drawn from the departure
   speed as the reference engine does); arrivals, removals, teleports, stops and parking
   leave it; its state lives in one record of arrays (vehicles.py);
2. speed, allowed speed, lane, lane position and leader come from SUMO (sense.py); where the
   lane changed, what lies ahead on the route is read again (ahead.py);
3. red and yellow lights, the next stop and the end of a lane the route must leave are
   standing virtual leaders, used where they brake harder than the real leader
   (constraints.py);
4. one call of the shared compiled `control` per (model, parameter set) and rubbernecking
   zone (zones.py) updates the vehicles with the reference engine's kernel, integrator and
   time gaps;
5. a lower speed limit ahead (a turn, a 30 km/h zone), or one lowered under the vehicle,
   is met braking at the model's b;
   vehicles yield to mergers (merging.py); behind a new leader that draws away (a cut-in)
   no vehicle brakes harder than its vType's decel; a gap of 0 m or less, where the
   model's equations have no value, brakes with the vType's emergencyDecel;
6. the speed mode follows the junctions ahead, and the new speeds go to SUMO (`setSpeed`);
7. what SUMO applied, collisions and cut-ins are counted (accounting.py).
"""

from typing import NamedTuple

import numpy as np
from traci.step import StepListener  # libsumo's step listeners are traci's class too

from ..engine.step import Batch
from ..errors import InputError, RunError
from . import accounting, constraints, merging, sense
from .accounting import Collisions, Counts
from .ahead import Ahead
from .assign import Assignment, choices, per_vtype
from .constraints import FREE_MODE, RIGHT_OF_WAY, SAFE_MODE  # noqa: F401 (re-exported)
from .membership import Membership
from .options import DEFAULT_LOOKAHEAD, Options
from .vtype_settings import counts_at_contact
from .zones import Rubberneck, Zones

DT = 0.1  # s: the models are defined at this step (the paper's)
CHECK_STEPS = 10  # limits ahead and routes are read again once a second (Ahead.check)
__all__ = ["DEFAULT_LOOKAHEAD", "DT", "Frame", "Options", "Plugin", "Rubberneck"]


class Frame(NamedTuple):
    """What one step read and decided, per controlled vehicle (in that step's slot order)."""

    step: int
    ids: list
    leaders: list  # leader id, "" for none (a virtual leader is not named)
    leader_gap: np.ndarray  # m, bumper to bumper, to the leader (inf: none)
    leader_dv: np.ndarray  # m/s, the leader's speed minus the own
    v: np.ndarray
    allowed: np.ndarray  # SUMO's allowed speed on the lane, m/s
    v_max: np.ndarray  # the desired speed used, m/s
    d: np.ndarray  # bumper-to-bumper gap used, m (inf: free)
    dv: np.ndarray
    a: np.ndarray
    v_next: np.ndarray  # commanded
    virtual: np.ndarray  # bool: a light, stop or lane end was the binding obstacle
    limited: np.ndarray  # bool: braking for a lower speed limit ahead
    overlap: np.ndarray  # bool: gap <= 0, emergency braking
    safe: np.ndarray  # bool: in SAFE_MODE for the next step
    light_gap: np.ndarray  # m to a red or yellow light the vehicle stops for (inf: none)
    limit_near: np.ndarray  # bool: a lower limit within the vType's braking distance
    min_gap: np.ndarray
    decel: np.ndarray
    yielded: list  # the merger a vehicle slowed down for, "" for none
    near: np.ndarray  # bool: a link with foes near, or inside such a junction

    def index(self) -> dict:
        return {vid: k for k, vid in enumerate(self.ids)}

    @classmethod
    def empty(cls, step: int) -> "Frame":
        """The record of a step without controlled vehicles."""
        arrays = {name: np.zeros(0) for name in cls._fields}
        arrays.update(step=step, ids=[], leaders=[], yielded=[])
        for name in ("virtual", "limited", "overlap", "safe", "limit_near", "near"):
            arrays[name] = np.zeros(0, dtype=bool)
        return cls(**arrays)


class Plugin(StepListener):
    """Drives every vehicle whose vType maps to a model; see the module docstring.

    api: the `libsumo` or `traci` module (or a traci connection) of a started simulation.
    seed: keys the random numbers with the vehicles' ids, and the penetration draws.
    vtypes: vType or vTypeDistribution -> "MODEL" or "MODEL:SHARE" (or an assign.Choice),
        over the vTypes' own `sumo-iidm.model` params.
    settings: vType or distribution -> {parameter: value}, over the vTypes' own params.
    distributions: vTypeDistribution -> member vTypes; read from the loaded files if None.
    options: how it drives, the keywords of `options.Options` (rubberneck, lookahead,
        cooperate, right_of_way, plan_decel, min_gap, jm_advance), e.g.
        `Plugin(api, min_gap="d0")`;
        `self.options` holds them.
    """

    def __init__(
        self,
        api=None,
        seed: int = 0,
        vtypes: dict | None = None,
        settings: dict[str, dict] | None = None,
        *,
        distributions: dict[str, list[str]] | None = None,
        **options,
    ):
        self.options = opts = Options(**options)  # checked before SUMO is touched
        if api is None:
            import libsumo as api
        if not (isinstance(seed, int) and seed >= 0):
            raise InputError(f"seed must be a non-negative integer (got {seed!r})")
        self.api = api
        self.seed = seed
        if distributions is None:
            from .sumocfg import loaded_distributions

            distributions = loaded_distributions(api)
        self.distributions = {k: list(v) for k, v in distributions.items()}
        self.counts = Counts()
        self.last: Frame | None = None
        self.dt = DT
        self.members = Membership(
            api, seed, per_vtype(choices(vtypes), self.distributions),
            per_vtype({k: dict(v) for k, v in (settings or {}).items()}, self.distributions),
            self.counts, self.dt, opts,
        )  # fmt: skip
        self.V = self.members.V
        self.warnings = self.members.warnings
        self._lane_edge: dict[str, str] = {}
        self.zones = Zones(opts.rubberneck, self._edge_of)
        self._collisions = Collisions()
        self._ending = None  # lanes that end beside a lane that goes on (merging.py)
        self._fn = sense.api_functions(api)
        self.calls = self._fn["calls"]  # "compiled", or "python: why" (sumo/compiled.py)
        self._errors = (api.TraCIException, getattr(api, "FatalTraCIError", RuntimeError))
        self._stepped_at = None
        self._check_options()
        # The sublane model puts vehicles side by side on a lane: leaders only by getLeader.
        lane_lists = float(api.simulation.getOption("lateral-resolution") or 0) <= 0
        # ... and a vehicle drifting across its lane's border, partly in front of one on the
        # next lane, is not that one's getLeader until its centre crosses (traced on the
        # arterial: a car changing lanes at a standstill was hit by one that accelerated
        # behind it, 0.1 s after getLeader first reported it). SUMO's safe speed sees every
        # vehicle on the sublanes a vehicle covers, so with sublanes it caps the model on
        # every lane, not only near junctions.
        self.modes = ("everywhere" if not lane_lists and opts.right_of_way == "junctions"
                      else opts.right_of_way)  # fmt: skip
        self._relieve_closing = not lane_lists and self.modes == "everywhere"
        self._sensor = sense.Sensor(self._fn, opts.lookahead, lane_lists,
                                    sense.junction_entries(api))  # fmt: skip
        self.ahead = Ahead(api, opts.lookahead, self._sensor.code, self._fn)
        self.setID(None)
        # The vTypes a model drives wholly carry their vehicles' SUMO settings from now on
        # (vtype_settings.carry), so that SUMO's insertion judges gaps with them too. '@' marks
        # SUMO's copy of a vType for one vehicle.
        for vtype in api.vehicletype.getIDList():
            if "@" not in vtype:
                self.members.group_of(vtype)
        # Vehicles already on the road are taken over and commanded before SUMO's next step.
        for vid in api.vehicle.getIDList():
            self.members.take(vid)
        if len(self.V):
            self.step()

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
        """Remove the step listener and hand the controlled vehicles back to SUMO's own
        model: no commanded speed, SUMO's default speed mode (31), each on its own vType
        again, and the mapped vTypes with the values they had before the plugin (minGap,
        tau, accel, action step length). Detaching mid-run leaves a simulation that runs on
        as if the plugin had never changed it from then on. libsumo keeps listeners across
        close() and start(), so a plugin left attached would drive the next simulation's
        vehicles of the same ids; after close() there is nothing left to hand back."""
        if self.getID() is not None:
            self.api.removeStepListener(self.getID())
            self.setID(None)
        try:
            self.members.release(self._errors)
        except self._errors:
            pass  # the simulation was closed: its vehicles and vTypes are gone

    def assignment(self, vtype: str) -> Assignment | None:
        """The model assignment of a vType (resolved once, on its first vehicle)."""
        entry = self.members.group_of(vtype)
        return None if entry is None else self.V.groups[entry[0]].assignment

    # ---- set-up ---------------------------------------------------------------------------

    def _check_options(self) -> None:
        sim = self.api.simulation
        dt = sim.getDeltaT()
        if abs(dt - DT) > 1e-9:
            raise InputError(
                f"SUMO's step length is {dt:g} s; the models are defined at {DT:g} s: start "
                f"SUMO with --step-length {DT:g}"
            )
        if str(sim.getOption("step-method.ballistic")).lower() not in ("true", "1"):
            raise InputError(
                "SUMO runs the Euler update; the models use the ballistic one: start SUMO with "
                "--step-method.ballistic true"
            )
        if str(sim.getOption("collision.check-junctions")).lower() not in ("true", "1"):
            self.members.warn(
                "SUMO does not check collisions inside junctions: start it with "
                "--collision.check-junctions true to see them"
            )
        if (counts_at_contact(self.options.min_gap)
                and float(sim.getOption("collision.mingap-factor")) != 0):  # fmt: skip
            self.members.warn(
                "min_gap d0: SUMO counts every gap below d0 as a collision: start it with "
                "--collision.mingap-factor 0 to count them at contact"
            )

    def _time(self) -> float:
        return self.api.simulation.getTime() - self.dt

    def _edge_of(self, lane: str) -> str:
        edge = self._lane_edge.get(lane)
        if edge is None:
            edge = self._lane_edge[lane] = self.api.lane.getEdgeID(lane) if lane else ""
        return edge

    def _read(self, recheck: bool) -> sense.Readings:
        V = self.V
        try:
            return self._sensor.read(V, recheck, self._moved)
        except self._errors:
            self.members.drop_vanished()
            return self._sensor.read(V, recheck, self._moved)

    def _moved(self, moved: list, lanes: list, pos: np.ndarray) -> None:
        """Vehicles on a new lane: count the lane changes, read what lies ahead."""
        V, edge = self.V, self._edge_of
        self.counts.lane_changes += sum(1 for i in moved
                                        if V.lanes[i] and edge(V.lanes[i]) == edge(lanes[i]))  # fmt: skip
        for i in moved:
            self._refresh(i, lanes[i], pos[i])

    def _refresh(self, i: int, lane: str, pos) -> None:
        V = self.V
        self.ahead.refresh(V, i, lane, float(pos), float(V["v_cap"][i]),
                           float(V["speed_factor"][i]), float(V["b"][i]))  # fmt: skip

    # ---- each step --------------------------------------------------------------------------

    def _step(self) -> None:
        now = self.api.simulation.getTime()
        if now == self._stepped_at:
            return  # this SUMO time is done: the commanded speeds stand
        self._stepped_at = now
        step = round((now - self.dt) / self.dt)
        self.members.sync()
        last = self.last
        self._collisions.count(
            self.counts, self.api.simulation.getCollisions(), self.V,
            (lambda vid: last.leaders[last.index()[vid]] if last and vid in last.ids else ""),
            step * self.dt,
        )  # fmt: skip
        self.last = self._update(step) if len(self.V) else Frame.empty(step)

    def _update(self, step: int) -> Frame:
        V = self.V
        recheck = step % CHECK_STEPS == 0
        r = self._read(recheck)
        n = len(V)
        c = self.counts
        accounting.applied(c, self.api, V, r, self.last, step, self.dt)
        # What lies ahead changes only with the lane: read again where the lane changed (in
        # the read, `_moved`), and where a limit ahead or the route changed under it
        # (checked once a second).
        moved = set(r.moved)
        if recheck:
            for i in self.ahead.check(V):
                if i not in moved:
                    self._refresh(i, r.lanes[i], r.pos[i])
                    moved.add(i)
        fresh = V["fresh"]
        fresh |= accounting.cut_ins(c, V, r, moved, self._fn["lane"], self.options.lookahead)
        v = r.v
        v_max = np.minimum(r.allowed, V["v_cap"])
        d, dv = r.d.copy(), r.dv.copy()
        # Standing virtual leaders: stops, lane ends and lights, where they brake harder.
        obstacle, light_gap = constraints.obstacles(V, self.ahead, r, self.options.lookahead)
        constraints.lights(V, self._accelerations, v, d, v_max, obstacle, light_gap)
        virtual = np.zeros(n, dtype=bool)
        a_real = np.full(n, np.inf)  # the model's acceleration behind its real leader
        cand = np.flatnonzero(obstacle < d)
        if cand.size:
            real = self._accelerations(cand, v, d, dv, v_max)
            ghost = self._accelerations(cand, v, obstacle, -v, v_max)
            pick = cand[ghost < real]
            d[pick], dv[pick] = obstacle[pick], -v[pick]
            virtual[pick] = True
            a_real[cand] = real
        # At a gap of 0 m or less the model's equations have no value (eq. 4 divides by d):
        # such a vehicle brakes with its emergencyDecel (cap_braking), after the time-gap
        # process ran.
        overlap = d <= 0.0
        d_model = np.where(overlap, np.inf, d)
        a = np.empty(n)
        v_next = np.empty(n)
        rubberneck = self._control(step, v, d_model, dv, v_max, r, a, v_next)
        constraints.ease_standing(V, v, r.pos, d, virtual, a_real, a, v_next, self.dt)
        eased = constraints.above_limit(V, v, d_model, dv, v_max, a, v_next,
                                        self._accelerations, self.dt)  # fmt: skip
        limited, limit_near = constraints.limits_ahead(V, self.ahead, r, a, v_next, self.dt)
        limited |= eased
        yielded = [""] * n
        if self.options.cooperate:
            for i, m in self._yields(v, d, v_max, a, v_next, r.pos):
                yielded[i] = m
        c.cut_in_relief += constraints.relieve_cut_ins(V, fresh, virtual, v, d, dv, a, v_next,
                                                       self.dt, self._relieve_closing)  # fmt: skip
        c.zero_gap_reactions += int(overlap.sum())
        c.braking_capped += constraints.cap_braking(V, v, a, v_next, overlap, rubberneck,
                                                    self.dt)  # fmt: skip
        near = constraints.near_conflict(V, r)
        safe = constraints.speed_modes(self.api, V, near, self.modes)
        # Send what changed; a commanded speed persists in SUMO until the next one.
        sent, ids, batch = V["sent"], V.ids, self._fn["batch"]
        if batch is not None:
            batch.set_speeds(ids, v_next, sent)
        else:
            set_speed = self._fn["set_speed"]
            for i in np.flatnonzero(v_next != sent).tolist():
                set_speed(ids[i], float(v_next[i]))
        sent[:] = v_next
        V["v_seen"][:] = v
        c.controlled_vehicle_steps += n
        c.safe_mode_steps += int(safe.sum())
        c.virtual_leader_steps += int(virtual.sum())
        c.limit_braking_steps += int(limited.sum())
        return Frame(step, list(ids), r.leaders, r.d, r.dv, v, r.allowed, v_max, d, dv, a,
                     v_next, virtual, limited, overlap, safe, light_gap, limit_near,
                     V["min_gap"].copy(), V["decel"].copy(), yielded, near)  # fmt: skip

    def _accelerations(self, idx, v, d, dv, v_max):
        """Each vehicle's own model's acceleration (eq. 4 for 2D-IIDM) at the given gaps."""
        V = self.V
        T = V["T"]
        if len(V.groups) == 1:
            g = V.groups[0]
            return g.accelerations(v[idx], d[idx], dv[idx], T[idx], v_max[idx], g.P)
        out = np.empty(idx.size)
        which = V["group"][idx]
        for k, g in enumerate(V.groups):
            m = which == k
            if m.any():
                j = idx[m]
                out[m] = g.accelerations(v[j], d[j], dv[j], T[j], v_max[j], g.P)
        return out

    def _control(self, step, v, d, dv, v_max, r, a, v_next) -> np.ndarray:
        """One compiled call per (model group, rubbernecking zone's gamma and phi); returns
        the factor (1 - phi) of each vehicle's speed for a rubbernecking this step (1 for
        the others)."""
        V = self.V
        n = v.shape[0]
        T, rubbed, keys = V["T"], V["rubbed"], V["key"]
        zones = self.zones
        if zones:
            in_zone, zone_of = zones.locate(rubbed, r.lanes, r.pos)
            before = rubbed.copy()
        else:
            in_zone, zone_of = np.zeros(n, dtype=bool), None
        for group, bottleneck, idx in zones.batches(V.groups, V["group"], zone_of):
            if idx is None:
                batch = Batch(v, d, dv, v_max, in_zone, T, rubbed, keys, a, v_next)
            else:
                batch = Batch(v[idx], d[idx], dv[idx], v_max[idx], in_zone[idx], T[idx],
                              rubbed[idx], keys[idx], a[idx], v_next[idx])  # fmt: skip
            bad = group.control(batch, group.P, step, self.dt, bottleneck)
            if idx is not None:
                T[idx], rubbed[idx] = batch.T, batch.rubbed
                a[idx], v_next[idx] = batch.a, batch.v_next
            if bad >= 0:
                k = bad if idx is None else int(idx[bad])
                raise RunError(
                    f"non-finite acceleration or speed of vehicle {V.ids[k]} at step {step} "
                    f"(t = {step * self.dt:.1f} s, v = {v[k]:.3g} m/s, gap = {d[k]:.3g} m): "
                    "SUMO's state is broken"
                )
        factor = np.ones(n)
        if zones:
            for i in np.flatnonzero(rubbed > before).tolist():
                factor[i] = 1.0 - zone_of[i][1]
        return factor

    def _yields(self, v, d, v_max, a, v_next, pos):
        """Yield to mergers from ending lanes and to controlled vehicles that must leave
        their lane before its end (merging.py); (slot, merger) of who did."""
        if self._ending is None:
            self._ending = merging.ending_lanes(self.api)
        V = self.V
        rest = V["lane_end_at"] - pos
        near = np.flatnonzero(rest <= merging.BESIDE_M).tolist()
        if not self._ending and not near:
            return []
        # how far each can still drive: to that end or to its leader (d, virtual ones too),
        # less the model's standstill gap d0
        reach = np.maximum(np.minimum(rest, d) - V["d0"], 0.0)
        strategic = {V.ids[i]: (float(rest[i]), float(reach[i])) for i in near}
        mergers = merging.find_mergers(self.api, self._ending, V, strategic)
        if not mergers:
            return []
        out = merging.yield_to(mergers, self.V, v, d, v_max, a, v_next, self._accelerations,
                               self._fn["speed"], self.dt)  # fmt: skip
        self.counts.yield_steps += len(out)
        return out
