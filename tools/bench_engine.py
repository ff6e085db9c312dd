"""Reference-engine throughput on the 700 km open road with 16,000 vehicles, no truncation.

Prints vehicle-steps per second on one core (the target is >= 100 million). The stepping
alone is timed, after a warm-up that compiles the kernels; the best of several repeats is
reported, since the machine's other load only ever slows a repeat down.

    python tools/bench_engine.py [--steps 3000] [--repeats 5] [--model 2d-iidm]
"""

import argparse
import os
import time

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np

from sumo_iidm.road import build_fleet
from sumo_iidm.scenario import load


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--model", default="2d-iidm")
    ap.add_argument("--vehicles", type=int, default=16000)
    args = ap.parse_args()
    density = args.vehicles / 700.0
    sc = load(
        "open-road",
        [f"traffic.density_veh_km={density}", "run.light_cone=false", f"model.name={args.model}"],
    )
    fleet = build_fleet(sc)
    fleet.advance(10)  # compile
    rates = []
    for _ in range(args.repeats):
        fleet = build_fleet(sc)
        n = fleet.tail
        t0 = time.perf_counter()
        fleet.advance(args.steps)
        wall = time.perf_counter() - t0
        rates.append(n * args.steps / wall)
    rates = np.array(rates)
    print(f"model {args.model}, {n} vehicles, {args.steps} steps x {args.repeats} repeats")
    print(
        f"vehicle-steps/s: best {rates.max() / 1e6:.1f} M, median {np.median(rates) / 1e6:.1f} M"
        f" ({1e9 / rates.max():.2f} ns per vehicle-step)"
    )


if __name__ == "__main__":
    main()
