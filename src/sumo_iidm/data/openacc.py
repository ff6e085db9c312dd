"""Reader for the OpenACC platoon CSVs (JRC; Makridis et al. 2021), ZalaZONE layout.

A file has metadata lines (`Date`, `Vehicle_order`, ...), then a header starting with `Time`
and samples. `SpeedN` is car N's speed (m/s, 1 = front) and `IVSN` the spacing from car N's
rear bumper to car N+1's front bumper (m). The JRC originals carry more columns (GPS,
driver, ...); only Time, SpeedN and IVSN are read.

Gap rule (sensor drop-outs are empty cells, never zeros):
- a spacing <= 0 is physically impossible and is treated as missing too;
- inside a lead-vehicle pair, a run of missing samples of at most `MAX_INTERP_GAP_S` that has
  recorded samples on both sides is filled by linear interpolation in time;
- longer runs, and missing samples at either end, split the pair into segments; segments
  shorter than `MIN_DURATION_S` are dropped;
- interpolated samples drive the simulation but are never scored: only recorded samples
  count in coverage and RMSE.
Missing rows in the time column (a jump of several dt) become missing samples on the grid.
"""

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import InputError

MAX_INTERP_GAP_S = 1.0  # a human driver's speed hardly changes shape within 1 s
MIN_DURATION_S = 10.0  # shorter stretches say nothing about car following
_HEADER_SEARCH_LINES = 50
_SPEED = re.compile(r"^Speed(\d+)$")
_SPACING = re.compile(r"^IVS(\d+)$")


@dataclass(frozen=True)
class PlatoonRun:
    """One recorded platoon run on a uniform time grid; NaN where a sensor dropped out."""

    path: Path
    cars: tuple[str, ...]  # vehicle models front to back (Vehicle_order)
    t: np.ndarray  # s, re-zeroed at the first sample
    dt: float  # s
    speed: dict[int, np.ndarray]  # car number -> m/s
    spacing: dict[int, np.ndarray]  # N -> m, between car N and car N+1
    metadata: dict[str, tuple[str, ...]] = field(default_factory=dict)

    @property
    def name(self) -> str:
        return self.path.stem

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0]) if self.t.size else 0.0

    def pairs(self) -> list[int]:
        """Pairs N whose three columns (SpeedN, Speed(N+1), IVSN) are all in the file."""
        return sorted(n for n in self.spacing if n in self.speed and n + 1 in self.speed)


@dataclass(frozen=True)
class PairSegment:
    """A gap-free stretch of one lead-vehicle pair (car N leads, car N+1 follows)."""

    pair: int
    t: np.ndarray  # s, time in the run
    v_leader: np.ndarray  # m/s
    v_follower: np.ndarray  # m/s
    gap: np.ndarray  # m, bumper to bumper
    speed_recorded: np.ndarray  # bool: v_follower was recorded here, not interpolated
    gap_recorded: np.ndarray  # bool

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0])


def read_run(path) -> PlatoonRun:
    """Read an OpenACC platoon CSV; raise InputError (one line) for anything else."""
    path = Path(path)
    try:
        with path.open(encoding="utf-8", errors="replace") as fh:
            head = [fh.readline() for _ in range(_HEADER_SEARCH_LINES)]
    except OSError as exc:
        raise InputError(f"cannot read {path}: {exc.strerror or exc}") from None
    header_at = next(
        (i for i, line in enumerate(head) if line.split(",", 1)[0].strip() == "Time"), None
    )
    if header_at is None:
        raise InputError(f"{path} is not an OpenACC platoon CSV: no header line starting 'Time'")
    metadata = {}
    for line in head[:header_at]:
        cells = [c.strip() for c in line.rstrip("\n").split(",")]
        if cells[0]:
            metadata[cells[0]] = tuple(c for c in cells[1:] if c)
    columns = [c.strip() for c in head[header_at].rstrip("\n").split(",")]
    speed_cols = {int(m[1]): c for c in columns if (m := _SPEED.match(c))}
    spacing_cols = {int(m[1]): c for c in columns if (m := _SPACING.match(c))}
    if not speed_cols:
        raise InputError(f"{path} is not an OpenACC platoon CSV: no SpeedN columns")
    wanted = ["Time", *speed_cols.values(), *spacing_cols.values()]
    try:
        frame = pd.read_csv(
            path, skiprows=header_at, usecols=wanted, dtype=dict.fromkeys(wanted, "float64")
        )
    except (ValueError, pd.errors.ParserError) as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise InputError(f"{path}: malformed OpenACC samples ({first})") from None
    for col in wanted[1:]:
        if frame[col].isna().all():
            raise InputError(f"{path}: column {col} is entirely empty")
    t_raw = frame["Time"].to_numpy()
    index, dt = _time_grid(path, t_raw)
    n = int(index[-1]) + 1

    def on_grid(col: str) -> np.ndarray:
        out = np.full(n, np.nan)
        out[index] = frame[col].to_numpy()
        return out

    t = np.arange(n) * dt
    if t[-1] < MIN_DURATION_S:
        raise InputError(f"{path}: the run lasts {t[-1]:.1f} s, shorter than {MIN_DURATION_S:g} s")
    return PlatoonRun(
        path=path,
        cars=metadata.get("Vehicle_order", ()),
        t=t,
        dt=dt,
        speed={k: on_grid(c) for k, c in sorted(speed_cols.items())},
        spacing={k: on_grid(c) for k, c in sorted(spacing_cols.items())},
        metadata=metadata,
    )


