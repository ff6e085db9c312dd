"""Cost of driving SUMO with 2D-IIDM relative to SUMO's own IDM, in one SUMO run.

700 km road (the bundled three-edge network), 16,000 vehicles, no truncation. Blocks of steps
alternate between (a) the controller (speed mode 32, setSpeed of changed speeds, full read-back
every `--check-every` steps) and (b) SUMO's IDM (speed mode 31, setSpeed(-1), vType sumo-idm).
Switching between blocks is not timed. Prints figures; asserts nothing.

    python tools/bench_coupling.py [--block 100] [--rounds 3]
"""

import argparse
import tempfile
import time

import numpy as np

from sumo_iidm.engine.fleet import Fleet
from sumo_iidm.engine.step import Bottleneck
from sumo_iidm.models import module, parameters
from sumo_iidm.sumo import nets
from sumo_iidm.sumo.controller import Controller, SumoOptions
from sumo_iidm.sumo.files import CONTROLLED
from sumo_iidm.units import to_ms

N = 16000
LENGTH = 700000.0
MARGIN = 3000.0  # start everyone this far from the end, so that nobody arrives mid-benchmark


def make_fleet(params) -> Fleet:
    spacing = (LENGTH - MARGIN) / N
    x = LENGTH - MARGIN - (np.arange(N) + 0.5) * spacing
    return Fleet(
        model=module("2d-iidm"),
        P=params.kernel(),
        L_veh=params.L_veh,
        dt=0.1,
        seed=1,
        ids=np.arange(N),
        x=x,
        v=np.full(N, to_ms(params.v_max_kmh)),
        road_end=LENGTH,
        bottleneck=Bottleneck(630000.0, 630300.0, gamma=0.025, phi=0.02),
        det_pos=nets.road_detectors(),
    )


def to_native(ctl: Controller) -> None:
    vehicle = ctl.api.vehicle
    for vid in ctl.ids[ctl.fleet.head : ctl.fleet.tail]:
        vehicle.setSpeedMode(vid, 31)
        vehicle.setSpeed(vid, -1)
        vehicle.setType(vid, "sumo-idm")


def to_controlled(ctl: Controller) -> None:
    """Hand the vehicles back: the fleet takes SUMO's state as its own."""
    f = ctl.fleet
    idx = np.arange(f.head, f.tail)
    vehicle = ctl.api.vehicle
    for vid in ctl.ids[f.head : f.tail]:
        vehicle.setType(vid, CONTROLLED)
        vehicle.setSpeedMode(vid, 32)
    f.x[idx], f.v[idx] = ctl.read(idx)
    ctl._sent[idx] = np.nan  # force every speed to be sent again


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--block", type=int, default=100, help="steps per block")
    parser.add_argument("--rounds", type=int, default=3, help="pairs of blocks")
    parser.add_argument("--check-every", type=int, default=100)
    args = parser.parse_args()
    params = parameters("2d-iidm")
    road = nets.straight(LENGTH, nets.BUNDLED_BOTTLENECK)
    fleet = make_fleet(params)
    warm = make_fleet(params)
    warm.advance(2)  # compile the stepper outside the timings
    opts = SumoOptions(seed=1, check_every=args.check_every, extra_vtypes=("sumo-idm",))
    steps = 2 * args.block * args.rounds + 10
    with tempfile.TemporaryDirectory() as out:
        ctl = Controller(
            fleet, road, out, "2d-iidm", params, steps * 0.1, nets.road_detectors(), opts
        )
        t = time.perf_counter()
        ctl.start()
        print(
            f"start (files, preflight, insertion of {N} vehicles): {time.perf_counter() - t:.1f} s"
        )
        try:
            controlled, native = [], []
            step = ctl.api.simulationStep
            in_sumo = [0.0]

            def timed_step():
                t0 = time.perf_counter()
                step()
                in_sumo[0] += time.perf_counter() - t0

            ctl._simulation_step = timed_step  # splits the controller's time: SUMO vs Python
            python_side = []
            for _ in range(args.rounds):
                in_sumo[0] = 0.0
                t = time.perf_counter()
                for _ in range(args.block):
                    ctl.step()
                controlled.append((time.perf_counter() - t) / args.block)
                python_side.append(controlled[-1] - in_sumo[0] / args.block)
                to_native(ctl)
                t = time.perf_counter()
                for _ in range(args.block):
                    step()
                native.append((time.perf_counter() - t) / args.block)
                ctl.steps += args.block
                ctl.fleet.step += args.block
                to_controlled(ctl)
                ctl.check()
        finally:
            ctl.close()
    c, n = np.median(controlled), np.median(native)
    py = np.median(python_side)
    print(f"blocks of {args.block} steps, {args.rounds} of each; medians:")
    print(f"  2D-IIDM controller: {c * 1e3:7.2f} ms/step  {c / N * 1e6:.3f} us per vehicle-step")
    print(f"    of which outside simulationStep (stepper, setSpeed, checks): {py * 1e3:.2f} ms")
    print(f"  SUMO IDM          : {n * 1e3:7.2f} ms/step  {n / N * 1e6:.3f} us per vehicle-step")
    print(f"  ratio controller/IDM: {c / n:.2f} (goal <= 2.0)")
    print("  per block, controller ms:", " ".join(f"{x * 1e3:.1f}" for x in controlled))
    print("  per block, SUMO IDM ms:  ", " ".join(f"{x * 1e3:.1f}" for x in native))


if __name__ == "__main__":
    main()
