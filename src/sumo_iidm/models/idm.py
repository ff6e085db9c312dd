"""The Intelligent Driver Model (Treiber, Hennecke & Helbing 2000), constant time gap T.

Deterministic baseline. The desired gap is equation (2) of the paper with T fixed, the
form SUMO's IDM uses (s* = d0 + max(0, vT - v*dv/(2*sqrt(a*b)))), with exponent delta.
"""

from dataclasses import dataclass
from typing import ClassVar, NamedTuple

import numba

from .base import kernel_record, require_non_negative, require_positive, vectorise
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

    def kernel(self) -> "Kernel":
        """The parameters as the kernels read them (`base.kernel_record`)."""
        return kernel_record(self, Kernel)


class Kernel(NamedTuple):
    """The IDM's parameters in SI units, read by name inside the compiled kernels."""

    v_max: float  # m/s
    a_max: float
    b: float
    d0: float
    T: float
    delta: float
    inv_2sqrt_ab: float  # 1/(2 sqrt(a_max b)), eq. (2)


@numba.njit(cache=True, error_model="numpy")
def acceleration(v, d, dv, T, v_max, P):
    """The IDM with the paper's desired gap (2); `v_max` as in 2D-IIDM's kernel."""
    z = desired_gap(v, dv, T, P.d0, P.inv_2sqrt_ab) / d
    return P.a_max * (1.0 - (v / v_max) ** P.delta - z * z)


@numba.njit(cache=True, error_model="numpy")
def switch_probability(v, P):
    return 0.0  # deterministic: T never changes


@numba.njit(cache=True, error_model="numpy")
def new_time_gap(v, r, P):
    return P.T


accelerations = vectorise(acceleration)
