"""Kerner's characteristic parameters of every tracked wide moving jam, from trajectories.

A wide moving jam (Kerner, The Physics of Traffic, Springer 2004) is characterised by
quantities that do not depend on how it formed: the speed of its downstream front, the flow
in its outflow and the state inside it. Together they give Kerner's "line J" in the
flow-density plane, from (outflow density, outflow) to (jam density, 0), whose slope is the
front speed. `measure_jams` measures them for each jam `classify_cells` accepted and stores
them on the track (`JamTrack.parameters`); `classify._jam_summary` reports them.

- **Front speed**: the slope of the straight-line fit to the track's downstream front (the
  classifier's own measurement, on 30 s x 100 m cells by default).
- **Outflow** (veh/h), with its density and speed: Edie's generalised definitions over a
  window that moves with the fitted front, `OUTFLOW_WINDOW_M` = 300 to 1000 m downstream of
  it. Flow = distance travelled by all vehicles in the window / its area in space-time,
  density = time spent / area. From trajectories rather than loops because a loop sees
  the outflow of a moving jam only while the front passes it (at -15 km/h a 1 km window
  passes in 4 minutes) and its 1-minute intervals straddle the front.
  Why 300 m: vehicles leave the jam at rest and need a few hundred metres to accelerate
  (at a_max = 0.8 m/s^2 no vehicle reaches 55 km/h in less than 150 m). Inside that zone
  the flux through the moving front is the same, but the flow q = j + c rho is lower
  because the density is still higher. Beyond 300 m the outflow profile of 2D-IIDM's jam
  on Fig. 4c's ring is flat to about 1 %. The window is cut, row by row, `APPROACH_M`
  upstream of the next low-speed cell (another jam, or this jam's own tail on a small
  ring), where vehicles brake for it, and at the edge of the recorded region; a row whose
  window is cut below `MIN_WINDOW_M` is left out, and an outflow seen for less than
  `MIN_OUTFLOW_S` in all is not measured (None). On an open road the window also ends at
  the bottleneck: downstream of it the flow is the bottleneck's discharge.
- **Inside the jam**: the samples in the track's cells that are below the jam speed
  threshold: their mean speed, and the density 1 / (mean distance from a vehicle's front
  bumper to its leader's), which does not depend on how the jam's width falls on cells.
- **Line J**: the jam density implied by the outflow and the front speed,
  rho_out + q_out / |c| (flux balance across the front, with the vehicles inside at rest).
  Its agreement with the measured density inside checks the three measurements together.
"""

import dataclasses
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..units import to_kmh

OUTFLOW_WINDOW_M = (300.0, 1000.0)
APPROACH_M = 200.0  # the window ends this far upstream of the next low-speed cell
MIN_WINDOW_M = 200.0  # a time row whose window is cut shorter is left out
MIN_OUTFLOW_S = 120.0  # an outflow seen for less time than this is not measured


@dataclass
class Samples:
    """Trajectory samples indexed by the field's cells."""

    t: np.ndarray
    x: np.ndarray
    v: np.ndarray  # m/s
    spacing: np.ndarray  # m to the leader's front bumper (NaN: leader unknown)
    row: np.ndarray
    col: np.ndarray
    by_row: list  # per field row, the indices of its samples
    dt_rec: float  # sampling interval, s
    ring_length: float | None
    # (field shape, jam speed threshold) -> the samples in a cell and below it, with their
    # cells (`_slow_in_cells`): the same for every jam of a run
    slow: dict = dataclasses.field(default_factory=dict, repr=False)


def sample_interval_s(t: np.ndarray) -> float:
    """The trajectories' sampling interval (`output.record_every_s`)."""
    u = np.unique(t)
    return float(np.median(np.diff(u))) if u.size > 1 else 1.0


