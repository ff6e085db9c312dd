"""`sumo-iidm sumo`: run a user's SUMO scenario with the package's models driving mapped vTypes."""

from pathlib import Path

from ..errors import InputError
from .assign import parse_mapping, parse_settings
from .constraints import RIGHT_OF_WAY
from .options import DEFAULT_LOOKAHEAD, Options, add_sumo_settings
from .vtype_settings import counts_at_contact

OVERRIDE_STEP_HELP = ("run a config that names another step length at 0.1 s, the models' step "
                      "(SUMO's models of the other vehicles then step at 0.1 s too)")


def register(sub) -> None:
    p = sub.add_parser(
        "sumo",
        help="drive a SUMO scenario (.sumocfg) with 2D-IIDM for the vTypes that name a model",
    )
    p.add_argument(
        "-c", "--config", required=True,
        help="a .sumocfg file, or a bundled example: motorway, onramp, mixed",
    )  # fmt: skip
    p.add_argument(
        "--vtype",
        action="append",
        default=[],
        metavar="TYPE=MODEL[:SHARE]",
        help="drive vType or vTypeDistribution TYPE with MODEL (repeatable), e.g. "
        "passenger=2d-iidm; SHARE drives that fraction of its vehicles, e.g. private=2d-iidm:0.3",
    )
    p.add_argument(
        "--set",
        dest="settings",
        action="append",
        default=[],
        metavar="TYPE.NAME=VALUE",
        help="a model parameter of a vType, e.g. car.T3=1.0",
    )
    p.add_argument("--seed", type=int, help="SUMO's seed and the models' random numbers")
    p.add_argument("--end", type=float, help="end time, s (default: the config's, else all left)")
    p.add_argument(
        "--flow",
        action="append",
        default=[],
        metavar="ID=VEH_H",
        help="set flow ID's rate in veh/h, e.g. --flow ramp=600 (repeatable)",
    )
    p.add_argument(
        "--rubberneck",
        action="append",
        default=[],
        metavar="EDGE:GAMMA:PHI[:START:END]",
        help="a rubbernecking zone on EDGE (lane positions START..END m)",
    )
    p.add_argument("--lookahead", type=float, default=DEFAULT_LOOKAHEAD,
                   help="m within which leaders, lights, stops and lane ends are seen "
                        "(default %(default)s)")  # fmt: skip
    p.add_argument("--right-of-way", choices=RIGHT_OF_WAY, default="junctions",
                   help="where SUMO's safe speed (right of way, lights, foes) caps the model's: "
                        "near junctions with foes (default), everywhere, or nowhere (the "
                        "model ignores right of way; for comparison only)")  # fmt: skip
    add_sumo_settings(p)
    p.add_argument("--no-cooperate", action="store_true",
                   help="controlled vehicles do not slow down for vehicles merging from an "
                        "ending lane (acceleration lane, lane drop)")  # fmt: skip
    p.add_argument(
        "--redirect-outputs",
        action="store_true",
        help="write SUMO's outputs under DIR/outputs/ (always for bundled examples)",
    )
    p.add_argument("--override-step", action="store_true", help=OVERRIDE_STEP_HELP)
    p.add_argument("--gui", action="store_true", help="run in sumo-gui (through traci)")
    p.add_argument("--out", required=True, type=Path, help="output directory")
    p.set_defaults(handler=_handle)  # fmt: skip


def parse_flows(items: list[str]) -> dict[str, float]:
    out = {}
    for item in items:
        fid, sep, text = item.partition("=")
        try:
            rate = float(text)
        except ValueError:
            rate = -1.0
        if not sep or not fid or not rate >= 0.0:
            raise InputError(f"--flow expects ID=VEH_H with VEH_H >= 0 (got {item!r})")
        out[fid] = rate
    return out


def parse_rubberneck(item: str):
    """`EDGE:GAMMA:PHI[:START:END]` as a Rubberneck; its own checks name a value out of range."""
    from .controller import Rubberneck

    edge, *numbers = item.split(":")
    try:
        values = [float(x) for x in numbers]
    except ValueError:
        values = []
    if not edge or len(values) not in (2, 4):
        raise InputError(f"--rubberneck expects EDGE:GAMMA:PHI[:START:END] (got {item!r})")
    return Rubberneck(edge, *values)


def _handle(args) -> int:
    from . import sumocfg
    from .run import run

    if args.seed is not None and args.seed < 0:
        raise InputError("--seed must be a non-negative integer")
    if not args.lookahead > 0:
        raise InputError("--lookahead must be a positive number of metres")
    options = Options(
        rubberneck=[parse_rubberneck(z) for z in args.rubberneck],
        lookahead=args.lookahead,
        cooperate=not args.no_cooperate,
        right_of_way=args.right_of_way,
        plan_decel=args.plan_decel,
        min_gap=args.min_gap,
        jm_advance=args.jm_advance,
    )
    req = sumocfg.Request(
        config=args.config,
        out=args.out,
        mapping=parse_mapping(args.vtype),
        settings=parse_settings(args.settings),
        seed=args.seed,
        end=args.end,
        flows=parse_flows(args.flow),
        redirect=args.redirect_outputs,
        override_step=args.override_step,
        contact_collisions=counts_at_contact(options.min_gap),
    )
    s = run(req, gui=args.gui, options=options)
    models = ", ".join(sorted({v["model"] for v in s["vtypes"].values()}))
    print(
        f"{args.config}: {s['controlled_vehicles']} vehicles driven by {models} over "
        f"{s['steps']} steps; {s['overridden_speeds']} overridden speeds, "
        f"{s['collisions']['events']} collisions, {s['teleports']['all']} teleports; "
        f"{s['wall_s']:.1f} s -> {args.out}"
    )
    for w in s["warnings"]:
        print(f"warning: {w}")
    return 0
