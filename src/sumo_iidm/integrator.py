"""The update rule, written once for both backends.

v(t+dt) = max(v + a*dt, 0) and x(t+dt) = x + (v(t) + v(t+dt))/2 * dt: the ballistic update
that SUMO applies to a speed set with `vehicle.setSpeed` under `--step-method.ballistic`.
`factor` folds an instantaneous speed cut (rubbernecking, Section 3.2) into the same step,
so that the position update sees the speed SUMO is told to drive.
"""

import numba


@numba.njit(cache=True, inline="always", error_model="numpy")
def next_speed(v, a, dt, factor):
    return max(v + a * dt, 0.0) * factor


@numba.njit(cache=True, inline="always", error_model="numpy")
def next_position(x, v, v_next, dt):
    return x + (v + v_next) * 0.5 * dt
