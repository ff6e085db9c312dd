"""What every model module shares: parameter checks, the kernel record, the vectorising helper."""

import dataclasses
import math

import numba
import numpy as np

from ..errors import ParameterError
from ..units import to_ms


def require(condition: bool, name: str, message: str) -> None:
    if not condition:
        raise ParameterError(f"model parameter {name} {message}")


def require_positive(params, *names: str) -> None:
    for name in names:
        value = getattr(params, name)
        require(math.isfinite(value) and value > 0, name, f"must be > 0 (got {value})")


def require_non_negative(params, *names: str) -> None:
    for name in names:
        value = getattr(params, name)
        require(math.isfinite(value) and value >= 0, name, f"must be >= 0 (got {value})")


def require_probability(params, *names: str) -> None:
    for name in names:
        value = getattr(params, name)
        require(0.0 <= value <= 1.0, name, f"must lie in [0, 1] (got {value})")


def with_overrides(params, overrides: dict):
    """A copy of `params` with `overrides` applied; unknown names are rejected."""
    fields = {f.name: f for f in dataclasses.fields(params)}
    clean = {}
    for key, value in overrides.items():
        if key not in fields:
            known = ", ".join(fields)
            raise ParameterError(
                f"unknown parameter {key!r} for model {params.NAME} (known: {known})"
            )
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ParameterError(f"model parameter {key} must be a number (got {value!r})")
        clean[key] = float(value)
    new = dataclasses.replace(params, **clean)
    new.validate()
    return new


def kernel_record(params, kernel_type):
    """`params` as the kernels read them: a `kernel_type` named tuple of the same names in SI
    (`v_max_kmh` becomes `v_max` in m/s), plus `inv_2sqrt_ab` = 1/(2 sqrt(a_max b)) of
    eq. (2), which the kernels multiply by rather than divide."""
    values = {}
    for name in kernel_type._fields:
        if name == "inv_2sqrt_ab":
            values[name] = 0.5 / math.sqrt(params.a_max * params.b)
        elif hasattr(params, name):
            values[name] = float(getattr(params, name))
        else:
            values[name] = float(to_ms(getattr(params, f"{name}_kmh")))
    return kernel_type(**values)


def vectorise(acceleration):
    """An array version of a scalar njit acceleration kernel, compiled once per kernel."""

    @numba.njit(cache=False, error_model="numpy")
    def accelerations(v, d, dv, T, v_max, P):
        out = np.empty(v.shape[0])
        for i in range(v.shape[0]):
            out[i] = acceleration(v[i], d[i], dv[i], T[i], v_max[i], P)
        return out

    return accelerations
