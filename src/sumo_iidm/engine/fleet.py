"""The state of the vehicles on one road, and the one call that advances it.

Both backends keep a `Fleet`. The reference engine advances it many steps at a time; the SUMO
controller advances it one step, then tells SUMO the new speeds.
"""

from dataclasses import dataclass, field
from types import ModuleType

import numpy as np

from .. import rng
from .step import (
    COLLISIONS,
    EVENTS,
    HEAD,
    TAIL,
    detector_positions,
    first_detector_index,
    stepper,
)

_EVENT_CAPACITY = 1 << 16


@dataclass
class Events:
    """Detector crossings found during `Fleet.advance`, in the order they were found."""

    det: np.ndarray
    vid: np.ndarray
    kind: np.ndarray  # step.FRONT or step.REAR
    time: np.ndarray  # s
    speed: np.ndarray  # m/s at the crossing


@dataclass
class Fleet:
    """Vehicles ordered front first: the leader of vehicle i is vehicle i-1.

    Positions are the front bumper, unwrapped (on a ring they keep growing), in metres.
    """

    model: ModuleType
    P: tuple  # the model's kernel parameters (Params.kernel())
    L_veh: float
    dt: float
    seed: int
    ids: np.ndarray
    x: np.ndarray
    v: np.ndarray
    ring_length: float = 0.0  # > 0 on a ring
    road_end: float = np.inf  # the front vehicle is removed once past this position
    bottleneck: np.ndarray = field(default_factory=lambda: np.zeros(4))
    leader_speed: np.ndarray = field(default_factory=lambda: np.zeros(0))
    det_pos: np.ndarray = field(default_factory=lambda: np.zeros(0))
    step: int = 0

    def __post_init__(self):
        n = self.ids.shape[0]
        self.ids = np.ascontiguousarray(self.ids, dtype=np.int64)
        self.x = np.array(self.x, dtype=np.float64)
        self.v = np.array(self.v, dtype=np.float64)
        self.a = np.zeros(n)
        self.rubbed = np.zeros(n, dtype=np.uint8)
        self.keys = rng.vehicle_keys(np.uint64(self.seed), self.ids)
        self.T = np.array(
            [
                self.model.new_time_gap(v, rng.draw(k, 0, rng.INIT), self.P)
                for v, k in zip(self.v, self.keys, strict=True)
            ],
            dtype=np.float64,
        )
        self.counters = np.array([0, n, 0, 0], dtype=np.int64)
        self.det_pos = np.sort(np.asarray(self.det_pos, dtype=np.float64))
        self.next_front = first_detector_index(self.x, 0.0, self.det_pos, self.ring_length)
        self.next_rear = first_detector_index(self.x, self.L_veh, self.det_pos, self.ring_length)
        # Where each vehicle's front and rear next meet a detector: one compare a step.
        self.front_at = detector_positions(self.next_front, self.det_pos, self.ring_length)
        self.rear_at = (
            detector_positions(self.next_rear, self.det_pos, self.ring_length) + self.L_veh
        )
        # The stepper stops early when fewer than two events per vehicle still fit; without
        # detectors there are no events and no buffer is needed.
        capacity = max(_EVENT_CAPACITY, 4 * n + 16) if self.det_pos.size else 0
        self._ev = [
            np.zeros(capacity, dtype=np.int64),
            np.zeros(capacity, dtype=np.int64),
            np.zeros(capacity, dtype=np.int64),
            np.zeros(capacity),
            np.zeros(capacity),
        ]

    @property
    def head(self) -> int:
        return int(self.counters[HEAD])

    @property
    def tail(self) -> int:
        return int(self.counters[TAIL])

    @property
    def collisions(self) -> int:
        return int(self.counters[COLLISIONS])

    def truncate(self, tail: int) -> None:
        """Drop the vehicles from index `tail` backwards (see `light_cone.cutoff`)."""
        self.counters[TAIL] = min(self.tail, tail)

    def advance(self, n_steps: int) -> Events:
        """Advance n steps; return the detector crossings found on the way."""
        advance = stepper(self.model)
        self.counters[EVENTS] = 0
        chunks = []
        remaining = n_steps
        while remaining > 0:
            done = advance(
                self.x,
                self.v,
                self.T,
                self.a,
                self.rubbed,
                self.keys,
                self.counters,
                self.step,
                remaining,
                self.dt,
                self.P,
                self.L_veh,
                self.ring_length,
                self.road_end,
                self.bottleneck,
                self.leader_speed,
                self.det_pos,
                self.next_front,
                self.next_rear,
                self.front_at,
                self.rear_at,
                *self._ev,
            )
            self.step += done
            remaining -= done
            if done == 0 and self.head >= self.tail:
                break  # every vehicle has left the road
            if remaining > 0 or self.counters[EVENTS] > 0:
                chunks.append(self._take_events())
        return concat_events(chunks)

    def _take_events(self) -> Events:
        n = int(self.counters[EVENTS])
        self.counters[EVENTS] = 0
        det, idx, kind, time, speed = (a[:n].copy() for a in self._ev)
        return Events(det, self.ids[idx], kind, time, speed)


def concat_events(chunks: list[Events]) -> Events:
    """The crossings of several stretches of steps, in order; empty arrays for none."""
    if not chunks:
        ints = [np.zeros(0, dtype=np.int64) for _ in range(3)]
        return Events(*ints, np.zeros(0), np.zeros(0))
    return Events(
        *(np.concatenate([getattr(c, f) for c in chunks]) for f in Events.__annotations__)
    )
