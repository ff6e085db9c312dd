"""The two-dimensional scatter of congested 1-minute loop data: synchronized flow, measured.

Kerner's synchronized flow, and the paper's (Section 1, and Eq. 3: "T1 and T2 ... give
rise to two-dimensional flow-density data in congested steady states"), is congested
traffic whose steady states fill a two-dimensional region of the flow-density plane. A
two-phase model's congested steady states lie on a curve; on a ring at one density, its
homogeneous state is a single point. This module decides, for one ring run, whether its
congested loop data are a point or a region.

Points. Each 1-minute interval of a loop gives a count N, the flow q = N / 60 s, the
harmonic mean speed v of the N vehicles and the density k = q / v
(`fundamental.loop_points`). Where they come from: a run's loops as `fundamental.run_loops`
picks them (SUMO's own E1 loops for SUMO's models, the virtual loops for the paper's).

The measure: the width of the cloud across the rays q = v k. In (ln k, ln q) a miscounted
minute moves along its ray, because q and k both scale with N. So counting noise, whether
Poisson or the +-1 vehicle of regular headways, cannot widen the cloud across the rays,
however large it is; a flow spread compared with a Poisson floor could not tell the
models apart either, because congested counts are far more regular than Poisson (the
dispersion var N / mean N of every model measured on the ring is below 0.5, reported as
`count_dispersion`). The width across the rays is the spread of ln v, i.e. the relative
spread of density at a given flow, taken across the loops in the same minute:

    width^2 = sum over minutes m, loops i of (ln v_mi - mean_i ln v_mi)^2
              / sum over minutes of (loops in the minute - 1)

Across loops, not over time, so that a drift of the whole ring (a homogeneous start still
relaxing to its equilibrium speed) moves every loop alike and does not widen the cloud;
on the stationary rings measured the two differ by a few per cent.

The floor is the width one stationary state would show at the loops' resolution:

- sampling: the harmonic mean of N_i vehicles whose speeds spread by sigma_i within the
  minute scatters by sigma_i / (v_i sqrt(N_i)); sigma_i^2 ~= v_h (v_a - v_h) from the E1
  arithmetic and harmonic mean speeds;
- resolution: a 1-minute count resolves density to one vehicle, 1/N_i relative, with a
  rounding spread 1 / (sqrt(12) N_i). A cloud narrower than that across the rays is a
  segment at the loop's resolution, not a region.

    floor^2 = mean_i [ sigma_i^2 / (N_i v_i^2) + 1 / (12 N_i^2) ]

`index` = width / floor. The run's congested flow is two-dimensional when index >=
`ScatterThresholds.min_index`, over at least `min_intervals` intervals. Measured
(tests/analysis/test_scatter.py, README): 2D-IIDM's synchronized flow scores 2.7-8.2 on
the Fig. 4b ring over 20 seeds and 3.7-11.5 on the Fig. 3 sweep; the deterministic IDM
(reference and SUMO) 0; SUMO's Krauss 0.32-0.46; one stationary state with independent
vehicles about 1. Hence 1.5.

The index detects more than one state at the loops at once, not the absence of a curve:
a deterministic model oscillating without wide moving jams would score high too.

Intervals used on a ring: those of the phase's late window, with at least one vehicle, a
harmonic mean speed below the free-flow threshold (congested), and no wide moving jam
cell within `jam_margin_m` of the loop during the interval (a jam passing a loop is
not synchronized flow, and neither is the acceleration and deceleration zone around it).
"""

from dataclasses import asdict, dataclass

import numpy as np
import pandas as pd

from ..units import to_kmh
from .fundamental import loop_points


@dataclass(frozen=True)
class ScatterThresholds:
    min_index: float = 1.5  # wider across the rays than one stationary state looks
    min_intervals: int = 10  # fewer congested minutes than this: not measured
    jam_margin_m: float = 300.0  # intervals this close to a wide moving jam are left out


def loop_position_m(det_id: str) -> float:
    """The loop's position from its id `loop_<position in m>` (both backends)."""
    return float(det_id.rsplit("_", 1)[-1])


