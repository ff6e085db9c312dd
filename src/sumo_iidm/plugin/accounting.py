"""What the plugin counts, so that a user can see how much of a run was the model's.

- Overrides: every controlled vehicle-step in which the speed SUMO applied differs from the
  one commanded, by cause. Only near junctions with foes does SUMO get a say (speed mode
  SAFE, controller.py), so elsewhere an override is "other" and should not happen at all.
  The cause is the constraint of SUMO's safe speed that the applied speed equals, judged on
  the state SUMO planned from (the previous step's record): the leader (SUMO's follow speed
  of the vType, `getFollowSpeed`), a red or yellow light within the vType's braking distance,
  a speed limit (the lane's, or a lower one ahead), else the junction (right of way, foes
  inside the junction) where a link with foes is near, else the leader (SAFE mode away
  from junctions: with SUMO's sublane model, a vehicle ahead on the sublanes the vehicle
  covers, which getLeader does not report), else other.
- Collisions as events: a (collider, victim) pair counts once, however long the overlap
  lasts; on a lane or inside a junction; with a controlled vehicle involved; and whether a
  controlled vehicle ran into the leader it was following (the model's own fault).
- Emergency brakings applied: vehicle-steps in which a controlled vehicle's speed, as SUMO
  applied it, fell faster than its vType's emergencyDecel.
- Zero-gap reactions: vehicle-steps with a bumper gap of 0 m or less (a cut-in, a merge, an
  insertion), where the model's equations have no value and the vehicle brakes with its
  emergencyDecel instead (controller.py).
- Capped brakings: vehicle-steps in which the model asked for a deceleration beyond the
  vType's emergencyDecel, which the vehicle cannot apply; it brakes with emergencyDecel.
"""

from dataclasses import dataclass, field

import numpy as np

CAUSES = ("leader", "junction", "light", "speed_limit", "other")
TOL_V = 1e-9  # m/s: an applied speed that differs by more was overridden
TOL_BIND = 1e-6  # m/s: a constraint this close to the applied speed is the binding one


@dataclass
class Counts:
    """What summary.json reports about control (see the module docstring)."""

    controlled_vehicles: int = 0
    controlled_vehicle_steps: int = 0
    per_vtype: dict = field(default_factory=dict)  # controlled vehicles per vType
    overridden: int = 0  # vehicle-steps in which SUMO applied another speed
    overridden_by_cause: dict = field(default_factory=lambda: dict.fromkeys(CAUSES, 0))
    first_override: dict | None = None
    safe_mode_steps: int = 0  # vehicle-steps in which SUMO's safe speed could bind
    collisions: int = 0  # collision events (pairs), all vehicles
    collisions_in_junctions: int = 0  # ... of them inside a junction (internal lanes)
    controlled_collisions: int = 0  # ... with a controlled vehicle involved
    controlled_rear_ends: int = 0  # ... a controlled vehicle ran into its own leader
    collisions_with_persons: int = 0  # ... a vehicle and a person (crossing, walkingarea)
    teleports: int = 0  # SUMO's teleports, all vehicles
    controlled_teleports: int = 0
    emergency_brakings_applied: int = 0  # controlled vehicle-steps beyond emergencyDecel
    zero_gap_reactions: int = 0  # controlled vehicle-steps with a gap <= 0
    braking_capped: int = 0  # ... in which the model asked for more than emergencyDecel
    cut_in_relief: int = 0  # ... braking at decel behind a new leader that is not closing in
    virtual_leader_steps: int = 0  # a light, stop or lane end was the binding obstacle
    limit_braking_steps: int = 0  # braking for a lower speed limit ahead
    yield_steps: int = 0  # slowing down to let a merger in
    lane_changes: int = 0  # controlled vehicles changing to another lane of the same edge
    first_collision: dict | None = None
    # Cut-ins: a new leader closer than the one before (the ego kept its lane), as
    # (gap m, own speed m/s, leader's speed minus own m/s) at the step it appeared.
    cut_ins: list = field(default_factory=list)

    def summary(self) -> dict:
        """The counts under summary.json's names."""
        return {
            "controlled_vehicles": self.controlled_vehicles,
            "controlled_vehicle_steps": self.controlled_vehicle_steps,
            "controlled_per_vtype": dict(self.per_vtype),
            "overridden_speeds": self.overridden,
            "overridden_by_cause": dict(self.overridden_by_cause),
            "first_override": self.first_override,
            "safe_mode_steps": self.safe_mode_steps,
            "collisions": {
                "events": self.collisions,
                "in_junctions": self.collisions_in_junctions,
                "on_lanes": self.collisions - self.collisions_in_junctions,
                "controlled_involved": self.controlled_collisions,
                "controlled_rear_ends": self.controlled_rear_ends,
                "with_persons": self.collisions_with_persons,
                "first": self.first_collision,
            },
            "teleports": {"all": self.teleports, "controlled": self.controlled_teleports},
            "emergency_brakings_applied": self.emergency_brakings_applied,
            "zero_gap_reactions": self.zero_gap_reactions,
            "cut_in_relief": self.cut_in_relief,
            "braking_capped": self.braking_capped,
            "virtual_leader_steps": self.virtual_leader_steps,
            "limit_braking_steps": self.limit_braking_steps,
            "yield_steps": self.yield_steps,
            "lane_changes": self.lane_changes,
            "cut_ins": cut_in_summary(self.cut_ins),
        }


