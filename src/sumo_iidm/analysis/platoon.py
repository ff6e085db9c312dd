"""Platoon analysis of the car-following experiment (paper Section 3.3, Figs 6 and 7).

- `oscillation_window`: the time over which the spread is measured: the late half of the
  run (what the platoon settles to, as on the ring), inside the leader's steady driving
  and after every car has started. Deterministic models carry a start-up transient down
  the platoon for minutes (SUMO's Krauss at 50 km/h until ~300 s): measured from the
  leader's first steady second, that transient alone "grows" along the platoon.
- `speed_std_by_car`: the standard deviation of each car's speed (km/h) over a window;
  car 1 is the leader, car n+1 follows car n.
- `growth_shape`: whether and how the spread grows along the platoon. First the growth
  itself: sigma_N - sigma_2 (last car minus the first follower: the leader's own spread is
  that of its prescribed profile) must reach `MIN_GROWTH_KMH`, or the run is labelled
  "no oscillation", which never counts as concave or linear growth. Then the shape, by the
  *chord index* over cars 2..N

      C = mean_n(sigma_n - chord_n) / (sigma_N - sigma_2),

  where chord_n is the straight line from (2, sigma_2) to (N, sigma_N). Concave growth lies
  above its chord (C > 0; sqrt-like growth gives about +0.17), linear growth on it (C = 0),
  convex growth below it (C < 0; quadratic growth gives about -0.17): "concave" for
  C > tolerance, "convex" for C < -tolerance, else "linear". Because it averages over every
  car, C is far less sensitive to noise than second differences; the mean second
  difference of sigma and the curvature of a quadratic fit, both normalised by the total
  rise per car, are reported alongside (`concavity`).
- `plot_spacetime`: speed (colour, km/h) as a function of time and car number (Fig 7).
"""

from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..io import save_figure
from ..units import to_kmh


def car_order(traj: pd.DataFrame, t: float | None = None) -> np.ndarray:
    """Vehicle ids front first (car 1 = leader), by position at time t (default: first)."""
    times = traj["t"].to_numpy()
    t = times.min() if t is None else times[np.argmin(np.abs(times - t))]
    at = traj[traj["t"] == t]
    return at.sort_values("x", ascending=False)["id"].to_numpy()


def leader_steady_interval(
    traj: pd.DataFrame, leader_id, tol_kmh: float = 2.0
) -> tuple[float, float]:
    """The longest interval in which the leader stays within tol_kmh of its final speed.

    The final speed is the median over the last quarter of the run: in the experiment the
    leader accelerates from standstill and then holds its prescribed speed v_l.
    """
    lead = traj[traj["id"] == leader_id].sort_values("t")
    t = lead["t"].to_numpy()
    v = to_kmh(lead["v"].to_numpy())
    target = np.median(v[t >= t[0] + 0.75 * (t[-1] - t[0])])
    ok = np.abs(v - target) <= tol_kmh
    d = np.diff(np.concatenate(([0], ok.astype(np.int8), [0])))
    starts, ends = np.flatnonzero(d == 1), np.flatnonzero(d == -1)
    k = int(np.argmax(ends - starts))
    return float(t[starts[k]]), float(t[ends[k] - 1])


LATE_FRACTION = 0.5  # the spread is measured over the last half of the run
MIN_WINDOW_S = 120.0  # several oscillation periods (about a minute each in Fig. 7)


def oscillation_window(
    traj: pd.DataFrame,
    order: np.ndarray | None = None,
    tol_kmh: float = 2.0,
    late_fraction: float = LATE_FRACTION,
    min_window_s: float = MIN_WINDOW_S,
) -> tuple[float, float]:
    """(t0, t1): the last `late_fraction` of the run, inside the leader's steady interval and
    after the last car first came within tol_kmh of the leader's speed (it has started).

    Raises ValueError when no such window of at least `min_window_s` exists: a platoon still
    starting, a leader that never held its speed, or a run too short to tell.
    """
    order = car_order(traj) if order is None else np.asarray(order)
    t = traj["t"].to_numpy()
    t_first, t_last = float(t.min()), float(t.max())
    lead0, lead1 = leader_steady_interval(traj, order[0], tol_kmh)
    target = to_kmh(traj.loc[(traj["id"] == order[0]).to_numpy() & (t >= lead0), "v"].median())
    # (at walking pace "within tol_kmh" would include standing still)
    near = traj[(to_kmh(traj["v"].to_numpy()) >= max(target - tol_kmh, 0.5 * target))]
    first_near = near.groupby("id")["t"].min().reindex(order)
    if first_near.isna().any():
        car = int(np.flatnonzero(first_near.isna().to_numpy())[0]) + 1
        raise ValueError(f"car {car} never reaches the leader's speed: the platoon never started")
    t0 = max(lead0, float(first_near.max()), t_last - late_fraction * (t_last - t_first))
    t1 = lead1
    if t1 - t0 < min_window_s:
        raise ValueError(
            f"no steady window of {min_window_s:g} s (leader steady {lead0:g}-{lead1:g} s, "
            f"last car started at {float(first_near.max()):g} s)"
        )
    return t0, t1