def scatter(iv: pd.DataFrame, th: ScatterThresholds | None = None, L_veh: float = 5.0) -> dict:
    """The width of a set of 1-minute intervals across the rays q = v k, and its floor.

    Only minutes seen by at least two loops count (the width is taken across loops)."""
    th = th or ScatterThresholds()
    p = loop_points(iv, L_veh)
    p = p[p["harmonic_ms"] > 0]
    minute = iv.loc[p.index, "begin"].to_numpy(float)
    loops_then = pd.Series(minute).groupby(minute).transform("size").to_numpy()
    p, minute, loops_then = p[loops_then > 1], minute[loops_then > 1], loops_then[loops_then > 1]
    out = {"n_intervals": len(p), "thresholds": asdict(th)}
    if len(p) < th.min_intervals:
        return {**out, "width": None, "floor": None, "index": None, "two_dimensional": None}
    n = p["count"].to_numpy(float)
    vh = p["harmonic_ms"].to_numpy(float)
    va = p["speed_ms"].to_numpy(float)
    within = np.maximum(va - vh, 0.0) * vh  # sigma^2 of the speeds within each minute
    ln_v = np.log(vh)
    dev = ln_v - pd.Series(ln_v).groupby(minute).transform("mean").to_numpy()
    width = float(np.sqrt(np.sum(dev**2) / np.sum(1.0 - 1.0 / loops_then)))
    floor = float(np.sqrt(np.mean(within / (n * vh**2) + 1.0 / (12.0 * n**2))))
    index = width / floor
    return {
        **out,
        "width": width,
        "floor": floor,
        "index": index,
        "two_dimensional": bool(index >= th.min_index),
        "count_dispersion": float(n.var() / n.mean()),
        "flow_veh_h": float(p["flow_veh_h"].mean()),
        "flow_cv": float(p["flow_veh_h"].std() / p["flow_veh_h"].mean()),
        "speed_kmh": float(p["speed_kmh"].mean()),
        "density_veh_km": float(p["density_veh_km"].mean()),
        "density_cv": float(p["density_veh_km"].std() / p["density_veh_km"].mean()),
    }


def _widen(mask: np.ndarray, reach: int, periodic: bool) -> np.ndarray:
    """Grow a (time, position) mask by `reach` cells either way along the road."""
    grown = mask.copy()
    for k in range(1, reach + 1):
        if periodic:
            grown |= np.roll(mask, k, axis=1) | np.roll(mask, -k, axis=1)
        else:
            grown[:, k:] |= mask[:, :-k]
            grown[:, :-k] |= mask[:, k:]
    return grown


def near_jam(iv: pd.DataFrame, jam: np.ndarray, f, periodic: bool, margin_m: float) -> np.ndarray:
    """Per interval: a wide moving jam cell (mask `jam` on field `f`) lies within margin_m
    of the loop meanwhile."""
    if not jam.any() or iv.empty:
        return np.zeros(len(iv), dtype=bool)
    dx = float(f.x_edges[1] - f.x_edges[0])
    grown = _widen(jam, int(np.ceil(margin_m / dx)), periodic)
    x = np.array([loop_position_m(i) for i in iv["id"]])
    col = np.clip(np.floor((x - f.x_edges[0]) / dx).astype(int), 0, jam.shape[1] - 1)
    # the rows that overlap [begin, end)
    r0 = np.searchsorted(f.t_edges, iv["begin"].to_numpy(float), side="right") - 1
    r1 = np.searchsorted(f.t_edges, iv["end"].to_numpy(float), side="left")
    r0 = np.clip(r0, 0, jam.shape[0] - 1)
    r1 = np.clip(np.maximum(r1, r0 + 1), 1, jam.shape[0])
    return np.array([grown[a:b, c].any() for a, b, c in zip(r0, r1, col)], dtype=bool)


def ring_scatter(
    jam: np.ndarray,
    f,
    loops: pd.DataFrame,
    t_from: float,
    v_free_kmh: float,
    th: ScatterThresholds | None = None,
    L_veh: float = 5.0,
) -> dict:
    """`scatter` of a ring run's congested intervals from t_from on, outside the wide moving
    jams (mask `jam` of the run's field `f`)."""
    iv = loops[loops["begin"] >= t_from - 1e-6]
    out = congested_scatter(iv, jam, f, True, v_free_kmh, th, L_veh)
    return {**out, "t_from_s": float(t_from)}


def congested_scatter(
    iv: pd.DataFrame,
    jam: np.ndarray,
    f,
    periodic: bool,
    v_free_kmh: float,
    th: ScatterThresholds | None = None,
    L_veh: float = 5.0,
) -> dict:
    """`scatter` of the loop intervals `iv` that counted vehicles, ran below the run's
    free-flow threshold and had no wide moving jam cell (mask `jam` of the run's field `f`)
    within `th.jam_margin_m` of the loop meanwhile; with the count left out near jams."""
    th = th or ScatterThresholds()
    iv = iv[iv["nVehContrib"].to_numpy() > 0]
    iv = iv[to_kmh(iv["harmonicMeanSpeed"]) < v_free_kmh]
    jammed = near_jam(iv, jam, f, periodic, th.jam_margin_m)
    out = scatter(iv[~jammed], th, L_veh)
    return {**out, "n_near_jam": int(jammed.sum()), "n_loops": int(iv["id"].nunique())}
