"""The Intelligent Driver Model (Treiber, Hennecke & Helbing 2000), constant time gap T.

Deterministic baseline. The desired gap is equation (2) of the paper with T fixed, the
form SUMO's IDM uses (s* = d0 + max(0, vT - v*dv/(2*sqrt(a*b)))), with exponent delta.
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
    NAME: ClassVar[str] = "idm"
    v_max_kmh: float = 120.0
    a_max: float = 0.8  # m/s^2
    b: float = 1.5  # m/s^2
    d0: float = 2.0  # m
    T: float = 1.5  # s; Treiber's highway value, inside both 2D ranges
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
    v_max, a_max, _, d0, _, delta, inv_2sqrt_ab = P
    z = desired_gap(v, dv, T, d0, inv_2sqrt_ab) / d
    return a_max * (1.0 - (v / v_max) ** delta - z * z)


@numba.njit(cache=True, error_model="numpy")
def switch_probability(v, P):
    return 0.0  # deterministic: T never changes


@numba.njit(cache=True, error_model="numpy")
def new_time_gap(v, r, P):
    return P[4]


accelerations = vectorise(acceleration)