def speed_std_by_car(
    traj: pd.DataFrame,
    window: tuple[float, float] | None = None,
    order: np.ndarray | None = None,
) -> pd.DataFrame:
    """Per car (1 = leader): id, std and mean of speed in km/h over `window` (s).

    Without a window, `oscillation_window` is used.
    """
    order = car_order(traj) if order is None else np.asarray(order)
    if window is None:
        window = oscillation_window(traj, order)
    t = traj["t"].to_numpy()
    sel = traj[(t >= window[0]) & (t <= window[1])]
    g = to_kmh(sel["v"]).groupby(sel["id"])
    # ddof=0: the spread of the samples themselves, as in the experiment's figures
    stats = pd.DataFrame({"std_kmh": g.std(ddof=0), "mean_kmh": g.mean()}).reindex(order)
    return pd.DataFrame(
        {
            "car": np.arange(1, len(order) + 1),
            "id": order,
            "std_kmh": stats["std_kmh"].to_numpy(),
            "mean_kmh": stats["mean_kmh"].to_numpy(),
        }
    )


@dataclass
class Concavity:
    chord_index: float  # > 0 concave, 0 linear, < 0 convex (module docstring)
    second_difference: float  # mean second difference of std / mean increment per car
    quadratic_curvature: float  # fitted c * (N - 1)^2 / rise: +1 pure quadratic, < 0 concave
    concave_or_linear: bool
    tolerance: float

    def as_dict(self) -> dict:
        return {
            k: (bool(v) if isinstance(v, bool | np.bool_) else float(v))
            for k, v in vars(self).items()
        }


def concavity(std: np.ndarray, tolerance: float = 0.05, first_car: int = 1) -> Concavity:
    """Concavity of the growth of std along the platoon, from car `first_car` on.

    `first_car` > 1 leaves out the leader (whose std is only its own noise) if wanted.
    """
    s = np.asarray(std, dtype=float)[first_car - 1 :]
    if s.size < 3:
        raise ValueError("concavity needs at least three cars")
    n = np.arange(s.size, dtype=float)
    rise = s[-1] - s[0]
    if rise <= 0:
        raise ValueError("the standard deviation does not grow along the platoon")
    chord = s[0] + rise * n / n[-1]
    chord_index = float(np.mean(s - chord) / rise)
    per_car = rise / n[-1]
    second = float(np.mean(np.diff(s, 2)) / per_car)
    c = np.polyfit(n, s, 2)[0]
    return Concavity(
        chord_index=chord_index,
        second_difference=second,
        quadratic_curvature=float(c * n[-1] ** 2 / rise),
        concave_or_linear=chord_index >= -tolerance,
        tolerance=tolerance,
    )


MIN_GROWTH_KMH = 1.0  # sigma_N - sigma_2 below this: "no oscillation" (see the docstring)
CHORD_TOLERANCE = 0.05
GROWING = ("concave", "linear")  # the paper's "concave/linear way along the platoon"


@dataclass
class GrowthShape:
    label: str  # "concave", "linear", "convex" or "no oscillation"
    growth_kmh: float  # sigma_N - sigma_2
    min_growth_kmh: float
    concavity: Concavity | None  # None for "no oscillation"

    def as_dict(self) -> dict:
        return {
            "label": self.label,
            "growth_kmh": float(self.growth_kmh),
            "min_growth_kmh": float(self.min_growth_kmh),
            "concavity": None if self.concavity is None else self.concavity.as_dict(),
        }


def growth_shape(
    std_kmh: np.ndarray,
    min_growth_kmh: float = MIN_GROWTH_KMH,
    tolerance: float = CHORD_TOLERANCE,
) -> GrowthShape:
    """Label the spread along the platoon (car 1 = leader): no oscillation, or the shape.

    A flat spread, or one that shrinks, is "no oscillation" however it curves: "concave or
    linear" is true of a flat line too, and the claim is about oscillations that grow.
    """
    s = np.asarray(std_kmh, dtype=float)
    if s.size < 4 or not np.all(np.isfinite(s)):
        raise ValueError("the shape needs a finite spread for the leader and three followers")
    growth = float(s[-1] - s[1])
    if not growth >= min_growth_kmh:
        return GrowthShape("no oscillation", growth, min_growth_kmh, None)
    c = concavity(s, tolerance=tolerance, first_car=2)
    if c.chord_index > tolerance:
        label = "concave"
    elif c.chord_index < -tolerance:
        label = "convex"
    else:
        label = "linear"
    return GrowthShape(label, growth, min_growth_kmh, c)


def plot_spacetime(
    traj: pd.DataFrame,
    path,
    order: np.ndarray | None = None,
    t_range: tuple[float, float] | None = None,
    title: str | None = None,
    v_max_kmh: float | None = None,
) -> None:
    """Speed of each car against time (x) and car number (y), as Fig 7; written to PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    order = car_order(traj) if order is None else np.asarray(order)
    df = traj
    if t_range is not None:
        df = df[(df["t"] >= t_range[0]) & (df["t"] <= t_range[1])]
    grid = df.pivot_table(index="id", columns="t", values="v", aggfunc="mean").reindex(order)
    t = grid.columns.to_numpy(dtype=float)
    v = to_kmh(grid.to_numpy())
    cars = np.arange(1, len(order) + 1)
    fig, ax = plt.subplots(figsize=(8, 4.5))
    mesh = ax.pcolormesh(
        t, cars, v, shading="nearest", cmap="jet_r", vmin=0.0, vmax=v_max_kmh or np.nanmax(v)
    )
    fig.colorbar(mesh, ax=ax, label="speed (km/h)")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("car number (1 = leader)")
    if title:
        ax.set_title(title)
    fig.tight_layout()
    save_figure(fig, path, dpi=120)
    plt.close(fig)