def cut_in_summary(cut_ins: list) -> dict:
    """Count and quantiles of the gaps (m) and time headways (gap / own speed, s) that
    cut-ins left in front of controlled vehicles."""
    if not cut_ins:
        return {"count": 0}
    a = np.array(cut_ins, dtype=float)
    gap, v = a[:, 0], a[:, 1]
    moving = v > 1.0
    head = gap[moving] / v[moving]
    q = (0.05, 0.25, 0.5)
    out = {"count": len(cut_ins), "min_gap_m": round(float(gap.min()), 3)}
    out.update({f"gap_m_q{int(100 * p):02d}": round(float(np.quantile(gap, p)), 3) for p in q})
    if head.size:
        out.update({f"headway_s_q{int(100 * p):02d}": round(float(np.quantile(head, p)), 3)
                    for p in q})  # fmt: skip
    return out


# SUMO's collision types of a vehicle with a person (SUMO's collision output documentation).
PERSON_COLLISIONS = frozenset({"crossing", "walkingarea", "sharedLane"})


class Collisions:
    """Collision events from SUMO's per-step list, each (collider, victim) pair once."""

    def __init__(self):
        self._last: set[tuple[str, str]] = set()

    def count(self, counts: Counts, collisions, controlled, leader_of, time: float) -> None:
        """`controlled`: membership test of controlled ids; `leader_of`: id -> the leader the
        vehicle followed in the last step ("" for none)."""
        now = set()
        for c in collisions:
            pair = (c.collider, c.victim)
            now.add(pair)
            if pair in self._last:
                continue  # the same overlap, still there
            counts.collisions += 1
            junction = c.lane.startswith(":")
            counts.collisions_in_junctions += junction
            involved = c.collider in controlled or c.victim in controlled
            counts.controlled_collisions += involved
            rear_end = c.collider in controlled and leader_of(c.collider) == c.victim
            counts.controlled_rear_ends += rear_end
            counts.collisions_with_persons += c.type in PERSON_COLLISIONS
            if counts.first_collision is None:
                counts.first_collision = {
                    "t_s": round(time, 6), "collider": c.collider, "victim": c.victim,
                    "lane": c.lane, "type": c.type, "controlled_involved": involved,
                    "controlled_rear_end": rear_end,
                }  # fmt: skip
        self._last = now


def emergency_applied(v_seen: np.ndarray, v: np.ndarray, emergency: np.ndarray, dt: float):
    """Vehicle-steps whose applied deceleration exceeded emergencyDecel (NaN: just taken)."""
    return int(np.count_nonzero((v_seen - v) > (emergency + 1e-9) * dt))


