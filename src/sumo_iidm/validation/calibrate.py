"""Calibration of model parameters on lead-vehicle problems (scipy.optimize).

Objective, minimised over the chosen parameters within `BOUNDS`:
- stochastic models (2D-IDM, 2D-IIDM): 1 - (speed coverage + gap coverage) / 2, averaged
  over pairs, plus `TIE_BREAK_PER_M` x mean gap RMSE of the median, which orders parameter
  sets of equal coverage by how close the median runs to the data. The ensemble uses the
  fixed seeds seed..seed+runs-1 at every evaluation (common random numbers), so the
  objective is a deterministic, if piecewise-constant, function of the parameters.
- deterministic models (IDM, IIDM): the gap RMSE (m), averaged over pairs.
With `objective="interval"` stochastic models minimise instead the interval score of the band
(metrics.interval_score), speed in m/s plus gap / `GAP_SCALE_S`: coverage alone rewards ever
wider bands, the interval score does not.
Method: differential evolution (derivative-free, bounded; copes with the plateaus of a
coverage objective), started from the current parameter values; deterministic objectives
are smooth enough to be polished by L-BFGS-B afterwards.
"""

import math
import time
from dataclasses import asdict, dataclass

import numpy as np
from scipy.optimize import differential_evolution

from ..data.openacc import PairSegment, PlatoonRun
from ..errors import InputError, ParameterError
from ..models import parameters
from .lvp import Model
from .validate import evaluate_pair, lvp_problems

BOUNDS = {
    "v_max_kmh": (30.0, 160.0),
    "v_c_kmh": (10.0, 90.0),
    "a_max": (0.2, 4.0),
    "b": (0.3, 5.0),
    "d0": (0.3, 6.0),
    "T1": (0.05, 2.5),
    "T2": (0.0, 3.0),
    "T3": (0.05, 2.5),
    "T4": (0.0, 3.0),
    "p": (0.001, 0.2),
    "p1": (0.001, 0.2),
    "p2": (0.001, 0.2),
    "T": (0.2, 3.0),
    "delta": (1.0, 8.0),
}
TIE_BREAK_PER_M = 1e-3
GAP_SCALE_S = 10.0  # s: a 10 m gap error weighs like a 1 m/s speed error
OBJECTIVES = ("coverage", "interval")
PENALTY = 1e6  # an invalid parameter combination (e.g. v_c >= v_max): worse than any score

# What crossval and the bench fit by default: the parameters that shape car following.
DEFAULT_FIT = {
    "2d-iidm": ("v_max_kmh", "a_max", "b", "T1", "T2", "T3", "T4"),
    "2d-iidm-fcd": ("v_max_kmh", "a_max", "b", "T1", "T2", "T3", "T4"),
    "2d-idm": ("v_max_kmh", "a_max", "b", "T1", "T2"),
    "idm": ("v_max_kmh", "a_max", "b", "T", "d0"),
    "iidm": ("v_max_kmh", "a_max", "b", "T", "d0"),
}


@dataclass(frozen=True)
class Settings:
    fit: tuple[str, ...]
    runs: int = 20  # ensemble size per evaluation (stochastic models)
    seed: int = 0  # first seed of the common random numbers
    maxiter: int = 6  # differential-evolution generations
    popsize: int = 5  # population = popsize x number of fitted parameters
    optimizer_seed: int = 0
    objective: str = "coverage"  # or "interval" (stochastic models only)


@dataclass(frozen=True)
class Calibration:
    model: Model  # fitted
    start: Model
    objective: str
    value: float
    start_value: float
    scores: dict  # in-sample speed/gap coverage and RMSE of the fitted model
    evaluations: int
    wall_s: float


Problems = list[tuple[int, list[PairSegment]]]


def collect_problems(runs: list[PlatoonRun]) -> Problems:
    problems = []
    for run in runs:
        found, _ = lvp_problems(run, "all")
        problems.extend(found.items())
    return problems


def score(model: Model, problems: Problems, runs: int, seed: int) -> dict:
    """Pair-averaged coverages and RMSEs of `model` on `problems`."""
    results = [evaluate_pair(model, n, segs, runs, seed) for n, segs in problems]
    return {
        "speed_coverage": float(np.mean([r.speed_coverage for r in results])),
        "gap_coverage": float(np.mean([r.gap_coverage for r in results])),
        "rmse_speed_ms": float(np.mean([r.rmse_speed_ms for r in results])),
        "rmse_gap_m": float(np.mean([r.rmse_gap_m for r in results])),
        "mean_speed_band_ms": float(np.mean([r.mean_speed_band_ms for r in results])),
        "interval_score_speed_ms": float(np.mean([r.interval_score_speed_ms for r in results])),
        "interval_score_gap_m": float(np.mean([r.interval_score_gap_m for r in results])),
    }


