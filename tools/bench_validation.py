"""Validation benchmark on the OpenACC runs: uncalibrated 2D-IIDM, then cross-validation.

Usage: python tools/bench_validation.py [--data DIR] [--runs 200] [--models 2d-iidm,2d-idm,idm]
       [--workers N] [--json FILE]
The issue's goal: >= 90 % of recorded speeds inside the 5-95 % band on held-out runs.
"""

import argparse
import json
import sys
import time
from pathlib import Path

from sumo_iidm.data.openacc import read_run
from sumo_iidm.validation.config import load_model
from sumo_iidm.validation.crossval import cross_validate, markdown
from sumo_iidm.validation.validate import validate_run

DATA = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "openacc"
GOAL = 0.90


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=DATA)
    ap.add_argument("--runs", type=int, default=200, help="runs per evaluation")
    ap.add_argument("--models", default="2d-iidm,2d-idm,idm")
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--json", type=Path, help="also write the cross-validation result here")
    args = ap.parse_args()
    paths = sorted(args.data.glob("*.csv"))
    if not paths:
        print(f"no OpenACC CSVs in {args.data}", file=sys.stderr)
        return 2

    t0 = time.perf_counter()
    model = load_model("2d-iidm")
    print(f"uncalibrated 2d-iidm (Section 3 parameters), {args.runs} runs per pair:")
    for path in paths:
        t = time.perf_counter()
        r = validate_run(read_run(path), model, "all", args.runs, seed=0)
        print(
            f"  {path.stem}: speed coverage {r.mean_speed_coverage:.1%}, gap coverage "
            f"{r.mean_gap_coverage:.1%} over {len(r.pairs)} pairs ({time.perf_counter() - t:.1f} s)"
        )
    t_uncal = time.perf_counter() - t0

    models = tuple(m for m in args.models.split(",") if m)
    result = cross_validate(
        paths,
        models,
        eval_runs=args.runs,
        workers=args.workers,
        progress=lambda f: print(
            f"  {f['model']} on {f['train']}: held-out {f['held_out_speed_coverage']:.1%}",
            flush=True,
        ),
    )
    print("\ncross-validation (calibrate on one run, evaluate on the other three):\n")
    print(markdown(result))
    for m, s in result["summary"].items():
        if not load_model(m).stochastic:
            print(f"{m}: deterministic, its band has zero width: compare it by RMSE, not coverage")
            continue
        verdict = "meets" if s["held_out_speed_coverage"] >= GOAL else "falls short of"
        print(
            f"{m}: held-out speed coverage {s['held_out_speed_coverage']:.1%} {verdict} {GOAL:.0%}"
        )
    if args.json:
        args.json.write_text(json.dumps(result, indent=2) + "\n")
    print(
        f"\nwall time: uncalibrated {t_uncal:.1f} s, cross-validation {result['wall_s']:.1f} s, "
        f"total {time.perf_counter() - t0:.1f} s"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
