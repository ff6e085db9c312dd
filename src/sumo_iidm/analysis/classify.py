"""Traffic states and patterns read off the space-time speed field, in Kerner's spirit.

Per cell (`classify_cells`), every cell of a `Field` gets one of

- ``J`` wide moving jam: the cell belongs to a *tracked* region of very low speed
  (below `Thresholds.v_jam_kmh`) whose downstream front moves upstream at a nearly
  constant speed inside `Thresholds.jam_front_band_kmh` for at least
  `Thresholds.jam_min_duration_s`. Kerner's characteristic jam-front speed is about
  -15 km/h; the band is wide (-25..-8 km/h by default) because the value is model
  specific (2D-IIDM's jams move at about -12 km/h). Because the criterion is the front's
  motion and not the speed alone, a jam keeps its label while it passes through free flow,
  synchronized flow or the bottleneck, and a low-speed region pinned at a bottleneck is
  *not* a wide moving jam.
- ``S`` synchronized flow: congested (mean speed below `Thresholds.v_free_kmh`) but not part
  of a wide moving jam. Its downstream front is typically fixed at a bottleneck.
  2D-IIDM's synchronized flow on the ring settles near its critical speed
  v_c = 50.4 km/h, well below the free-flow threshold of 80 km/h (v_max = 120 km/h).
- ``F`` free flow: mean speed at or above `Thresholds.v_free_kmh`.
- ``-`` no vehicle in the cell (e.g. upstream of the platoon tail on the open road).

Front tracking. Each time row of the low-speed mask is cut into runs of adjacent cells
(single-cell gaps are closed first, so that one noisy cell does not split a jam; on a ring
runs wrap across x = L). Runs of consecutive rows that touch (8-connectivity) are linked
into tracks, greedily by the smallest jump of the downstream front, so that a jam that
splits off a pinned low-speed region (the pinch region of a general pattern) starts a track
of its own instead of inheriting the fixed front of its parent. The downstream front of a
track, unwrapped on the ring, is fitted with a straight line in time: the slope is the
front speed and R^2 (at least `Thresholds.jam_min_r2`) measures that it is nearly
constant.

Per run (`classify_run`):

- ring -> phase in {F, S, C, J, F+J, S+J, C+J}, from the last `Thresholds.late_fraction`
  of the run. "+J" when at least `Thresholds.jam_presence` of the late time rows hold wide
  moving jam cells; the rest of the road is F if the median speed of its (non-jam) cells
  is at least `v_free_kmh`; else it is congested, and S (synchronized flow) only if the
  run's congested 1-minute loop data away from the jams fill a two-dimensional region of
  the flow-density plane (`scatter.ring_scatter`), else C (one-dimensional congested flow,
  as of a two-phase model, or no loop data to tell). The phase is "J" alone when jam
  cells are at least `Thresholds.jam_only_fraction` of the late cells.
- every wide moving jam gets Kerner's characteristic parameters when the trajectories
  are at hand (`jams.measure_jams`: outflow, density and speed inside, line J).
- open road -> pattern in `OPEN_ROAD_LABELS` (free, WSP, LSP, MSP, GP, DGP, S), over the
  whole run. Free flow here is *relative to the run's own inflow*: a cell is congested when
  its speed is below `Thresholds.open_road_free_fraction` (85 %) of the inflow speed, the
  median cell speed in the upstream `inflow_length_m` of the window during the first
  `inflow_window_s` (no pattern can reach it that early: the fastest upstream front, a
  jam's at about -15 km/h, needs 16 min for 4 km). The inflow is 2D-IIDM's homogeneous
  flow, which at 22.8 veh/km settles near 70 km/h, below the ring's fixed 80 km/h: a
  fixed threshold would call the arriving traffic itself congested. The inflow speed and
  the threshold it gives are recorded in the result's `thresholds`.
  The largest congested (S or J) region is read, in this order:
  ``free`` when it is negligible (under `free_max_congested_fraction` of the cells or
  shorter than `congested_min_duration_s`); with wide moving jams, ``GP`` when at least
  `gp_min_jams` jams emerge and one of them emerges in the second half of the congested
  period (jams keep emerging), else ``DGP`` (one or a few jams that emerge and leave, the
  synchronized flow remaining at the bottleneck); ``S`` when synchronized flow reaches the
  downstream edge of the window for most of the second half (congestion from downstream,
  no downstream front in the window, so no pattern of the bottleneck; a WSP differs in
  exactly that, its downstream front stays at the bottleneck); ``MSP`` when the region's
  downstream front starts at the bottleneck (at most `birth_upstream_m` upstream of it)
  and moves upstream away from it; ``free`` again when its downstream front is neither
  held at the bottleneck (median over the second half within `bottleneck_tolerance_m`) nor
  born there: one of the slow waves that the dense inflow carries through the window;
  ``WSP`` when its upstream front keeps moving upstream (or reaches the upstream edge of
  the window); else ``LSP``.
"""