def _time_grid(path: Path, t: np.ndarray) -> tuple[np.ndarray, float]:
    """Grid index of every row and the sampling step; missing rows leave holes in the grid."""
    if t.size < 2 or not np.isfinite(t).all():
        raise InputError(f"{path}: the Time column needs at least two values and no gaps")
    steps = np.diff(t)
    if (steps <= 0).any():
        raise InputError(f"{path}: Time is not strictly increasing")
    dt = float(np.median(steps))
    rel = (t - t[0]) / dt
    index = np.rint(rel).astype(np.int64)
    if np.abs(rel - index).max() > 0.25 or (np.diff(index) <= 0).any():
        raise InputError(f"{path}: samples are not on a regular {dt:g} s grid")
    return index, round(dt, 9)


def fill_short_gaps(x: np.ndarray, max_samples: int) -> tuple[np.ndarray, np.ndarray]:
    """Interpolate interior NaN runs of at most `max_samples`; return (filled, recorded mask).

    Runs at either end, or longer than `max_samples`, stay NaN.
    """
    recorded = np.isfinite(x)
    out = x.copy()
    missing = ~recorded
    if not missing.any() or not recorded.any():
        return out, recorded
    idx = np.arange(x.size)
    for s, e in true_runs(missing):
        if s == 0 or e == x.size or e - s > max_samples:
            continue
        out[s:e] = np.interp(idx[s:e], [s - 1, e], [x[s - 1], x[e]])
    return out, recorded


def pair_segments(
    run: PlatoonRun,
    pair: int,
    max_gap_s: float = MAX_INTERP_GAP_S,
    min_duration_s: float = MIN_DURATION_S,
) -> list[PairSegment]:
    """The usable stretches of pair (N, N+1), after the gap rule of the module docstring."""
    missing = [
        name
        for name, table, key in (
            (f"Speed{pair}", run.speed, pair),
            (f"Speed{pair + 1}", run.speed, pair + 1),
            (f"IVS{pair}", run.spacing, pair),
        )
        if key not in table
    ]
    if missing:
        raise InputError(
            f"{run.path}: pair {pair} needs column(s) {', '.join(missing)}, "
            f"absent from the file (usable pairs: {_list(run.pairs())})"
        )
    max_samples = round(max_gap_s / run.dt)
    gap_raw = run.spacing[pair].copy()
    gap_raw[gap_raw <= 0.0] = np.nan  # sensor error, see the module docstring
    v_l, _ = fill_short_gaps(run.speed[pair], max_samples)
    v_f, v_rec = fill_short_gaps(run.speed[pair + 1], max_samples)
    gap, g_rec = fill_short_gaps(gap_raw, max_samples)
    usable = np.isfinite(v_l) & np.isfinite(v_f) & np.isfinite(gap)
    min_samples = round(min_duration_s / run.dt) + 1
    segments = []
    for s, e in true_runs(usable):
        if e - s < min_samples:
            continue
        segments.append(
            PairSegment(
                pair=pair,
                t=run.t[s:e],
                v_leader=v_l[s:e],
                v_follower=v_f[s:e],
                gap=gap[s:e],
                speed_recorded=v_rec[s:e],
                gap_recorded=g_rec[s:e],
            )
        )
    return segments


def true_runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(start, end) of every run of True in `mask`, end exclusive."""
    edges = np.diff(np.concatenate([[0], mask.view(np.int8), [0]]))
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1), strict=True))


def _list(items) -> str:
    return ", ".join(map(str, items)) or "none"
