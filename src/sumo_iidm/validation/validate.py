"""Validation of a model on recorded platoon runs: one lead-vehicle problem per pair.

For pair N, car N's recorded speed drives the leader; the follower starts with car N+1's
recorded speed and the recorded spacing IVSN, and is simulated `runs` times (seeds
seed..seed+runs-1, the same for every pair: common random numbers). Each usable segment of a
pair (see `data.openacc`) is its own lead-vehicle problem; a pair's scores pool its segments.
"""

from dataclasses import asdict, dataclass, field

import numpy as np

from ..data.openacc import PairSegment, PlatoonRun, pair_segments
from ..errors import InputError
from . import metrics
from .lvp import Model, simulate_follower


@dataclass(frozen=True)
class SegmentResult:
    segment: PairSegment
    speed: metrics.Band  # m/s
    gap: metrics.Band  # m
    collisions: int


@dataclass(frozen=True)
class PairResult:
    pair: int
    segments: list[SegmentResult]
    speed_coverage: float
    gap_coverage: float
    rmse_speed_ms: float
    rmse_gap_m: float
    mean_speed_band_ms: float  # mean width of the speed band: coverage is cheap if wide
    mean_gap_band_m: float
    interval_score_speed_ms: float  # mean interval score of the band (metrics.interval_score)
    interval_score_gap_m: float
    n_speed_samples: int  # recorded (scored) samples
    n_gap_samples: int
    collisions: int

    def summary(self) -> dict:
        return {
            "pair": self.pair,
            "leader": self.pair,
            "follower": self.pair + 1,
            "speed_coverage": self.speed_coverage,
            "gap_coverage": self.gap_coverage,
            "rmse_speed_ms": self.rmse_speed_ms,
            "rmse_gap_m": self.rmse_gap_m,
            "mean_speed_band_ms": self.mean_speed_band_ms,
            "mean_gap_band_m": self.mean_gap_band_m,
            "interval_score_speed_ms": self.interval_score_speed_ms,
            "interval_score_gap_m": self.interval_score_gap_m,
            "n_speed_samples": self.n_speed_samples,
            "n_gap_samples": self.n_gap_samples,
            "segments_s": [
                [round(float(s.segment.t[0]), 3), round(float(s.segment.t[-1]), 3)]
                for s in self.segments
            ],
            "collisions": self.collisions,
        }


@dataclass(frozen=True)
class RunResult:
    run: PlatoonRun
    model: Model
    runs: int
    seed: int
    pairs: list[PairResult]
    skipped: dict[int, str] = field(default_factory=dict)  # pair -> why it was not used

    @property
    def mean_speed_coverage(self) -> float:
        return _mean([p.speed_coverage for p in self.pairs])

    @property
    def mean_gap_coverage(self) -> float:
        return _mean([p.gap_coverage for p in self.pairs])

    def summary(self) -> dict:
        return {
            "file": str(self.run.path),
            "model": self.model.name,
            "parameters": _params_dict(self.model.params),
            "runs": self.runs if self.model.stochastic else 1,
            "seed": self.seed,
            "band": [metrics.LOW_Q, metrics.HIGH_Q],
            "pairs": [p.summary() for p in self.pairs],
            "skipped_pairs": [{"pair": k, "reason": v} for k, v in self.skipped.items()],
            "mean_speed_coverage": self.mean_speed_coverage,
            "mean_gap_coverage": self.mean_gap_coverage,
            "mean_rmse_speed_ms": _mean([p.rmse_speed_ms for p in self.pairs]),
            "mean_rmse_gap_m": _mean([p.rmse_gap_m for p in self.pairs]),
        }


def _mean(values) -> float:
    return float(np.mean(values)) if values else float("nan")


def _params_dict(params) -> dict:
    return asdict(params)


def lvp_problems(
    run: PlatoonRun, pair: int | str = "all"
) -> tuple[dict[int, list[PairSegment]], dict[int, str]]:
    """The segments of each requested pair, and the pairs left out with the reason.

    An explicitly requested pair that is missing or unusable is bad input; with "all",
    unusable pairs are skipped and reported.
    """
    if pair != "all":
        segments = pair_segments(run, int(pair))
        if not segments:
            raise InputError(f"{run.path}: pair {pair} has no stretch of >= 10 s without gaps")
        return {int(pair): segments}, {}
    found, skipped = {}, {}
    for n in run.pairs():
        segments = pair_segments(run, n)
        if segments:
            found[n] = segments
        else:
            skipped[n] = "no stretch of >= 10 s without gaps"
    if not found:
        raise InputError(f"{run.path}: no usable lead-vehicle pair (columns SpeedN, IVSN)")
    return found, skipped


def evaluate_pair(
    model: Model, pair: int, segments: list[PairSegment], runs: int, seed: int = 0
) -> PairResult:
    results, rec_v, rec_g, med_v, med_g, in_v, in_g = [], [], [], [], [], [], []
    widths_v, widths_g, is_v, is_g, collisions = [], [], [], [], 0
    for seg in segments:
        v, g, c = simulate_follower(model, seg.v_leader, seg.v_follower[0], seg.gap[0], runs, seed)
        bv, bg = metrics.band(v), metrics.band(g)
        results.append(SegmentResult(seg, bv, bg, c))
        collisions += c
        mv, mg = seg.speed_recorded, seg.gap_recorded
        rec_v.append(seg.v_follower[mv])
        rec_g.append(seg.gap[mg])
        med_v.append(bv.median[mv])
        med_g.append(bg.median[mg])
        in_v.append(metrics.inside(seg.v_follower, bv)[mv])
        in_g.append(metrics.inside(seg.gap, bg)[mg])
        is_v.append(metrics.interval_score(seg.v_follower, bv)[mv])
        is_g.append(metrics.interval_score(seg.gap, bg)[mg])
        widths_v.append(bv.width[mv])
        widths_g.append(bg.width[mg])
    cat = np.concatenate
    return PairResult(
        pair=pair,
        segments=results,
        speed_coverage=float(cat(in_v).mean()),
        gap_coverage=float(cat(in_g).mean()),
        rmse_speed_ms=metrics.rmse(cat(med_v), cat(rec_v)),
        rmse_gap_m=metrics.rmse(cat(med_g), cat(rec_g)),
        mean_speed_band_ms=float(cat(widths_v).mean()),
        mean_gap_band_m=float(cat(widths_g).mean()),
        interval_score_speed_ms=float(cat(is_v).mean()),
        interval_score_gap_m=float(cat(is_g).mean()),
        n_speed_samples=int(cat(in_v).size),
        n_gap_samples=int(cat(in_g).size),
        collisions=collisions,
    )


def validate_run(
    run: PlatoonRun, model: Model, pair: int | str = "all", runs: int = 200, seed: int = 0
) -> RunResult:
    """Validate `model` on the lead-vehicle problems of one recorded run."""
    if runs < 1:
        raise InputError(f"runs must be >= 1 (got {runs})")
    problems, skipped = lvp_problems(run, pair)
    pairs = [evaluate_pair(model, n, segs, runs, seed) for n, segs in problems.items()]
    return RunResult(run=run, model=model, runs=runs, seed=seed, pairs=pairs, skipped=skipped)