from dataclasses import asdict, dataclass, replace

import numpy as np
import pandas as pd
from scipy import ndimage

from ..units import to_kmh
from .field import Field, speed_field
from .jams import measure_jams
from .scatter import ScatterThresholds, ring_scatter

EMPTY, FREE, SYNC, JAM = 0, 1, 2, 3
LABELS = {EMPTY: "-", FREE: "F", SYNC: "S", JAM: "J"}
# every label `open_road_pattern` can give (documented in the module docstring and README)
OPEN_ROAD_LABELS = ("free", "WSP", "LSP", "MSP", "GP", "DGP", "S")


@dataclass(frozen=True)
class Thresholds:
    """The documented criteria; all speeds in km/h (defaults for v_max = 120 km/h)."""

    v_free_kmh: float = 80.0  # at or above: free flow
    v_jam_kmh: float = 15.0  # below: candidate for a wide moving jam (very low speed)
    jam_front_band_kmh: tuple[float, float] = (-25.0, -8.0)  # downstream-front speed of a jam
    jam_min_duration_s: float = 120.0  # a wide moving jam is tracked at least this long
    jam_min_r2: float = 0.8  # straightness of the downstream-front trajectory
    jam_max_front_jump_cells: int = 3  # a larger front jump between rows ends a track link
    # ring phase
    late_fraction: float = 0.5  # the phase is what the last half of the run settles to
    jam_presence: float = 0.5  # share of late rows holding jam cells for "+J"
    jam_only_fraction: float = 0.6  # share of late cells in jams for the pure "J" phase
    # open-road pattern
    # free flow at or above this share of the run's inflow speed (None: v_free_kmh instead)
    open_road_free_fraction: float | None = 0.85
    inflow_window_s: float = 300.0  # the inflow speed: the first this many seconds...
    inflow_length_m: float = 1000.0  # ...in this upstream stretch of the window
    free_max_congested_fraction: float = 0.01  # largest congested region below this: free
    congested_min_duration_s: float = 300.0  # ...or shorter than this: free
    gp_min_jams: int = 2
    front_moving_kmh: float = 1.0  # a front slower than this is fixed
    wsp_min_travel_m: float = 1000.0  # net upstream travel of the upstream front for WSP
    msp_min_detach_m: float = 500.0  # MSP's downstream front ends this far upstream
    # "at the bottleneck": the front sits where vehicles have recovered, a little downstream
    bottleneck_tolerance_m: float = 1000.0
    # born at the bottleneck: the first downstream front no further upstream than this
    birth_upstream_m: float = 300.0


@dataclass
class JamTrack:
    rows: np.ndarray  # time rows of the track
    front_col: np.ndarray  # unwrapped downstream front, in columns (cell edges)
    cells: list  # (row, start, end) runs, end exclusive, columns possibly wrapped
    front_speed_kmh: float = np.nan
    r2: float = np.nan
    is_jam: bool = False
    parameters: dict | None = None  # Kerner's jam parameters (`jams.measure_jams`)


@dataclass
class CellClasses:
    labels: np.ndarray  # (nt, nx) of EMPTY, FREE, SYNC, JAM
    tracks: list  # JamTrack, every tracked low-speed region (accepted or not)
    field: Field
    periodic: bool

    @property
    def jams(self) -> list:
        return [tr for tr in self.tracks if tr.is_jam]

    def as_text(self) -> np.ndarray:
        return np.vectorize(LABELS.get)(self.labels)


def _close_gaps(mask: np.ndarray, periodic: bool) -> np.ndarray:
    """Fill single cells between two low-speed cells of the same row."""
    if periodic:
        left, right = np.roll(mask, 1, axis=1), np.roll(mask, -1, axis=1)
    else:
        pad = np.zeros((mask.shape[0], 1), dtype=bool)
        left = np.hstack([pad, mask[:, :-1]])
        right = np.hstack([mask[:, 1:], pad])
    return mask | (left & right)


