"""The space-time speed plot of Figs 2, 4 and 5: time on x, position on y, speed as colour."""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pyarrow.parquet as pq

from ..io import save_figure
from ..units import to_kmh

_MAX_POINTS = 1_500_000


def draw(ax, t, x, v_kmh, v_max_kmh: float, title: str = ""):
    """Scatter every recorded sample; returns the mappable for a colour bar."""
    sc = ax.scatter(
        t,
        x / 1000.0,
        c=v_kmh,
        s=0.5,
        marker="s",
        linewidths=0,
        cmap="jet_r",
        vmin=0.0,
        vmax=v_max_kmh,
        rasterized=True,
    )
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("position x (km)")
    if title:
        ax.set_title(title, fontsize=10)
    return sc


def load_samples(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    table = pq.read_table(path, columns=["t", "x", "v"])
    t = table["t"].to_numpy()
    x = table["x"].to_numpy()
    v = to_kmh(table["v"].to_numpy())
    if t.size > _MAX_POINTS:  # thin evenly in time, keeping whole snapshots
        times = np.unique(t)
        keep_every = int(np.ceil(t.size / _MAX_POINTS))
        mask = np.isin(t, times[::keep_every])
        t, x, v = t[mask], x[mask], v[mask]
    return t, x, v


def plot_run(traj_path: Path, out_png: Path, v_max_kmh: float, title: str, region_m) -> None:
    t, x, v = load_samples(traj_path)
    fig, ax = plt.subplots(figsize=(8, 4.5), constrained_layout=True)
    mappable = draw(ax, t, x, v, v_max_kmh, title)
    ax.set_ylim(region_m[0] / 1000.0, region_m[1] / 1000.0)
    if t.size:
        ax.set_xlim(float(t.min()), float(t.max()))
    fig.colorbar(mappable, ax=ax, label="speed (km/h)")
    save_figure(fig, out_png, dpi=130)
    plt.close(fig)
