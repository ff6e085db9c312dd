"""What the road ahead asks of the controlled vehicles, for all of them at once each step.

- `obstacles` and `lights`: standing virtual leaders at stops, lane ends and red or yellow
  lights;
- `limits_ahead`: braking at the model's b for a lower speed limit ahead;
- `above_limit`: braking at b for a limit lowered under the vehicle;
- `relieve_cut_ins`: braking at decel behind a new leader that is not closing in;
- `cap_braking`: no vehicle brakes harder than its vType's emergencyDecel;
- `speed_modes`: SAFE near links with foes, FREE elsewhere (controller.py says why).

`V` is the plugin's `Vehicles`, `r` the step's `sense.Readings`, `ahead` its `Ahead`.
"""

import numba
import numpy as np

from .ahead import RED_CODE, YELLOW_CODE
from .vtype_settings import headway_free, headway_safe

FREE_MODE = 32  # every SUMO check off: the commanded speed is applied exactly
SAFE_MODE = 25  # bits 0, 3, 4: SUMO's safe speed, right of way, braking at red lights
SUMO_SPEED_MODE = 31  # SUMO's default, bits 0-4: what a vehicle gets back (Plugin.detach)
# SAFE from this far before a link with foes: the vType's braking distance, plus the way
# of SAFE_S seconds and SAFE_M metres, so that SUMO's own approach logic is in force in time.
SAFE_S, SAFE_M = 1.0, 10.0
RIGHT_OF_WAY = ("junctions", "everywhere", "none")  # where SAFE mode applies (Plugin)


def obstacles(V, ahead, r, lookahead: float):
    """The gap to the nearest stop or lane end (inf: none within the look-ahead), and the
    gap to a red or yellow light the vehicle could stop for (inf: none)."""
    pos, v = r.pos, r.v
    # The model stands d0 behind a standing leader: a stop's obstacle lies d0 past its end,
    # so that the front bumper comes to rest at the stop position.
    gap = np.minimum(V["lane_end_at"] - pos, V["stop_at"] - pos + V["d0"])
    gap[gap > lookahead] = np.inf
    dist = V["tls_at"] - pos
    # A light's state is read where the vehicle could need to stop for it: within twice its
    # stopping distance at the model's b, plus 2 s and 20 m.
    near = dist <= np.minimum(v * v / V["b"] + 2.0 * v + 20.0, lookahead)
    code = ahead.lights.codes(V, near)
    # Yellow can stop a vehicle that can brake to the line with its decel, red one that can
    # with its emergencyDecel.
    vv = 0.5 * v * v
    stops = ((code == RED_CODE) & (vv <= V["emergency"] * dist)) | (
        (code == YELLOW_CODE) & (vv <= V["decel"] * dist)
    )
    return gap, np.where(stops & near, dist, np.inf)


def lights(V, accelerations, v, d, v_max, obstacle, light_gap) -> None:
    """A red or yellow light joins the standing obstacles (in place) where the model stops
    for it braking at most with the vType's decel, or has begun to stop for it. Where it
    cannot, a yellow light is passed, and SUMO's safe speed (SAFE mode near every light)
    holds the vehicle at a red one with SUMO's own braking: the model's reaction to an
    obstacle that appears close would be far harder than needed (for 2D-IIDM at 9 m/s, 12 m
    before the line, -16 m/s^2 where 3.5 m/s^2 stop the vehicle)."""
    stopping = V["light_stop"]
    cand = np.flatnonzero(light_gap < d)
    if cand.size:
        ghost = accelerations(cand, v, light_gap, -v, v_max)
        cand = cand[(ghost >= -V["decel"][cand]) | stopping[cand]]
    stopping[:] = False
    stopping[cand] = True
    obstacle[cand] = np.minimum(obstacle[cand], light_gap[cand])


