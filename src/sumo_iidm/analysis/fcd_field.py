"""The space-time speed field of a road in a SUMO network, from SUMO's own fcd output.

A road here is a chain of lanes (e.g. a motorway's two through lanes along its route) with,
for each lane, where it starts along the road (`offset_m`): a sample on lane `l` at lane
position `pos` lies at x = offset_m[l] + pos. The field is the mean speed of the samples in
each (time, position) cell, as `field.speed_field` bins trajectories; samples on lanes that
are not part of the road (a ramp, an acceleration lane, junction internal lanes) are left
out.

SUMO writes the fcd (`--fcd-output X.parquet`, `--device.fcd.period`, attributes lane, pos
and speed) in Parquet; it is read in record batches and added into the cell sums, so that
memory holds the cells and one batch, never the whole table. `first_seen` reads the same
file for when each vehicle first reached a set of lanes (memory: one entry per vehicle).
"""

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError, RunError
from ..units import to_kmh
from .field import Field

# the columns SUMO's Parquet fcd output gives `timestep time` and the vehicle's lane, pos, speed
COLUMNS = ("timestep_time", "vehicle_lane", "vehicle_pos", "vehicle_speed")
BATCH_ROWS = 1 << 16


@dataclass(frozen=True)
class Grid:
    """The cells: `t_edges` (s) by `x_edges` (m)."""

    t_edges: np.ndarray
    x_edges: np.ndarray

    @classmethod
    def regular(cls, t_range, t_bin_s: float, x_range, x_bin_m: float) -> "Grid":
        nt = max(1, int(np.ceil((t_range[1] - t_range[0]) / t_bin_s - 1e-9)))
        nx = max(1, int(np.ceil((x_range[1] - x_range[0]) / x_bin_m - 1e-9)))
        return cls(
            t_range[0] + t_bin_s * np.arange(nt + 1), x_range[0] + x_bin_m * np.arange(nx + 1)
        )


def _open(path: Path, columns):
    import pyarrow as pa
    import pyarrow.parquet as pq

    try:
        source = pq.ParquetFile(path)
    except (OSError, pa.ArrowException) as exc:
        raise InputError(f"cannot read fcd output {path}: {exc}") from None
    missing = set(columns) - set(source.schema_arrow.names)
    if missing:
        raise InputError(f"fcd output {path} lacks {sorted(missing)}")
    return source.iter_batches(batch_size=BATCH_ROWS, columns=list(columns))


def first_seen(path: Path, lanes) -> dict[str, float]:
    """Vehicle id -> the first fcd time (s) at which it was on one of `lanes`."""
    import pyarrow as pa
    import pyarrow.compute as pc

    value_set = pa.array(sorted(lanes))
    out: dict[str, float] = {}
    for batch in _open(path, ("timestep_time", "vehicle_id", "vehicle_lane")):
        on = pc.is_in(batch.column("vehicle_lane"), value_set=value_set)
        part = batch.filter(on).to_pandas()
        for vid, t in part.groupby("vehicle_id", sort=False)["timestep_time"].min().items():
            if t < out.get(vid, np.inf):
                out[vid] = float(t)
    return out


def field_from_fcd(path: Path, offset_m: dict[str, float], grid: Grid) -> Field:
    """The mean-speed field of the road whose lanes start at `offset_m` (lane id -> m)."""
    import pyarrow as pa
    import pyarrow.compute as pc

    batches = _open(path, COLUMNS)
    shape = (grid.t_edges.size - 1, grid.x_edges.size - 1)
    count = np.zeros(shape)
    total = np.zeros(shape)
    lanes = pa.array(sorted(offset_m))
    offsets = np.array([offset_m[k] for k in lanes.to_pylist()])
    for batch in batches:
        which = pc.index_in(batch.column("vehicle_lane"), value_set=lanes)
        keep = pc.is_valid(which).to_numpy(zero_copy_only=False)
        if not keep.any():
            continue
        lane = which.to_numpy(zero_copy_only=False)[keep].astype(np.int64)
        t = batch.column("timestep_time").to_numpy()[keep]
        x = offsets[lane] + batch.column("vehicle_pos").to_numpy().astype(float)[keep]
        v = to_kmh(batch.column("vehicle_speed").to_numpy().astype(float)[keep])
        for name, values in (("time", t), ("position", x), ("speed", v)):
            if not np.all(np.isfinite(values)):
                raise RunError(f"fcd output {path} holds a non-finite {name}")
        bins = (grid.t_edges, grid.x_edges)
        count += np.histogram2d(t, x, bins=bins)[0]
        total += np.histogram2d(t, x, bins=bins, weights=v)[0]
    with np.errstate(invalid="ignore", divide="ignore"):
        speed = np.where(count > 0, total / count, np.nan)
    return Field(grid.t_edges.copy(), grid.x_edges.copy(), speed, count)