def spacings(t: np.ndarray, x: np.ndarray, ring_length: float | None) -> np.ndarray:
    """Per sample, the distance to the front bumper of the vehicle ahead at the same time.

    On a ring the front-most vehicle's leader is the rear-most one, one lap ahead; on an
    open road the leader of the front-most recorded vehicle is unknown (NaN).
    """
    order = np.lexsort((x, t))
    ts, xs = t[order], x[order]
    first = np.r_[True, ts[1:] != ts[:-1]]  # the rear-most sample of each time
    last = np.r_[first[1:], True]  # the front-most
    ahead = np.r_[xs[1:], np.nan]
    if ring_length:
        group_start = np.maximum.accumulate(np.where(first, np.arange(xs.size), 0))
        ahead[last] = xs[group_start[last]] + ring_length
    else:
        ahead[last] = np.nan
    out = np.empty_like(xs)
    out[order] = ahead - xs
    return out


def index_samples(samples: pd.DataFrame, field, ring_length: float | None) -> Samples:
    """The samples with their field cell, their spacing and the samples of each row."""
    t = samples["t"].to_numpy(float)
    x = samples["x"].to_numpy(float)
    dt = float(field.t_edges[1] - field.t_edges[0])
    dx = float(field.x_edges[1] - field.x_edges[0])
    row = np.floor((t - field.t_edges[0]) / dt).astype(int)
    col = np.floor((x - field.x_edges[0]) / dx).astype(int)
    order = np.argsort(row, kind="stable")
    bounds = np.searchsorted(row[order], np.arange(len(field.t_edges)))
    by_row = [order[bounds[r] : bounds[r + 1]] for r in range(len(field.t_edges) - 1)]
    return Samples(
        t=t,
        x=x,
        v=samples["v"].to_numpy(float),
        spacing=spacings(t, x, ring_length),
        row=row,
        col=col,
        by_row=by_row,
        dt_rec=sample_interval_s(t),
        ring_length=ring_length,
    )


def _track_mask(track, shape, periodic: bool) -> np.ndarray:
    mask = np.zeros(shape, dtype=bool)
    for i, start, end in track.cells:
        cols = np.arange(start, end)
        mask[i, cols % shape[1] if periodic else cols] = True
    return mask


def front_line(track, field) -> tuple[float, float]:
    """(intercept m, slope m/s) of the track's downstream front, unwrapped: x = a + c t."""
    dx = float(field.x_edges[1] - field.x_edges[0])
    c, a = np.polyfit(field.t[track.rows], field.x_edges[0] + track.front_col * dx, 1)
    return float(a), float(c)


def _wrap(d, ring_length: float | None):
    """Distances on a ring into [-L/2, L/2)."""
    if not ring_length:
        return d
    return np.mod(d + 0.5 * ring_length, ring_length) - 0.5 * ring_length


def outflow(track, cc, s: Samples, v_jam_kmh: float, barrier_m: float | None = None) -> dict:
    """Edie's flow, density and speed in the window moving with the jam's front, cut at
    `barrier_m` (an open road's bottleneck, which limits the flow through it)."""
    f = cc.field
    a, c = front_line(track, f)
    lo, hi = OUTFLOW_WINDOW_M
    low = np.where(np.isnan(f.speed_kmh), np.inf, f.speed_kmh) < v_jam_kmh
    time_spent = distance = area = seen_s = 0.0
    for i in track.rows:
        front = a + c * f.t[i]
        up_edge = _wrap(f.x_edges[:-1] - front, s.ring_length)
        blocked = up_edge[low[i] & (up_edge >= 0.5 * lo)]
        end = min(hi, float(blocked.min()) - APPROACH_M) if blocked.size else hi
        if not s.ring_length:
            end = min(end, float(f.x_edges[-1] - front))
        if barrier_m is not None and front < barrier_m:
            end = min(end, barrier_m - front)
        idx = s.by_row[i]
        if end - lo < MIN_WINDOW_M or idx.size == 0:
            continue
        xi = _wrap(s.x[idx] - (a + c * s.t[idx]), s.ring_length)
        inside = (xi >= lo) & (xi < end)
        time_spent += np.count_nonzero(inside) * s.dt_rec
        distance += float(s.v[idx][inside].sum()) * s.dt_rec
        n_times = np.unique(s.t[idx]).size
        area += (end - lo) * n_times * s.dt_rec
        seen_s += n_times * s.dt_rec
    out = {"outflow_window_m": [float(lo), float(hi)], "outflow_seen_s": seen_s}
    if seen_s < MIN_OUTFLOW_S or time_spent <= 0.0:
        return {
            **out,
            "outflow_veh_h": None,
            "outflow_density_veh_km": None,
            "outflow_speed_kmh": None,
        }
    rho, q = time_spent / area, distance / area  # veh/m, veh/s
    return {
        **out,
        "outflow_veh_h": float(q * 3600.0),
        "outflow_density_veh_km": float(rho * 1000.0),
        "outflow_speed_kmh": float(to_kmh(q / rho)),
    }