def cause(api, vid: str, applied: float, last, k: int) -> str:
    """The constraint SUMO's safe speed applied to `vid` (see the module docstring); `last` is
    the previous step's record, in which `vid` has index k."""
    if not last.safe[k]:
        return "other"
    veh = api.vehicle
    v = float(last.v[k])
    leader = last.leaders[k]
    if leader:
        try:
            b_leader = veh.getApparentDecel(leader)
        except api.TraCIException:  # the leader has left
            b_leader = float(last.decel[k])
        gap = float(last.leader_gap[k] - last.min_gap[k])
        vl = v + float(last.leader_dv[k])
        if veh.getFollowSpeed(vid, v, gap, vl, b_leader, leader) <= applied + TOL_BIND:
            return "leader"
    # A red or yellow light within the vType's braking distance (and two steps' way): SUMO
    # stops for it. (By proximity: the speed SUMO applies there need not equal
    # getStopSpeed at the stop line to 1e-6.)
    decel = float(last.decel[k])
    if float(last.light_gap[k]) <= v * v / (2.0 * decel) + 2.0 * v * 0.1 + 5.0:
        return "light"
    if last.allowed[k] <= applied + TOL_BIND or last.limit_near[k]:
        return "speed_limit"
    # SAFE mode away from links with foes (SUMO's sublane model, or "everywhere"): what
    # binds is a vehicle ahead, e.g. one on the vehicle's sublanes that getLeader does not
    # report (controller.py).
    return "junction" if last.near[k] else "leader"


def cut_in(prev_leader: str, prev_gap: float, leader: str, gap: float, kept_lane: bool,
           leader_on_own_lane, lookahead: float) -> bool:  # fmt: skip
    """Whether a vehicle's leader is a cut-in: a new leader on the vehicle's own lane, closer
    than the one before (or than the look-ahead), while the vehicle itself kept its lane (a
    lane change of its own is not one). `leader_on_own_lane()` is asked last (a getter)."""
    return (
        bool(leader)
        and gap < min(prev_gap, 0.9 * lookahead)
        and leader != prev_leader
        and kept_lane
        and leader_on_own_lane()
    )


def cut_ins(counts: Counts, V, r, moved: set, lane_of, lookahead: float) -> np.ndarray:
    """Record the step's cut-ins (`cut_in`) as (gap, own speed, speed difference), and
    remember the step's leaders and gaps. Returns who has a new leader this step."""
    seen = V["gap_seen"]
    # Only a new, closer leader can be one: filtered for all vehicles at once.
    new = (r.leaders != np.array(V.leaders, dtype=object)) & (r.leaders != "")
    for i in np.flatnonzero(new & (r.d < np.minimum(seen, 0.9 * lookahead))).tolist():
        lid = r.leaders[i]
        if cut_in(V.leaders[i], seen[i], lid, r.d[i], i not in moved,
                  lambda lid=lid, i=i: lane_of(lid) == r.lanes[i], lookahead):  # fmt: skip
            counts.cut_ins.append((float(r.d[i]), float(r.v[i]), float(r.dv[i])))
    seen[:] = r.d
    V.leaders[:] = r.leaders
    return new


def applied(counts: Counts, api, V, r, last, step: int, dt: float) -> None:
    """Overrides by cause and emergency brakings, from the speeds SUMO applied (`r.v`)
    against those commanded; `last` is the previous step's record (controller.Frame)."""
    counts.emergency_brakings_applied += emergency_applied(V["v_seen"], r.v, V["emergency"], dt)
    sent = V["sent"]
    off = np.flatnonzero(np.abs(r.v - sent) > TOL_V)  # NaN (nothing commanded) compares False
    if not off.size:
        return
    # The previous step's record lists the vehicles in this step's order unless one left.
    same = last is not None and last.ids == V.ids
    where = {} if same or last is None else last.index()
    counts.overridden += off.size
    for i in off.tolist():
        vid = V.ids[i]
        k = i if same else where.get(vid)
        why = "other" if k is None else cause(api, vid, float(r.v[i]), last, k)
        counts.overridden_by_cause[why] += 1
        if counts.first_override is None:
            counts.first_override = {
                "vehicle": vid, "step": step, "t_s": round(step * dt, 6),
                "commanded_ms": float(sent[i]), "applied_ms": float(r.v[i]), "cause": why,
            }  # fmt: skip