def _runs(row: np.ndarray, periodic: bool) -> list[tuple[int, int]]:
    """Runs of True as [start, end); on a ring a run across the seam has end > nx."""
    nx = row.size
    d = np.diff(np.concatenate(([0], row.astype(np.int8), [0])))
    runs = list(zip(np.flatnonzero(d == 1).tolist(), np.flatnonzero(d == -1).tolist()))
    if periodic and len(runs) > 1 and runs[0][0] == 0 and runs[-1][1] == nx:
        first, last = runs.pop(0), runs.pop()
        runs.append((last[0], first[1] + nx))
    return runs


def _shift_near(run: tuple[int, int], ref: float, nx: int, periodic: bool) -> int:
    """Whole turns to add to a run so that its downstream end is nearest `ref` (ring)."""
    if not periodic:
        return 0
    return int(np.round((ref - run[1]) / nx)) * nx


def _track(mask: np.ndarray, periodic: bool, max_jump: int) -> list[JamTrack]:
    nx = mask.shape[1]
    active: list[dict] = []  # tracks still open: rows, fronts, cells
    done: list[dict] = []
    for i in range(mask.shape[0]):
        runs = _runs(mask[i], periodic)
        pairs = []
        for k, tr in enumerate(active):
            ref = tr["front"][-1]
            for j, run in enumerate(runs):
                s = _shift_near(run, ref, nx, periodic)
                start, end = run[0] + s, run[1] + s
                lo, hi = tr["span"]
                # touching the previous row's run (diagonal contact counts) and a front that
                # does not jump: the same object one time step later
                if start <= hi and lo <= end and abs(end - ref) <= max_jump:
                    pairs.append((abs(end - ref), k, j, start, end))
        pairs.sort()
        used_t, used_r, nxt = set(), set(), []
        for _, k, j, start, end in pairs:
            if k in used_t or j in used_r:
                continue
            used_t.add(k)
            used_r.add(j)
            tr = active[k]
            tr["rows"].append(i)
            tr["front"].append(end)
            tr["span"] = (start, end)
            tr["cells"].append((i, start, end))
            nxt.append(tr)
        done.extend(tr for k, tr in enumerate(active) if k not in used_t)
        for j, run in enumerate(runs):
            if j not in used_r:
                nxt.append({"rows": [i], "front": [run[1]], "span": run, "cells": [(i, *run)]})
        active = nxt
    done.extend(active)
    return [
        JamTrack(np.array(tr["rows"]), np.array(tr["front"], dtype=float), tr["cells"])
        for tr in done
    ]


def _fit(t: np.ndarray, x: np.ndarray) -> tuple[float, float]:
    """Least-squares slope of x(t) and its R^2 (NaN with fewer than 3 points)."""
    if t.size < 3 or np.ptp(t) == 0:
        return np.nan, np.nan
    slope, icept = np.polyfit(t, x, 1)
    ss = np.sum((x - x.mean()) ** 2)
    r2 = 1.0 - np.sum((x - (slope * t + icept)) ** 2) / ss if ss > 0 else 0.0
    return float(slope), float(r2)


def classify_cells(
    field: Field, periodic: bool, thresholds: Thresholds | None = None
) -> CellClasses:
    """Label every cell F, S, J or empty; see the module docstring for the criteria."""
    th = thresholds or Thresholds()
    v = field.speed_kmh
    nt, nx = v.shape
    dx = float(field.x_edges[1] - field.x_edges[0])
    tc = field.t
    occupied = ~np.isnan(v)
    low = np.where(occupied, v, np.inf) < th.v_jam_kmh
    low = _close_gaps(low, periodic) & occupied
    tracks = _track(low, periodic, th.jam_max_front_jump_cells)

    labels = np.full((nt, nx), EMPTY, dtype=np.int8)
    labels[occupied] = np.where(v[occupied] >= th.v_free_kmh, FREE, SYNC)
    lo, hi = th.jam_front_band_kmh
    for tr in tracks:
        t = tc[tr.rows]
        slope, tr.r2 = _fit(t, tr.front_col * dx)
        tr.front_speed_kmh = to_kmh(slope)
        duration = (tr.rows[-1] - tr.rows[0] + 1) * (tc[1] - tc[0] if nt > 1 else 0.0)
        tr.is_jam = bool(
            duration >= th.jam_min_duration_s
            and lo <= tr.front_speed_kmh <= hi
            and tr.r2 >= th.jam_min_r2
        )
        if tr.is_jam:
            for i, start, end in tr.cells:
                cols = np.arange(start, end) % nx if periodic else np.arange(start, end)
                labels[i, cols] = np.where(occupied[i, cols], JAM, EMPTY)
    return CellClasses(labels, tracks, field, periodic)