def ease_standing(V, v, pos, d, virtual, a_real, a, v_next, dt: float) -> None:
    """Where the end of a lane the route must leave appears close, so that in the step it
    begins to bind as a standing virtual leader the model brakes harder than the vType's
    decel, brake instead (in place) with the constant deceleration that stops the vehicle d0
    before it, where the model itself would stand, until it no longer binds. It appears close
    when the leader in front of it changes lanes, and the model's reaction to a standing car
    that appears there is far harder than needed (city seed 1, 14.5 m/s with a lane end 36 m
    ahead: -7.4 m/s^2 where 3.1 stop the vehicle). Never gentler than the real leader asks
    for, nor than the model asks. A lane end the model has followed from afar is the model's
    to the end; stops are SUMO's to serve at their position, lights have their own rule."""
    was, easing = V["was_virtual"], V["easing"]
    lane_end = virtual & (d == V["lane_end_at"] - pos)  # the obstacle that binds is the end
    start = lane_end & ~was & (a < -V["decel"])
    easing[:] = lane_end & (easing | start)
    was[:] = lane_end
    if not easing.any():
        return
    i = np.flatnonzero(easing)
    room = np.maximum(d[i] - V["d0"][i], 0.1)
    need = v[i] * v[i] / (2.0 * room)
    eased = np.minimum(np.maximum(a[i], -need), a_real[i])
    v_next[i] = np.maximum(v[i] + eased * dt, 0.0)
    a[i] = (v_next[i] - v[i]) / dt


def limits_ahead(V, ahead, r, a, v_next, dt: float):
    """Brake for a lower speed limit ahead (a turn, a zone) at the model's b, in place in `a`
    and `v_next`: the constant deceleration that reaches the limit v_L at its start, s
    ahead, is (v^2 - v_L^2) / (2 s); a vehicle begins to brake at it in the step after which
    it would exceed b, so that it never does, and goes on until it has reached v_L. Returns
    (braked, within the vType's braking distance). The limit is its lane's as the last
    refresh or check read it (`ahead.lane_limits`)."""
    n = r.v.shape[0]
    used, near = np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
    _limits_ahead(r.v, V["limit_at"] - r.pos, V["b"], V["decel"], V["limit_lane"],
                  ahead.lane_limits(), V["speed_factor"], V["v_cap"], dt, V["limit_brake"],
                  a, v_next, used, near)  # fmt: skip
    return used, near


@numba.njit(cache=True, error_model="numpy")
def _limits_ahead(v, s, b, decel, lane, lane_max, speed_factor, v_cap, dt, braking, a, v_next,
                  used, near):  # fmt: skip
    """limits_ahead for each vehicle: at speed v, s before the start of its limit lane
    (`lane`, whose limit is `lane_max[lane]`; -1: none), braking for it since an earlier step
    (`braking`, in place)."""
    for i in range(v.shape[0]):
        vi, si = v[i], s[i]
        # Farther than the stopping distance at b, no limit asks for braking at b yet.
        if not (np.isfinite(si) and si > 0.0 and si <= vi * vi / (2.0 * b[i]) + 2.0 * vi * dt):
            braking[i] = False
            continue
        limit = lane_max[lane[i]] if lane[i] >= 0 else np.inf
        v_lim = min(limit * speed_factor[i], v_cap[i])
        if not vi > v_lim:
            braking[i] = False
            continue
        dv2 = vi * vi - v_lim * v_lim
        need = dv2 / (2.0 * si)
        # (past the limit's start within the step: braking now, whatever it takes)
        need_next = dv2 / (2.0 * (si - vi * dt)) if si > vi * dt else np.inf
        braking[i] = need_next >= b[i] or braking[i]
        if braking[i]:
            v_b = max(vi - need * dt, min(v_lim, vi))
            if v_b < v_next[i]:
                v_next[i] = v_b
                a[i] = (v_b - vi) / dt
                used[i] = True
        # Where SUMO's own braking for the limit (at the vType's decel) could bind.
        near[i] = dv2 >= 2.0 * decel[i] * (si - 2.0 * vi * dt)


def above_limit(V, v, d, dv, v_max, a, v_next, accelerations, dt: float) -> np.ndarray:
    """A vehicle above its allowed speed (its lane's limit lowered under it through TraCI, a
    variable speed sign) slows down at the model's b, as for a limit ahead, unless its
    leader asks for more. Eq. (4)'s free-road term alone would brake at a_max((v/v_max)^4 -
    1): -12 m/s^2 at twice the limit, which the paper's fixed v_max never meets. In place;
    returns who was eased. (`accelerations` at v_max = v is the leader's term alone.)"""
    b = V["b"]
    idx = np.flatnonzero((v > v_max) & (a < -b))
    if not idx.size:
        return np.zeros(v.shape[0], dtype=bool)
    a_leader = accelerations(idx, v, d, dv, v)
    want = np.maximum(a[idx], np.minimum(-b[idx], a_leader))
    eased = np.zeros(v.shape[0], dtype=bool)
    eased[idx] = want > a[idx]
    a[idx] = want
    v_next[idx] = np.maximum(v[idx] + want * dt, 0.0)
    return eased


