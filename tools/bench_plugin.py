"""Cost of the plugin relative to SUMO's own IDM, the same vehicles, alternating in one run.

A two-lane motorway (`--km` long, built like the bundled one with more edges) is filled at
t = 0 with `--vehicles` 2D-IIDM vehicles on both lanes. Blocks of `--block` steps alternate
between (a) the plugin driving every vehicle and (b) SUMO's own IDM (vType `sumo_idm`, speed
mode 31); switching is not timed. Prints the step-time ratio (a)/(b) of each round (a pair
of blocks) with its minimum, median and maximum, and the microseconds per controlled
vehicle-step; asserts nothing. Target (issue 19): median at most 1.5.

    python tools/bench_plugin.py [--vehicles 5000] [--km 40] [--block 100] [--rounds 5]
"""

import argparse
import tempfile
import time
from pathlib import Path

from sumo_iidm.plugin import Plugin
from sumo_iidm.plugin.examples import build_motorway
from sumo_iidm.sumo.tools import sumo_binary

ROUTES = """<routes>
    <vType id="iidm" length="5" minGap="2" accel="0.8" decel="1.5" emergencyDecel="9"
           maxSpeed="33.34" speedDev="0" carFollowModel="IDM" tau="1.65">
        <param key="sumo-iidm.model" value="2d-iidm"/>
    </vType>
    <vType id="sumo_idm" length="5" minGap="2" accel="0.8" decel="1.5" emergencyDecel="9"
           maxSpeed="33.34" speedDev="0" carFollowModel="IDM" tau="1.65"/>
    <route id="r" edges="{edges}"/>
{vehicles}
</routes>
"""


def write_routes(path: Path, n: int, length_m: float, n_edges: int) -> None:
    """n vehicles evenly over both lanes of the first 90 % of the road, at 20 m/s."""
    per_lane = (n + 1) // 2
    edge_len = length_m / n_edges
    rows = []
    for k in range(n):
        lane, j = k % 2, k // 2
        x = 0.9 * length_m * (1.0 - (j + 0.5) / per_lane)
        e = min(int(x // edge_len), n_edges - 1)
        edges = " ".join(f"e{i}" for i in range(e, n_edges))
        rows.append(
            f'    <vehicle id="v{k}" type="iidm" depart="0" departLane="{lane}" '
            f'departPos="{x - e * edge_len:.2f}" departSpeed="20"><route edges="{edges}"/>'
            "</vehicle>"
        )
    path.write_text(ROUTES.format(edges="e0", vehicles="\n".join(rows)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--vehicles", type=int, default=5000)
    parser.add_argument("--km", type=float, default=40.0)
    parser.add_argument("--edges", type=int, default=20)
    parser.add_argument("--block", type=int, default=100, help="steps per block")
    parser.add_argument("--rounds", type=int, default=5, help="pairs of blocks")
    args = parser.parse_args()
    import libsumo

    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        net = build_motorway(tmp, args.km * 1000.0, args.edges)
        write_routes(tmp / "r.rou.xml", args.vehicles, args.km * 1000.0, args.edges)
        libsumo.start([
            sumo_binary(False), "-n", str(net), "-r", str(tmp / "r.rou.xml"),
            "--step-length", "0.1", "--step-method.ballistic", "true", "--no-step-log", "true",
            "--insertion-checks", "none", "--max-depart-delay", "0", "--time-to-teleport",
            "-1", "--collision.action", "warn", "--collision.mingap-factor", "0",
            "--collision.check-junctions", "true",  # as the plugin sets it for any config
            "--no-warnings", "true", "--seed", "1",
        ])  # fmt: skip
        libsumo.simulationStep()
        ids = list(libsumo.vehicle.getIDList())
        print(f"{len(ids)} vehicles on a {args.km:g} km two-lane motorway of {args.edges} edges")
        plugin = Plugin(libsumo, seed=1)
        for _ in range(10):  # warm up: compile, settle insertion
            plugin.step()
            libsumo.simulationStep()
        plugin.detach()
        times = {"plugin": 0.0, "sumo_idm": 0.0}
        steps = {"plugin": 0, "sumo_idm": 0}
        vehicle_steps = 0
        ratios = []
        for _ in range(args.rounds):
            block = {}
            for mode in ("plugin", "sumo_idm"):
                if mode == "plugin":
                    for vid in libsumo.vehicle.getIDList():
                        libsumo.vehicle.setType(vid, "iidm")
                    plugin = Plugin(libsumo, seed=1)  # adopts every vehicle on the road
                    plugin.step()
                    libsumo.simulationStep()
                else:
                    for vid in libsumo.vehicle.getIDList():
                        libsumo.vehicle.setType(vid, "sumo_idm")
                        libsumo.vehicle.setSpeed(vid, -1.0)
                        libsumo.vehicle.setSpeedMode(vid, 31)
                before = plugin.counts.controlled_vehicle_steps
                t0 = time.perf_counter()
                for _ in range(args.block):
                    if mode == "plugin":
                        plugin.step()
                    libsumo.simulationStep()
                block[mode] = time.perf_counter() - t0
                times[mode] += block[mode]
                steps[mode] += args.block
                if mode == "plugin":
                    vehicle_steps += plugin.counts.controlled_vehicle_steps - before
                    # Give the vTypes back (minGap, tau), so that the next round's plugin
                    # adopts them as the first did, without a minGap warning.
                    plugin.detach()
            ratios.append(block["plugin"] / block["sumo_idm"])
        libsumo.close()
    per_plugin = times["plugin"] / steps["plugin"]
    per_idm = times["sumo_idm"] / steps["sumo_idm"]
    print(
        f"step with the plugin: {1e3 * per_plugin:.2f} ms; with SUMO's IDM: {1e3 * per_idm:.2f} ms"
    )
    r = sorted(ratios)
    print("ratio plugin / SUMO IDM per round: " + ", ".join(f"{x:.2f}" for x in ratios))
    print(f"min {r[0]:.2f}, median {r[len(r) // 2]:.2f}, max {r[-1]:.2f} (target: median <= 1.5)")
    print(
        f"{1e6 * times['plugin'] / vehicle_steps:.3f} us per controlled vehicle-step "
        f"(SUMO's step included); SUMO's IDM {1e6 * per_idm / len(ids):.3f} us per vehicle-step"
    )


if __name__ == "__main__":
    main()
