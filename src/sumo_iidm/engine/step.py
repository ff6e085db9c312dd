"""The stepping loop shared by both backends: gaps -> kernel -> time gaps -> integrator.

`stepper(model)` compiles, once per model module, a loop that advances the vehicles
[head, tail) of a `Fleet` by n steps. Vehicles are ordered front first, so the leader of
vehicle i is i-1. The loop runs from the back of the fleet to the front, which lets it
update in place while every vehicle still sees its leader's old state (a parallel update).

The reference engine calls it for many steps at a time; the SUMO controller calls it for one
step and hands the new speeds to SUMO. Either way the same compiled code decides every
number, which is why the backends agree to rounding.
"""

from functools import cache

import numba
import numpy as np

from .. import rng
from ..integrator import next_position, next_speed

# Indices into Fleet.counters.
HEAD, TAIL, COLLISIONS, EVENTS = 0, 1, 2, 3

# Event kinds written to the detector buffer.
FRONT, REAR = 0, 1


@numba.njit(cache=True, inline="always", error_model="numpy")
def detector_position(c, det_pos, ring_length):
    """Position of the c-th detector crossing ahead: det_pos repeats every lap on a ring."""
    n = det_pos.shape[0]
    if ring_length > 0.0:
        return det_pos[c % n] + (c // n) * ring_length
    if c < n:
        return det_pos[c]
    return np.inf


@numba.njit(cache=True, inline="always", error_model="numpy")
def crossing_time(x, v, v_next, p, dt):
    """Time after the step start at which the ballistic path x + v*t + (dv/dt)*t^2/2 reaches p."""
    delta = p - x
    alpha = (v_next - v) / dt
    root = np.sqrt(max(v * v + 2.0 * alpha * delta, 0.0))
    if v + root <= 0.0:
        return dt
    return min(2.0 * delta / (v + root), dt)


@numba.njit(cache=True, error_model="numpy")
def _crossings(
    i,
    kind,
    xi,
    vi,
    v_next,
    x_next,
    t0,
    dt,
    offset,
    next_c,
    at,
    det_pos,
    ring_length,
    ev_det,
    ev_idx,
    ev_kind,
    ev_time,
    ev_speed,
    n_ev,
):
    """Record every detector that vehicle i's front (or rear, offset L_veh) passed this step."""
    n_det = det_pos.shape[0]
    c = next_c[i]
    pos = at[i]
    while x_next >= pos:
        tc = crossing_time(xi, vi, v_next, pos, dt)
        ev_det[n_ev] = c % n_det
        ev_idx[n_ev] = i
        ev_kind[n_ev] = kind
        ev_time[n_ev] = t0 + tc
        ev_speed[n_ev] = vi + (v_next - vi) / dt * tc
        n_ev += 1
        c += 1
        pos = detector_position(c, det_pos, ring_length) + offset
    next_c[i] = c
    at[i] = pos
    return n_ev


def _compile(model):
    acceleration = model.acceleration
    switch_probability = model.switch_probability
    new_time_gap = model.new_time_gap
    stochastic = model.STOCHASTIC

    # Not cached on disk: every model's closure has the same name and line, and numba's
    # cache index could hand one model's loop to another with the same signature.
    @numba.njit(cache=False, error_model="numpy")
    def advance(
        x,
        v,
        T,
        a,
        rubbed,
        keys,
        counters,
        step0,
        n_steps,
        dt,
        P,
        L_veh,
        ring_length,
        road_end,
        bottleneck,
        leader_speed,
        det_pos,
        next_front,
        next_rear,
        front_at,
        rear_at,
        ev_det,
        ev_idx,
        ev_kind,
        ev_time,
        ev_speed,
    ):
        head = counters[HEAD]
        tail = counters[TAIL]
        n_ev = counters[EVENTS]
        capacity = ev_det.shape[0]
        n_det = det_pos.shape[0]
        bn_start, bn_end, gamma, keep = bottleneck[0], bottleneck[1], bottleneck[2], bottleneck[3]
        prescribed = leader_speed.shape[0] > 0
        done = 0
        for s in range(n_steps):
            if head >= tail:
                break
            # Each vehicle can add at most two events a detector; stop before overflow.
            if n_det > 0 and capacity - n_ev < 2 * (tail - head) + 2:
                break
            step = step0 + s
            t0 = step * dt
            off_r1 = rng.offset(step, rng.R1)
            # On a ring the front vehicle follows the last one, a lap ahead.
            x_lead = x[tail - 1] + ring_length if ring_length > 0.0 else np.inf
            v_lead = v[tail - 1] if ring_length > 0.0 else 0.0
            for i in range(tail - 1, head - 1, -1):
                xi = x[i]
                vi = v[i]
                if i > head:
                    x_lead_i = x[i - 1]
                    v_lead_i = v[i - 1]
                else:
                    x_lead_i = x_lead
                    v_lead_i = v_lead
                factor = 1.0
                if prescribed and i == 0:
                    # The platoon leader drives its profile exactly (Section 3.3).
                    ai = (leader_speed[step + 1] - vi) / dt
                    v_next = leader_speed[step + 1]
                else:
                    if x_lead_i < np.inf:
                        d = x_lead_i - xi - L_veh
                        dv = v_lead_i - vi
                        if d < 0.0:
                            counters[COLLISIONS] += 1
                    else:
                        d = np.inf
                        dv = 0.0
                    ai = acceleration(vi, d, dv, T[i], P)
                    # Section 3.2: at most one rubbernecking per pass through the zone.
                    if (
                        bn_start <= xi <= bn_end
                        and gamma > 0.0
                        and rubbed[i] == 0
                        and rng.draw(keys[i], step, rng.RUBBERNECK) < gamma
                    ):
                        factor = keep
                        rubbed[i] = 1
                    v_next = next_speed(vi, ai, dt, factor)
                if stochastic:
                    # Equations (3)/(5), decided on the speed at time t.
                    p = switch_probability(vi, P)
                    if p > 0.0 and rng.draw_at(keys[i], off_r1) < p:
                        T[i] = new_time_gap(vi, rng.draw(keys[i], step, rng.R), P)
                x_next = next_position(xi, vi, v_next, dt)
                if x_next >= front_at[i]:
                    # Rare: only a vehicle crossing a detector pays for this.
                    n_ev = _crossings(
                        i,
                        FRONT,
                        xi,
                        vi,
                        v_next,
                        x_next,
                        t0,
                        dt,
                        0.0,
                        next_front,
                        front_at,
                        det_pos,
                        ring_length,
                        ev_det,
                        ev_idx,
                        ev_kind,
                        ev_time,
                        ev_speed,
                        n_ev,
                    )
                if x_next >= rear_at[i]:
                    n_ev = _crossings(
                        i,
                        REAR,
                        xi,
                        vi,
                        v_next,
                        x_next,
                        t0,
                        dt,
                        L_veh,
                        next_rear,
                        rear_at,
                        det_pos,
                        ring_length,
                        ev_det,
                        ev_idx,
                        ev_kind,
                        ev_time,
                        ev_speed,
                        n_ev,
                    )
                a[i] = ai
                x[i] = x_next
                v[i] = v_next
            # The front vehicle leaves the open road once past its end (Section 3.2).
            while head < tail and x[head] > road_end:
                head += 1
            done += 1
        counters[HEAD] = head
        counters[EVENTS] = n_ev
        return done

    return advance


@cache
def stepper(model):
    """The compiled stepping loop for a model module (compiled on first use)."""
    return _compile(model)


@numba.njit(cache=True, error_model="numpy")
def first_detector_index(x, offset, det_pos, ring_length):
    """For each vehicle, the index of the first detector crossing still ahead of x - offset."""
    n = det_pos.shape[0]
    out = np.zeros(x.shape[0], dtype=np.int64)
    if n == 0:
        return out
    for i in range(x.shape[0]):
        p = x[i] - offset
        if ring_length > 0.0:
            lap = np.floor(p / ring_length)
            c = np.int64(lap) * n
            while detector_position(c, det_pos, ring_length) <= p:
                c += 1
            while c > 0 and detector_position(c - 1, det_pos, ring_length) > p:
                c -= 1
        else:
            c = np.searchsorted(det_pos, p, side="right")
        out[i] = c
    return out


@numba.njit(cache=True, error_model="numpy")
def detector_positions(c, det_pos, ring_length):
    out = np.empty(c.shape[0])
    for i in range(c.shape[0]):
        out[i] = detector_position(c[i], det_pos, ring_length) if det_pos.shape[0] else np.inf
    return out