def _jam_summary(cc: CellClasses, limit: int = 50) -> list[dict]:
    f = cc.field
    dx = float(f.x_edges[1] - f.x_edges[0])
    dt = float(f.t_edges[1] - f.t_edges[0])
    out = []
    for tr in sorted(cc.jams, key=lambda tr: tr.rows[0])[:limit]:
        widths = np.array([end - start for _, start, end in tr.cells]) * dx
        out.append(
            {
                "t_start_s": float(f.t_edges[tr.rows[0]]),
                "t_end_s": float(f.t_edges[tr.rows[-1]] + dt),
                "front_speed_kmh": float(tr.front_speed_kmh),
                "front_r2": float(tr.r2),
                "front_start_m": float(f.x_edges[0] + tr.front_col[0] * dx),
                "front_end_m": float(f.x_edges[0] + tr.front_col[-1] * dx),
                "mean_width_m": float(widths.mean()),
                **(tr.parameters or {}),
            }
        )
    return out


def _fractions(labels: np.ndarray) -> dict:
    n = max(1, int(np.count_nonzero(labels != EMPTY)))
    return {LABELS[c]: float(np.count_nonzero(labels == c) / n) for c in (FREE, SYNC, JAM)}


def _speed_stats(v: np.ndarray) -> dict:
    v = v[~np.isnan(v)]
    if v.size == 0:
        return {"mean_speed_kmh": None, "median_speed_kmh": None, "min_speed_kmh": None}
    return {
        "mean_speed_kmh": float(v.mean()),
        "median_speed_kmh": float(np.median(v)),
        "min_speed_kmh": float(v.min()),
    }


def ring_phase(
    cc: CellClasses,
    th: Thresholds,
    loops: pd.DataFrame | None = None,
    scatter_th: ScatterThresholds | None = None,
) -> dict:
    """The phase the ring settles to: F, S, C, J, F+J, S+J or C+J (last `late_fraction` of
    rows). A congested background is S only if its loop data (`loops`, E1 intervals) are
    two-dimensional (`scatter.ring_scatter`); else, or without loop data, it is C."""
    nt = cc.labels.shape[0]
    i0 = min(nt - 1, int(np.floor(nt * (1.0 - th.late_fraction))))
    lab = cc.labels[i0:]
    v = cc.field.speed_kmh[i0:]
    jam_rows = float(np.mean(np.any(lab == JAM, axis=1)))
    frac = _fractions(lab)
    rest = v[(lab != JAM) & (lab != EMPTY)]
    t_from = float(cc.field.t_edges[i0])
    scatter = None
    if loops is not None:
        scatter = ring_scatter(cc.labels == JAM, cc.field, loops, t_from, th.v_free_kmh, scatter_th)
    if rest.size and np.median(rest) >= th.v_free_kmh:
        background = "F"
    else:
        background = "S" if scatter and scatter["two_dimensional"] else "C"
    has_jam = jam_rows >= th.jam_presence
    if has_jam and (frac["J"] >= th.jam_only_fraction or rest.size == 0):
        label = "J"
    else:
        label = background + ("+J" if has_jam else "")
    late_jams = [j for j in _jam_summary(cc) if j["t_end_s"] > t_from]
    return {
        "label": label,
        "late_window_s": [t_from, float(cc.field.t_edges[-1])],
        "fractions": frac,
        "jam_row_fraction": jam_rows,
        "background_median_speed_kmh": float(np.median(rest)) if rest.size else None,
        **_speed_stats(v),
        "scatter": scatter,
        "n_jams": len(late_jams),
        "jams": late_jams,
    }


def _largest_region(mask: np.ndarray) -> np.ndarray:
    lab, n = ndimage.label(mask, structure=np.ones((3, 3), dtype=bool))
    if n == 0:
        return np.zeros_like(mask)
    sizes = np.bincount(lab.ravel())[1:]
    return lab == 1 + int(np.argmax(sizes))


def open_road_thresholds(field: Field, th: Thresholds) -> tuple[Thresholds, float | None]:
    """The thresholds for this open-road run: free flow relative to its own inflow.

    Returns the thresholds with `v_free_kmh` set to `open_road_free_fraction` of the inflow
    speed, and that inflow speed (km/h; None when the fraction is None or the stretch
    holds no vehicle, and `v_free_kmh` is then kept as given).
    """
    if th.open_road_free_fraction is None:
        return th, None
    rows = field.t_edges[:-1] < field.t_edges[0] + th.inflow_window_s
    cols = field.x_edges[:-1] < field.x_edges[0] + th.inflow_length_m
    block = field.speed_kmh[np.ix_(rows, cols)]
    if np.all(np.isnan(block)):
        return th, None
    v_in = float(np.nanmedian(block))
    return replace(th, v_free_kmh=th.open_road_free_fraction * v_in), v_in


