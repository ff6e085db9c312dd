"""Per-call cost of libsumo's Python binding for what the plugin reads and writes each step.

A two-lane motorway (`--km` long) is filled at t = 0 with `--vehicles` vehicles; after a few
steps every call below is timed over all vehicles, `--repeats` times, and the median, minimum
and maximum microseconds per call are printed:

- the getters the plugin uses: getLeader, getSpeed, getLaneID, getAllowedSpeed, and setSpeed;
- getLeader in a Python loop against `map` over the same ids;
- vehicle subscriptions (speed, lane, allowed speed, leader) read by
  getAllSubscriptionResults, and one context subscription of the simulation (every
  vehicle's speed, lane and allowed speed) read by getContextSubscriptionResults: each the
  cost per vehicle of the step's extra time plus the read, against plain getters;
- the compiled calls for the fleet (sumo/compiled.py), per vehicle: speed, lane position
  and lane in one call, against the three raw getters mapped as the plugin maps them
  without it; setSpeed; getAllowedSpeed.

Asserts nothing; the figures go into the README and the issue.

    python tools/bench_libsumo_calls.py [--vehicles 2000] [--km 16] [--repeats 15]
"""

import argparse
import statistics
import tempfile
import time
from itertools import repeat
from pathlib import Path

from bench_plugin import write_routes  # the same motorway filled the same way
from sumo_iidm.plugin.examples import build_motorway
from sumo_iidm.sumo.tools import sumo_binary

LOOK_AHEAD_M = 100.0


def per_call_us(fn, n_calls: int, repeats: int) -> list[float]:
    """Microseconds per call of each repeat of `fn` (which makes n_calls calls)."""
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        out.append(1e6 * (time.perf_counter() - t0) / n_calls)
    return out


def line(name: str, us: list[float]) -> None:
    print(
        f"  {name:44s} median {statistics.median(us):7.3f}  min {min(us):7.3f}"
        f"  max {max(us):7.3f}  us"
    )


def step_us(ls) -> float:
    """Wall time of one simulation step, us."""
    t0 = time.perf_counter()
    ls.simulationStep()
    return 1e6 * (time.perf_counter() - t0)