def _slow_in_cells(s: Samples, shape, v_jam_kmh: float):
    """(indices, flat cell numbers) of the samples inside the field and below the jam speed,
    in the samples' order; computed once a run (`Samples.slow`)."""
    key = (shape, v_jam_kmh)
    if key not in s.slow:
        ok = (s.row >= 0) & (s.row < shape[0]) & (s.col >= 0) & (s.col < shape[1])
        idx = np.flatnonzero(ok & (to_kmh(s.v) < v_jam_kmh))
        s.slow[key] = (idx, s.row[idx] * shape[1] + s.col[idx])
    return s.slow[key]


def inside(track, cc, s: Samples, v_jam_kmh: float) -> dict:
    """Speed and density of the vehicles standing or crawling in the jam: the samples in the
    track's cells below the jam speed (in the samples' order, so that the means add them
    up as a mask over all samples would)."""
    shape = cc.field.speed_kmh.shape
    slow, cell = _slow_in_cells(s, shape, v_jam_kmh)
    sel = slow[_track_mask(track, shape, cc.periodic).ravel()[cell]]
    d = s.spacing[sel]
    d = d[np.isfinite(d)]
    return {
        "jam_speed_kmh": float(to_kmh(s.v[sel].mean())) if sel.size else None,
        "jam_density_veh_km": float(1000.0 / d.mean()) if d.size else None,
        "jam_samples": int(sel.size),
    }


def jam_parameters(track, cc, s: Samples, v_jam_kmh: float, barrier_m=None) -> dict:
    """The parameters of one tracked jam (see the module docstring); plain JSON."""
    out = {**inside(track, cc, s, v_jam_kmh), **outflow(track, cc, s, v_jam_kmh, barrier_m)}
    c, q, rho = track.front_speed_kmh, out["outflow_veh_h"], out["outflow_density_veh_km"]
    ok = q is not None and np.isfinite(c) and c < 0
    out["line_j_jam_density_veh_km"] = float(rho + q / abs(c)) if ok else None
    return out


def measure_jams(
    cc, samples: pd.DataFrame, v_jam_kmh: float, bottleneck_m: float | None = None
) -> None:
    """Store each accepted jam's parameters on its track (`JamTrack.parameters`).

    `samples` are the trajectories the field was binned from (t, x, v in s, m, m/s; x mod
    L on a ring, cut to the window on an open road). On an open road the outflow window
    ends at the bottleneck (`bottleneck_m`): downstream of it the flow is the bottleneck's
    discharge, not the jam's outflow.
    """
    if not cc.jams or samples.empty:
        return
    f = cc.field
    ring_length = float(f.x_edges[-1] - f.x_edges[0]) if cc.periodic else None
    s = index_samples(samples, f, ring_length)
    for tr in cc.jams:
        tr.parameters = jam_parameters(tr, cc, s, v_jam_kmh, bottleneck_m)
