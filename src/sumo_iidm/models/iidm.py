"""The improved IDM (Treiber & Kesting 2013, Traffic Flow Dynamics, section 11.3.6).

Deterministic baseline. Unlike the IDM it keeps the equilibrium gap equal to the desired gap
(no "free-road" softening below it) and has a separate branch for v > v_max, where the
vehicle relaxes to v_max with deceleration bounded by b.
"""

from dataclasses import dataclass
from typing import ClassVar

import numba
import numpy as np

from .base import KMH, require_non_negative, require_positive, vectorise
from .iidm2d import desired_gap

STOCHASTIC = False


@dataclass(frozen=True)
class Params:
    NAME: ClassVar[str] = "iidm"
    v_max_kmh: float = 120.0
    a_max: float = 0.8  # m/s^2
    b: float = 1.5  # m/s^2
    d0: float = 2.0  # m
    T: float = 1.5  # s
    delta: float = 4.0
    L_veh: float = 5.0  # m

    def validate(self) -> None:
        require_positive(self, "v_max_kmh", "a_max", "b", "L_veh", "delta")
        require_non_negative(self, "d0", "T")

    def kernel(self) -> tuple:
        return (
            self.v_max_kmh * KMH,
            self.a_max,
            self.b,
            self.d0,
            self.T,
            self.delta,
            0.5 / np.sqrt(self.a_max * self.b),  # 1/(2 sqrt(a_max b)), eq. (2)
        )


@numba.njit(cache=True, error_model="numpy")
def acceleration(v, d, dv, T, P):
    v_max, a_max, b, d0, _, delta, inv_2sqrt_ab = P
    z = desired_gap(v, dv, T, d0, inv_2sqrt_ab) / d
    if v <= v_max:
        a_free = a_max * (1.0 - (v / v_max) ** delta)
        if z >= 1.0:
            return a_max * (1.0 - z * z)
        if a_free <= 0.0:
            return 0.0  # v == v_max and z < 1: the limit of a_free*(1 - z**(2a/a_free))
        return a_free * (1.0 - z ** (2.0 * a_max / a_free))
    a_free = -b * (1.0 - (v_max / v) ** (a_max * delta / b))
    if z >= 1.0:
        return a_free + a_max * (1.0 - z * z)
    return a_free


@numba.njit(cache=True, error_model="numpy")
def switch_probability(v, P):
    return 0.0


@numba.njit(cache=True, error_model="numpy")
def new_time_gap(v, r, P):
    return P[4]


accelerations = vectorise(acceleration)