def open_road_pattern(cc: CellClasses, th: Thresholds, bottleneck_m: float | None) -> dict:
    """The open-road pattern, one of `OPEN_ROAD_LABELS` (criteria in the module docstring).

    `th` are the run's thresholds (`open_road_thresholds`): the cells of `cc` were labelled
    with them.
    """
    f = cc.field
    lab = cc.labels
    dt = float(f.t_edges[1] - f.t_edges[0])
    xc = f.x
    region = _largest_region((lab == SYNC) | (lab == JAM))
    rows = np.flatnonzero(region.any(axis=1))
    occupied = np.count_nonzero(lab != EMPTY)
    out = {"fractions": _fractions(lab), **_speed_stats(f.speed_kmh)}
    duration = (rows[-1] - rows[0] + 1) * dt if rows.size else 0.0
    if (
        rows.size == 0
        or np.count_nonzero(region) < th.free_max_congested_fraction * max(1, occupied)
        or duration < th.congested_min_duration_s
    ):
        return {"label": "free", **out, "congested_duration_s": float(duration), "n_jams": 0}

    # fronts of the congested region, row by row
    cols = np.arange(lab.shape[1])
    up = np.array([cols[region[i]].min() for i in rows])
    down = np.array([cols[region[i]].max() for i in rows])
    t = f.t[rows]
    x_up, x_down = xc[up], xc[down]
    inside = up > 0  # once the upstream front leaves the window it is no longer measured
    v_up = to_kmh(_fit(t[inside], x_up[inside])[0]) if inside.sum() >= 3 else np.nan
    half = t >= t[0] + 0.5 * (t[-1] - t[0])
    late_in = inside & half
    v_up_late = to_kmh(_fit(t[late_in], x_up[late_in])[0]) if late_in.sum() >= 3 else np.nan
    v_down = to_kmh(_fit(t, x_down)[0])
    reached_edge = bool(np.any(~inside))
    up_travel = float(x_up[0] - x_up.min())
    extent = (down - up + 1) * float(f.x_edges[1] - f.x_edges[0])

    jams = _jam_summary(cc)
    t_half = float(t[0] + 0.5 * (t[-1] - t[0]))
    emerging = [j for j in jams if j["t_start_s"] > f.t_edges[0]]
    late_emerging = [j for j in emerging if j["t_start_s"] >= t_half]

    near_bn = born = None
    if bottleneck_m is not None:
        tol = th.bottleneck_tolerance_m
        near_bn = bool(abs(float(np.median(x_down[half])) - bottleneck_m) <= tol)
        x_born = float(np.median(x_down[:3]))
        born = bool(bottleneck_m - th.birth_upstream_m <= x_born <= bottleneck_m + tol)
    detached = (
        bottleneck_m is not None and bottleneck_m - float(x_down[-1]) >= th.msp_min_detach_m
    ) or bottleneck_m is None
    # congestion reaching the downstream edge of the window is not held by the bottleneck
    unpinned = bool(np.mean(down[half] == lab.shape[1] - 1) >= 0.5)
    if jams:
        if len(emerging) >= th.gp_min_jams and late_emerging:
            label = "GP"
        else:
            label = "DGP"
    elif unpinned:
        label = "S"
    elif v_down <= -th.front_moving_kmh and detached and born is not False:
        label = "MSP"
    elif near_bn is False:
        # neither held at the bottleneck nor born there and moving off: a slow wave of the
        # inflow itself passing through, not a pattern of the bottleneck
        label = "free"
    elif (
        (reached_edge or up_travel >= th.wsp_min_travel_m)
        and (reached_edge or v_up_late <= -th.front_moving_kmh)
        and v_up <= -th.front_moving_kmh
    ):
        label = "WSP"
    else:
        label = "LSP"
    return {
        "label": label,
        **out,
        "congested_duration_s": float(duration),
        "congested_t_range_s": [float(f.t_edges[rows[0]]), float(f.t_edges[rows[-1]] + dt)],
        "upstream_front_speed_kmh": _num(v_up),
        "upstream_front_speed_late_kmh": _num(v_up_late),
        "upstream_front_travel_m": up_travel,
        "upstream_front_reached_edge": reached_edge,
        "downstream_front_speed_kmh": _num(v_down),
        "downstream_front_final_m": float(x_down[-1]),
        "downstream_front_at_bottleneck": near_bn,
        "downstream_front_born_at_bottleneck": born,
        "downstream_front_beyond_window": unpinned,
        "congested_extent_max_m": float(extent.max()),
        "congested_extent_final_m": float(extent[-1]),
        "n_jams": len(jams),
        "n_jams_emerging": len(emerging),
        "n_jams_emerging_late": len(late_emerging),
        "jams": jams,
    }