def relieve_cut_ins(V, fresh, virtual, v, d, dv, a, v_next, dt: float,
                    closing: bool = False) -> int:  # fmt: skip
    """Behind a new leader that is not closing in (its speed at least the own) no vehicle
    brakes harder than its vType's decel. SUMO's lane changer accepts a gap in front of a
    vehicle that is braking anyway by its braking alone, without tau (`getSecureGap`): a
    yielding 2D-IIDM driver was cut in front of at 2.2 m, where eq. (4) asks for about
    -14 m/s^2 while the gap grows. Such a driver brakes at decel (as SUMO's own models do),
    and the model's braking holds again once that leader closes in. `fresh`: the vehicles whose
    real leader is new since the model last asked for no more than decel (cleared here).
    `closing`: behind a new leader that closes in too, where SUMO's safe speed caps every
    vehicle and has seen that leader before getLeader reports it (the sublane model: a
    vehicle drifting across the lane border is on the sublanes behind it, and becomes its
    getLeader only once its centre crosses; traced on the arterial, SUMO's safe speed braking
    at 0.2-1.6 m/s^2 for it, then eq. (4) at emergencyDecel for a leader 5.6 m ahead). SUMO's
    safe speed brakes harder wherever that is needed. In place; returns the count of
    vehicles relieved."""
    decel = V["decel"]
    fresh &= ~virtual & (d > 0.0)
    fresh[a >= -decel] = False
    hit = fresh if closing else fresh & (dv >= 0.0)
    if not hit.any():
        return 0
    a[hit] = -decel[hit]
    v_next[hit] = np.maximum(v[hit] - decel[hit] * dt, 0.0)
    return int(np.count_nonzero(hit))


def cap_braking(V, v, a, v_next, overlap, rubberneck, dt: float) -> int:
    """No vehicle brakes harder than its vType's emergencyDecel (in place): the car cannot,
    and SUMO's own models are bounded the same way. A vehicle with a gap of 0 m or less
    (`overlap`) brakes with it. A rubbernecking's cut of the speed by phi (Section 3.2,
    `rubberneck` the factor 1 - phi) comes on top. Returns the count of vehicles whose
    model asked for more (e.g. 2D-IIDM behind a faster leader it changed lanes in front of,
    at 1 m: -73 m/s^2); a vehicle that could not stop in time collides, and SUMO sees that."""
    floor = np.maximum(v - V["emergency"] * dt, 0.0) * rubberneck
    capped = (v_next < floor) | overlap
    if not capped.any():
        return 0
    v_next[capped] = floor[capped]
    a[capped] = (floor[capped] - v[capped]) / dt
    return int(np.count_nonzero(capped & ~overlap))


def near_conflict(V, r) -> np.ndarray:
    """Whether a link with foes is within reach (the vType's braking distance, SAFE_S and
    SAFE_M) or the vehicle is inside such a junction. A vehicle in SAFE mode keeps the reach
    of the highest speed it had in it: SUMO's safe speed slows it down, and a reach from the
    current speed shrinks faster than the distance to the link, so it would leave SAFE mode
    the next step, speed up in FREE mode, and be braked harder in the next SAFE one (traced
    on an OSM motorway ramp that joins without an acceleration lane: SAFE and FREE in turn
    for 1 s, SUMO's braking growing from 5.8 to 9.1 m/s^2)."""
    v = r.v
    hold = V["v_hold"]
    hold[:] = np.where(V["safe"], np.maximum(hold, v), v)
    reach = hold * hold / (2.0 * V["decel"]) + hold * SAFE_S + SAFE_M
    return V["in_conflict"] | (V["conflict_at"] - r.pos <= reach)


def speed_modes(api, V, near, right_of_way: str) -> np.ndarray:
    """SAFE where a link with foes is near (`near`, near_conflict) ("junctions"), or
    everywhere one of them; switches the vehicles whose mode changes, with their SUMO
    headway (membership.Group)."""
    safe = V["safe"]
    if right_of_way == "none":
        return safe.copy()
    want = np.ones(len(V), dtype=bool) if right_of_way == "everywhere" else near
    mode, ids = api.vehicle.setSpeedMode, V.ids
    for i in np.flatnonzero(want != safe).tolist():
        mode(ids[i], SAFE_MODE if want[i] else FREE_MODE)
        (headway_safe if want[i] else headway_free)(api, V, i)
    safe[:] = want
    # A copy: the per-slot column moves rows when a vehicle leaves, and the next step's
    # accounting reads this step's modes by this step's order.
    return safe.copy()