def extra_step_us(ls, on, off, rounds: int) -> tuple[list[float], float]:
    """What `on` (a subscription) adds to a step, us: each round times a step without it and
    one with it, back to back, so that the traffic and the machine's load are alike."""
    extra, plain = [], []
    for _ in range(rounds):
        plain.append(step_us(ls))
        on()
        ls.simulationStep()  # the subscription's first evaluation is not the steady cost
        extra.append(step_us(ls) - plain[-1])
        off()
    return extra, statistics.median(plain)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vehicles", type=int, default=2000)
    ap.add_argument("--km", type=float, default=16.0)
    ap.add_argument("--edges", type=int, default=8)
    ap.add_argument("--repeats", type=int, default=15)
    args = ap.parse_args()
    import libsumo as ls

    tc = ls.constants
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        net = build_motorway(tmp, args.km * 1000.0, args.edges)
        write_routes(tmp / "r.rou.xml", args.vehicles, args.km * 1000.0, args.edges)
        ls.start([
            sumo_binary(False), "-n", str(net), "-r", str(tmp / "r.rou.xml"),
            "--step-length", "0.1", "--step-method.ballistic", "true", "--no-step-log", "true",
            "--insertion-checks", "none", "--max-depart-delay", "0", "--time-to-teleport",
            "-1", "--no-warnings", "true", "--seed", "1",
        ])  # fmt: skip
        for _ in range(5):
            ls.simulationStep()
        ids = list(ls.vehicle.getIDList())
        n, r = len(ids), args.repeats
        v = ls.vehicle
        print(f"{n} vehicles on a {args.km:g} km two-lane motorway; us per call, {r} repeats")
        speeds = {vid: v.getSpeed(vid) for vid in ids}

        def loop(fn):
            return lambda: [fn(vid) for vid in ids]

        print("getters and setSpeed, a Python loop over the vehicles:")
        leaders = per_call_us(lambda: [v.getLeader(i, LOOK_AHEAD_M) for i in ids], n, r)
        line("getLeader(vid, 100)", leaders)
        for name in ("getSpeed", "getLaneID", "getAllowedSpeed", "getLanePosition"):
            line(f"{name}(vid)", per_call_us(loop(getattr(v, name)), n, r))
        sets = per_call_us(lambda: [v.setSpeed(i, speeds[i]) for i in ids], n, r)
        line("setSpeed(vid, v)", sets)
        line(
            "getLeader via map",
            per_call_us(lambda: list(map(v.getLeader, ids, repeat(LOOK_AHEAD_M))), n, r),
        )
        line("getSpeed via map", per_call_us(lambda: list(map(v.getSpeed, ids)), n, r))
        for i in ids:
            v.setSpeed(i, -1.0)  # back to SUMO's own model

        def getters():
            return [
                (v.getSpeed(i), v.getLaneID(i), v.getAllowedSpeed(i), v.getLeader(i, LOOK_AHEAD_M))
                for i in ids
            ]

        print("four variables per vehicle (speed, lane, allowed speed, leader), per vehicle:")
        line("plain getters (4 calls)", per_call_us(getters, n, r))

        def subscribe():
            for i in ids:
                v.subscribe(i, [tc.VAR_SPEED, tc.VAR_LANE_ID, tc.VAR_ALLOWED_SPEED])
                v.subscribeLeader(i, LOOK_AHEAD_M)  # the leader joins the same subscription

        def unsubscribe():
            for i in ids:
                v.unsubscribe(i)

        extra, plain_step = extra_step_us(ls, subscribe, unsubscribe, r)
        subscribe()
        ls.simulationStep()
        read = per_call_us(v.getAllSubscriptionResults, n, r)
        unsubscribe()
        line("subscriptions: getAllSubscriptionResults", read)
        line("subscriptions: the step's extra time", [x / n for x in extra])
        # One context subscription of the simulation: every vehicle within 1e9 m of nothing.
        three = [tc.VAR_SPEED, tc.VAR_LANE_ID, tc.VAR_ALLOWED_SPEED]
        ctx = (tc.CMD_GET_VEHICLE_VARIABLE, 1e9)

        def ctx_on():
            ls.simulation.subscribeContext("", *ctx, three)

        def ctx_off():
            ls.simulation.unsubscribeContext("", *ctx)

        extra, _ = extra_step_us(ls, ctx_on, ctx_off, r)
        ctx_on()
        ls.simulationStep()
        read = per_call_us(lambda: ls.simulation.getContextSubscriptionResults(""), n, r)
        seen = len(ls.simulation.getContextSubscriptionResults(""))
        ctx_off()
        print(f"three variables per vehicle (speed, lane, allowed speed), {seen} in the context:")
        line("simulation context: getContextSubscriptionResults", read)
        line("simulation context: the step's extra time", [x / n for x in extra])
        line(
            "plain getters (3 calls)",
            per_call_us(
                lambda: [(v.getSpeed(i), v.getLaneID(i), v.getAllowedSpeed(i)) for i in ids], n, r
            ),
        )
        print(f"simulation step without subscriptions: median {plain_step / 1e3:.2f} ms")
        compiled_calls(ls, ids, r)
        ls.close()


def compiled_calls(ls, ids: list, r: int) -> None:
    """The compiled calls against libsumo's raw functions mapped over the fleet."""
    import libsumo._libsumo as raw
    import numpy as np

    from sumo_iidm.sumo import compiled

    batch = compiled.load()
    if batch is None:
        print(f"compiled calls: not available ({compiled.reason()})")
        return
    n = len(ids)
    v, pos, out = np.empty(n), np.empty(n), np.empty(n)
    lanes, _ = batch.read(ids, [], v, pos)

    def mapped():
        np.fromiter(map(raw.vehicle_getSpeed, ids), np.float64, n)
        list(map(raw.vehicle_getLaneID, ids))
        np.fromiter(map(raw.vehicle_getLanePosition, ids), np.float64, n)

    sent = np.full(n, np.nan)  # nothing sent yet: every speed goes
    print("the compiled calls (sumo/compiled.py), per vehicle:")
    line("speed, position, lane: raw getters mapped", per_call_us(mapped, n, r))
    line("speed, position, lane: compiled read", per_call_us(
        lambda: batch.read(ids, lanes, v, pos), n, r))  # fmt: skip
    line("setSpeed: raw, in a loop", per_call_us(
        lambda: [raw.vehicle_setSpeed(i, x) for i, x in zip(ids, v.tolist())], n, r))  # fmt: skip
    line("setSpeed: compiled", per_call_us(lambda: batch.set_speeds(ids, v, sent), n, r))
    line("getAllowedSpeed: compiled", per_call_us(lambda: batch.allowed_speeds(ids, out), n, r))
    for i in ids:
        ls.vehicle.setSpeed(i, -1.0)


if __name__ == "__main__":
    main()
