"""Benchmark: the on-ramp pattern diagram in SUMO, runs per minute on 1 and 2 workers, and
the seconds one run takes per model.

The diagram is scenarios/sweeps/onramp-quick.toml (2 x 2 cells x 5 models, 600 s) unless
DIAGRAM names another definition, e.g. onramp (the default diagram of
`sumo-iidm onramp-patterns`, 175 runs of 1200 s). Each worker count runs the whole diagram
into a fresh directory, `--repeat` times; on a shared machine quote the best, with the load
average printed beside it. Prints figures; asserts nothing.

    python tools/bench_onramp.py [DIAGRAM] [--repeat 1] [--workers 1,2]
"""

import argparse
import os
import shutil
import tempfile
import time
from pathlib import Path

from sumo_iidm.reproduce import onramp


def time_diagram(d: onramp.Diagram, workers: int) -> tuple[float, object]:
    tmp = Path(tempfile.mkdtemp(prefix="bench_onramp_"))
    try:
        t0 = time.perf_counter()
        res = onramp.build(tmp, d, workers)
        wall = time.perf_counter() - t0
    finally:
        shutil.rmtree(tmp)
    assert res.failed == 0, "the diagram did not complete"
    return wall, res.table


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("diagram", nargs="?", default=onramp.QUICK)
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--workers", default="1,2")
    args = ap.parse_args()
    d = onramp.diagram(args.diagram)
    best = {}
    for rep in range(args.repeat):
        for workers in [int(w) for w in args.workers.split(",")]:
            load0 = os.getloadavg()[0]
            wall, runs = time_diagram(d, workers)
            n = len(runs)
            per_model = runs.groupby("model")["wall_s"].median()
            print(
                f"repeat {rep + 1}, {workers} worker(s): {n} runs in {wall:.1f} s "
                f"({60 * n / wall:.1f} runs/min), load average {load0:.1f} -> "
                f"{os.getloadavg()[0]:.1f}; median s per run: "
                + ", ".join(f"{m} {s:.1f}" for m, s in per_model.items())
            )
            best[workers] = min(best.get(workers, wall), wall)
    for workers, wall in sorted(best.items()):
        print(f"best, {workers} worker(s): {wall:.1f} s")
    if 1 in best and 2 in best:
        print(f"speed-up 1 -> 2 workers: {best[1] / best[2]:.2f}x")


if __name__ == "__main__":
    main()