def _num(x: float) -> float | None:
    return None if x is None or not np.isfinite(x) else float(x)


def classify_run(
    traj: pd.DataFrame,
    setup: str,
    *,
    ring_length: float | None = None,
    x_range: tuple[float, float] | None = None,
    bottleneck_m: float | None = None,
    t_range: tuple[float, float] | None = None,
    t_bin_s: float = 30.0,
    x_bin_m: float = 100.0,
    thresholds: Thresholds | None = None,
    loops: pd.DataFrame | None = None,
) -> dict:
    """Classify one run from its trajectories (columns t, id, x, v in s, m, m/s).

    setup "ring" needs `ring_length` (x taken mod L) and returns the phase; "open_road"
    uses `x_range` (default [bottleneck - 4 km, bottleneck + 2 km], Fig 5's window) and
    returns the pattern. The result is plain JSON: label, the measured quantities behind
    it (with each wide moving jam's parameters, `jams.measure_jams`), the field's binning
    and the thresholds used. `loops` (E1 intervals of the run) decide whether a ring's
    congested flow is two-dimensional, S, or not, C.
    """
    th = thresholds or Thresholds()
    if setup == "ring":
        if not ring_length:
            raise ValueError("a ring needs ring_length")
        x_range = (0.0, float(ring_length))
        traj = traj.assign(x=np.mod(traj["x"].to_numpy(), ring_length))
    elif setup == "open_road":
        if x_range is None:
            if bottleneck_m is not None:
                x_range = (bottleneck_m - 4000.0, bottleneck_m + 2000.0)
            else:
                x_range = (float(traj["x"].min()), float(traj["x"].max()) + 1e-6)
        inside = (traj["x"] >= x_range[0]) & (traj["x"] < x_range[1])
        traj = traj[inside.to_numpy()]
    else:
        raise ValueError(f"setup must be 'ring' or 'open_road', not {setup!r}")
    if ring_length:
        # the ring's bins must tile it exactly, or the seam cell would be short
        x_bin_m = ring_length / max(1, round(ring_length / x_bin_m))
    field = speed_field(traj, t_bin_s, x_bin_m, x_range, t_range)
    return classify_field(
        field, setup, bottleneck_m=bottleneck_m, thresholds=th, loops=loops, samples=traj
    )


def classify_field(
    field: Field,
    setup: str,
    *,
    bottleneck_m: float | None = None,
    thresholds: Thresholds | None = None,
    loops: pd.DataFrame | None = None,
    samples: pd.DataFrame | None = None,
) -> dict:
    """`classify_run` on a field already binned (a ring's field must span exactly [0, L));
    `samples` are the trajectories binned into it, for the jams' parameters."""
    th = thresholds or Thresholds()
    if setup not in ("ring", "open_road"):
        raise ValueError(f"setup must be 'ring' or 'open_road', not {setup!r}")
    recorded = {}
    if setup == "open_road":
        th, v_in = open_road_thresholds(field, th)
        recorded["inflow_speed_kmh"] = v_in
    cc = classify_cells(field, periodic=setup == "ring", thresholds=th)
    if samples is not None:
        measure_jams(cc, samples, th.v_jam_kmh, bottleneck_m)
    if setup == "ring":
        body = ring_phase(cc, th, loops)
    else:
        body = open_road_pattern(cc, th, bottleneck_m)
    recorded.update({k: list(v) if isinstance(v, tuple) else v for k, v in asdict(th).items()})
    return {
        "setup": setup,
        **body,
        "field": {
            "t_bin_s": float(field.t_edges[1] - field.t_edges[0]),
            "x_bin_m": float(field.x_edges[1] - field.x_edges[0]),
            "x_range_m": [float(field.x_edges[0]), float(field.x_edges[-1])],
            "t_range_s": [float(field.t_edges[0]), float(field.t_edges[-1])],
        },
        "thresholds": recorded,
    }