def objective(model: Model, scores: dict, kind: str = "coverage") -> float:
    if model.stochastic and kind == "interval":
        return scores["interval_score_speed_ms"] + scores["interval_score_gap_m"] / GAP_SCALE_S
    if model.stochastic:
        cov = 0.5 * (scores["speed_coverage"] + scores["gap_coverage"])
        return 1.0 - cov + TIE_BREAK_PER_M * scores["rmse_gap_m"]
    return scores["rmse_gap_m"]


def objective_name(model: Model, kind: str = "coverage") -> str:
    if model.stochastic and kind == "interval":
        return f"interval score: speed (m/s) + gap (m) / {GAP_SCALE_S:g} s"
    if model.stochastic:
        return "1 - mean(speed, gap coverage) + 1e-3/m * gap RMSE"
    return "gap RMSE (m)"


def check_fit(model: Model, fit: tuple[str, ...]) -> None:
    known = [k for k in asdict(model.params) if k in BOUNDS]
    bad = [k for k in fit if k not in known]
    if not fit or bad:
        raise InputError(
            f"cannot fit {', '.join(bad) or 'nothing'} for model {model.name} "
            f"(fittable: {', '.join(known)})"
        )
    if len(set(fit)) != len(fit):
        raise InputError(f"--fit names a parameter twice: {','.join(fit)}")


def calibrate(runs: list[PlatoonRun], start: Model, settings: Settings) -> Calibration:
    """Fit `settings.fit` of `start` to the lead-vehicle problems of `runs`."""
    check_fit(start, settings.fit)
    if settings.objective not in OBJECTIVES:
        raise InputError(f"objective must be one of {', '.join(OBJECTIVES)}")
    if settings.runs < 1:
        raise InputError(f"runs must be >= 1 (got {settings.runs})")
    problems = collect_problems(runs)
    base = asdict(start.params)
    bounds = [BOUNDS[k] for k in settings.fit]
    evaluations = 0

    def model_at(x) -> Model:
        overrides = {**base, **dict(zip(settings.fit, map(float, x), strict=True))}
        return Model(start.name, parameters(start.name, overrides))

    def f(x) -> float:
        nonlocal evaluations
        evaluations += 1
        try:
            m = model_at(x)
        except ParameterError:
            return PENALTY
        value = objective(m, score(m, problems, settings.runs, settings.seed), settings.objective)
        return value if math.isfinite(value) else PENALTY

    t0 = time.perf_counter()
    x0 = np.clip([base[k] for k in settings.fit], *np.array(bounds).T)
    start_value = f(x0)
    result = differential_evolution(
        f,
        bounds,
        x0=x0,
        maxiter=settings.maxiter,
        popsize=settings.popsize,
        seed=settings.optimizer_seed,
        polish=not start.stochastic,
        tol=0.0,
        init="latinhypercube",
    )
    best_x, best = (result.x, float(result.fun)) if result.fun <= start_value else (x0, start_value)
    fitted = model_at(best_x)
    return Calibration(
        model=fitted,
        start=start,
        objective=objective_name(start, settings.objective),
        value=best,
        start_value=start_value,
        scores=score(fitted, problems, settings.runs, settings.seed),
        evaluations=evaluations,
        wall_s=time.perf_counter() - t0,
    )


def report(result: Calibration, settings: Settings, files: list[str]) -> dict:
    """What calibration.json holds: the settings, the fit and the in-sample scores."""
    return {
        "files": files,
        "model": result.start.name,
        "fit": list(settings.fit),
        "bounds": {k: list(BOUNDS[k]) for k in settings.fit},
        "objective": result.objective,
        "method": f"differential_evolution(maxiter={settings.maxiter}, popsize={settings.popsize})",
        "runs": settings.runs if result.start.stochastic else 1,
        "seed": settings.seed,
        "start": {k: asdict(result.start.params)[k] for k in settings.fit},
        "fitted": {k: asdict(result.model.params)[k] for k in settings.fit},
        "parameters": asdict(result.model.params),
        "start_value": result.start_value,
        "value": result.value,
        "in_sample": result.scores,
        "evaluations": result.evaluations,
        "wall_s": result.wall_s,
    }
