"""Scores of a simulated ensemble against a recorded trajectory.

Band: the 5 % and 95 % quantiles over runs at every sample (the 90 % band of Fig. 8).
Coverage: the fraction of recorded samples inside the band, ends included; `atol` allows for
the rounding of the recorded values (5 decimals in the OpenACC files), so that a
deterministic model reproducing its own output scores 1.
RMSE: of the band median against the recorded samples.
"""

from dataclasses import dataclass

import numpy as np

LOW_Q, HIGH_Q = 0.05, 0.95
ATOL = 1e-5


@dataclass(frozen=True)
class Band:
    low: np.ndarray
    median: np.ndarray
    high: np.ndarray

    @property
    def width(self) -> np.ndarray:
        return self.high - self.low


def band(samples: np.ndarray, low_q: float = LOW_Q, high_q: float = HIGH_Q) -> Band:
    """The quantile band of `samples` (runs, n) over runs."""
    low, median, high = np.quantile(samples, [low_q, 0.5, high_q], axis=0)
    return Band(low=low, median=median, high=high)


def inside(recorded: np.ndarray, b: Band, atol: float = ATOL) -> np.ndarray:
    return (recorded >= b.low - atol) & (recorded <= b.high + atol)


def coverage(recorded: np.ndarray, b: Band, mask: np.ndarray, atol: float = ATOL) -> float:
    """Fraction of the samples selected by `mask` that lie inside the band."""
    n = int(mask.sum())
    return float(inside(recorded, b, atol)[mask].sum() / n) if n else float("nan")


def interval_score(recorded: np.ndarray, b: Band, alpha: float = LOW_Q + 1 - HIGH_Q):
    """Per-sample interval score of the central (1 - alpha) band (Gneiting & Raftery 2007).

    Width plus 2/alpha times the distance by which the sample falls outside: a proper score,
    minimised by the true quantiles, so unlike coverage it does not reward a wider band.
    """
    below = np.maximum(b.low - recorded, 0.0)
    above = np.maximum(recorded - b.high, 0.0)
    return b.width + (2.0 / alpha) * (below + above)


def rmse(simulated: np.ndarray, recorded: np.ndarray, mask: np.ndarray | None = None) -> float:
    err = simulated - recorded if mask is None else (simulated - recorded)[mask]
    return float(np.sqrt(np.mean(err * err))) if err.size else float("nan")
