"""The reference backend: the SUMO-free engine. The Fleet is the whole world."""

import numpy as np

from .fleet import Events, Fleet


class ReferenceBackend:
    name = "reference"

    def __init__(self, fleet: Fleet):
        self.fleet = fleet

    def start(self) -> None:
        pass

    def advance(self, n_steps: int) -> Events:
        return self.fleet.advance(n_steps)

    def read(self, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return self.fleet.x[idx], self.fleet.v[idx]

    @property
    def collisions(self) -> int:
        return self.fleet.collisions

    def extra_summary(self) -> dict:
        return {}

    def close(self, complete: bool) -> None:
        pass
