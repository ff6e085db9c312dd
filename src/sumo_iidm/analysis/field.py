"""The space-time speed field: trajectories binned into (time, position) cells.

This is what the paper's Figs 2, 4 and 5 show, what `spacetime.png` draws and what the
classifier reads.
"""

from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..units import to_kmh


@dataclass
class Field:
    t_edges: np.ndarray  # s, length nt + 1
    x_edges: np.ndarray  # m, length nx + 1
    speed_kmh: np.ndarray  # (nt, nx): mean speed of the samples in each cell, NaN if none
    count: np.ndarray  # (nt, nx): samples per cell

    @property
    def t(self) -> np.ndarray:
        return 0.5 * (self.t_edges[1:] + self.t_edges[:-1])

    @property
    def x(self) -> np.ndarray:
        return 0.5 * (self.x_edges[1:] + self.x_edges[:-1])


def speed_field(
    traj: pd.DataFrame,
    t_bin_s: float,
    x_bin_m: float,
    x_range: tuple[float, float],
    t_range: tuple[float, float] | None = None,
) -> Field:
    """Bin samples (columns t in s, x in m, v in m/s) into cells of t_bin_s by x_bin_m."""
    if t_range is None:
        t_range = (float(traj["t"].min()), float(traj["t"].max()) + t_bin_s)
    nt = max(1, int(np.ceil((t_range[1] - t_range[0]) / t_bin_s - 1e-9)))
    nx = max(1, int(np.ceil((x_range[1] - x_range[0]) / x_bin_m - 1e-9)))
    t_edges = t_range[0] + t_bin_s * np.arange(nt + 1)
    x_edges = x_range[0] + x_bin_m * np.arange(nx + 1)
    t = traj["t"].to_numpy()
    x = traj["x"].to_numpy()
    v = to_kmh(traj["v"].to_numpy())
    bins = (t_edges, x_edges)
    count, _, _ = np.histogram2d(t, x, bins=bins)
    total, _, _ = np.histogram2d(t, x, bins=bins, weights=v)
    with np.errstate(invalid="ignore", divide="ignore"):
        speed = np.where(count > 0, total / count, np.nan)
    return Field(t_edges, x_edges, speed, count)
