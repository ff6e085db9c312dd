"""Where one plugin step's wall time goes, part by part, and how it grows with the fleet.

Runs the plugin on a `citynets` scenario (default: the small random city at size "test",
seed 1, 900 s; all private cars 2D-IIDM) and times every step: SUMO's step, the plugin's
step, and the plugin's parts, each wrapped with a timer (the fleet's read and, inside it,
the leader search along paths, the route refresh on a new lane and the rear vehicles; the
virtual leaders, limits ahead, braking cap, speed modes and the rest of constraints.py; the
accounting; the kernel call). It prints µs per step for each part, the plugin step's median
in bands of the number of controlled vehicles, and a least-squares fit of the step's time
to fixed µs + µs per vehicle. A wrapper adds about 0.3 µs per call, so the parts add up to
a little more than an unwrapped step. The first 60 s (compiling the kernels, the first
routes) are not timed.

    python tools/bench_step.py [--scenario city] [--size test] [--end 900] [--seed 1]
"""

import argparse
import collections
import functools
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

from sumo_iidm import cache
from sumo_iidm.plugin import (
    accounting,
    ahead,
    constraints,
    controller,
    membership,
    sense,
    sumocfg,
)
from sumo_iidm.plugin.assign import Choice
from sumo_iidm.sumo import citynets
from sumo_iidm.sumo.tools import sumo_binary

WARM_S = 60.0
# (owner, attribute, label): the parts timed; the controller calls constraints' and
# accounting's functions through their modules, so wrapping the module attribute times them.
PARTS = (
    (sense.Sensor, "read", "read the fleet (all of it)"),
    (sense.Sensor, "_walk", "  leader search along paths"),
    (controller.Plugin, "_moved", "  route ahead on a new lane"),
    (sense.Sensor, "_rears", "  rears still on the lane before a junction"),
    (sense.Sensor, "_ask", "  SUMO's getLeader"),
    (membership.Membership, "sync", "departures and arrivals"),
    (accounting, "applied", "overrides by cause"),
    (accounting, "cut_ins", "cut-ins"),
    (ahead.Ahead, "check", "once-a-second check of limits and routes"),
    (constraints, "obstacles", "lights, stops, lane ends"),
    (constraints, "lights", "light decisions"),
    (controller.Plugin, "_control", "the compiled kernel call"),
    (constraints, "ease_standing", "easing to standing obstacles"),
    (constraints, "above_limit", "above the allowed speed"),
    (constraints, "limits_ahead", "lower limits ahead"),
    (controller.Plugin, "_yields", "yielding to mergers"),
    (constraints, "relieve_cut_ins", "cut-in relief"),
    (constraints, "cap_braking", "braking cap"),
    (constraints, "near_conflict", "links with foes near"),
    (constraints, "speed_modes", "speed modes"),
)
BANDS = ((1, 20), (20, 50), (50, 100), (100, 200), (200, 400), (400, 10**9))


def timed(totals: collections.Counter, owner, name: str, label: str) -> None:
    original = getattr(owner, name)

    @functools.wraps(original)
    def wrapper(*args, **kwargs):
        t0 = time.perf_counter()
        try:
            return original(*args, **kwargs)
        finally:
            totals[label] += time.perf_counter() - t0

    setattr(owner, name, wrapper)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="city", choices=citynets.SCENARIOS)
    ap.add_argument("--size", default="test", choices=citynets.SIZES)
    ap.add_argument("--end", type=float, default=900.0, help="simulated s (default 900)")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    if not args.end > WARM_S:
        ap.error(f"--end must exceed the {WARM_S:g} s warm-up")

    import libsumo

    from sumo_iidm.plugin import Plugin

    warnings.simplefilter("ignore")
    totals: collections.Counter = collections.Counter()
    for owner, name, label in PARTS:
        timed(totals, owner, name, label)
    city = citynets.build(args.scenario, cache.root() / "citynets", seed=args.seed,
                          size=args.size)  # fmt: skip
    with tempfile.TemporaryDirectory() as tmp:
        res = sumocfg.resolve(sumocfg.Request(
            str(city.config), Path(tmp), mapping={"private": Choice("2d-iidm")},
            seed=args.seed, end=args.end, redirect=True))  # fmt: skip
        libsumo.start([sumo_binary(False), "-c", str(res.config), "--no-warnings", "true"])
        plugin = Plugin(libsumo, seed=args.seed, vtypes={"private": "2d-iidm"},
                        distributions=res.distributions)  # fmt: skip
        sim = libsumo.simulation
        while sim.getTime() < WARM_S - 1e-9:
            libsumo.simulationStep()
            plugin.step()
        totals.clear()
        fleet, step_us, sumo_us = [], [], []
        while sim.getTime() < args.end - 1e-9:
            t0 = time.perf_counter()
            libsumo.simulationStep()
            t1 = time.perf_counter()
            plugin.step()
            t2 = time.perf_counter()
            sumo_us.append(1e6 * (t1 - t0))
            step_us.append(1e6 * (t2 - t1))
            fleet.append(len(plugin.V))
        plugin.detach()
        libsumo.close()
    fleet, step_us, sumo_us = np.array(fleet), np.array(step_us), np.array(sumo_us)
    steps = fleet.size
    print(f"{args.scenario} ({args.size}, seed {args.seed}), {WARM_S:g}-{args.end:g} s: "
          f"{steps} steps, {fleet.mean():.1f} controlled vehicles a step on average")  # fmt: skip
    print(f"SUMO's step: {sumo_us.mean():8.1f} us a step")
    print(f"plugin step: {step_us.mean():8.1f} us a step (the parts below are inside it)")
    for _owner, _name, label in PARTS:
        print(f"  {1e6 * totals[label] / steps:8.1f} us  {label}")
    print("plugin step by controlled vehicles on the road (median us, steps):")
    for lo, hi in BANDS:
        m = (fleet >= lo) & (fleet < hi)
        if m.any():
            band = f"{lo}+" if hi > 10**8 else f"{lo}-{hi - 1}"
            print(f"  {band:>8}: {np.median(step_us[m]):7.0f} us ({int(m.sum())} steps)")
    busy = fleet > 0
    if np.unique(fleet[busy]).size > 1:
        fit = np.polyfit(fleet[busy], step_us[busy], 1)
        print(f"fit: {fit[1]:.0f} us fixed + {fit[0]:.2f} us per controlled vehicle")


if __name__ == "__main__":
    main()
