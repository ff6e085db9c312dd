"""Summary statistics over the second half of the run, inside the recorded region."""

import numpy as np

from ..units import to_kmh

STOPPED_MS = 0.1  # a vehicle below 0.1 m/s counts as stopped

# The statistics of `RegionStats.result` that tables of runs (sweeps, comparisons) carry.
STAT_COLUMNS = (
    "mean_speed_kmh",
    "min_speed_kmh",
    "flow_veh_h",
    "density_veh_km",
    "stopped_fraction",
)


class RegionStats:
    def __init__(self, t_from: float, window_s: float, region_km: float):
        self.t_from = t_from
        self.window_s = window_s
        self.region_km = region_km
        self.snapshots = 0
        self.samples = 0
        self.sum_v = 0.0
        self.min_v = np.inf
        self.stopped = 0

    def add(self, t: float, v: np.ndarray) -> None:
        if t < self.t_from - 1e-9:
            return
        self.snapshots += 1
        if v.size:
            self.samples += v.size
            self.sum_v += float(np.sum(v))
            self.min_v = min(self.min_v, float(np.min(v)))
            self.stopped += int(np.count_nonzero(v < STOPPED_MS))

    def result(self) -> dict:
        if self.samples == 0:
            return {
                "window_s": self.window_s,
                "mean_speed_kmh": None,
                "min_speed_kmh": None,
                "flow_veh_h": 0.0,
                "density_veh_km": 0.0,
                "stopped_fraction": None,
            }
        mean_v = to_kmh(self.sum_v / self.samples)
        density = self.samples / max(self.snapshots, 1) / self.region_km
        return {
            "window_s": self.window_s,
            "mean_speed_kmh": mean_v,  # space-mean speed: all vehicles in the region
            "min_speed_kmh": to_kmh(self.min_v),
            "flow_veh_h": density * mean_v,  # q = rho * v
            "density_veh_km": density,
            "stopped_fraction": self.stopped / self.samples,
        }
