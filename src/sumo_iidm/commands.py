"""The `run` and `detectors` subcommands."""

import contextlib
import json
import sys
from pathlib import Path

from . import run as run_mod
from .errors import InputError
from .io import atomic_path
from .plugin import command as plugin_command
from .plugin.options import add_sumo_settings, settings_from_args
from .scenario import load
from .scenario.config import SEED_MAX


def add_scenario_arguments(p) -> None:
    """The arguments every command that runs a scenario shares."""
    p.add_argument("scenario", help="a scenario TOML file, or a bundled name (ring, open-road…)")
    p.add_argument(
        "--backend",
        default="sumo",
        choices=run_mod.BACKENDS,
        help="sumo (default; the library's run() defaults to reference): SUMO owns road, "
        "vehicles and detectors; reference: the SUMO-free engine",
    )
    p.add_argument("--model", help="model name, e.g. 2d-iidm, 2d-idm, idm, iidm, sumo-krauss")
    p.add_argument("--seed", type=int, help="the run's seed (run.seed), 0 to 2^64 - 1")
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scenario key, e.g. --set traffic.density_veh_km=31 (repeatable)",
    )
    p.add_argument(
        "--allow-long",
        action="store_true",
        help="run even if the time estimate exceeds a day (refused otherwise)",
    )


def scenario_from_args(args):
    extra = {}
    if args.model:
        extra["model.name"] = args.model
    if args.seed is not None:
        if not 0 <= args.seed <= SEED_MAX:
            raise InputError(f"--seed must be an integer from 0 to 2^64 - 1 (got {args.seed})")
        extra["run.seed"] = args.seed
    return load(args.scenario, args.overrides, extra)


def register(sub) -> None:
    p = sub.add_parser("run", help="run one scenario")
    add_scenario_arguments(p)
    p.add_argument("--gui", action="store_true", help="open sumo-gui (SUMO backend)")
    p.add_argument("--out", required=True, type=Path, help="output directory")
    p.set_defaults(handler=_run)

    p = sub.add_parser("compare", help="run a scenario with several models, side by side")
    which = p.add_mutually_exclusive_group(required=True)
    which.add_argument("scenario", nargs="?", help="a scenario TOML file, or a bundled name")
    which.add_argument("-c", "--config", help="your own .sumocfg instead (plugin/compare.py)")
    p.add_argument("--vtype", action="append", default=[], metavar="TYPE",
                   help="with -c: the vType or vTypeDistribution the models drive (repeatable)")
    p.add_argument("--seeds", default="1", help="with -c: FIRST-LAST or a list (default 1)")
    p.add_argument("--match-params", action="store_true",
                   help="with -c: give SUMO's models 2D-IIDM's parameters")
    p.add_argument("--end", type=float, help="with -c: end time, s (default: the config's)")
    p.add_argument("--workers", type=int, default=2, help="with -c: Dask worker processes")
    p.add_argument("--override-step", action="store_true",
                   help="with -c: " + plugin_command.OVERRIDE_STEP_HELP)
    add_sumo_settings(p, compare=True)
    p.add_argument(
        "--models",
        default="2d-iidm,2d-idm,sumo-krauss,sumo-idm",
        help="comma-separated model names (default: %(default)s)",
    )
    p.add_argument(
        "--backend",
        default="sumo",
        choices=run_mod.BACKENDS,
        help="backend of the paper's models (SUMO's models always run on SUMO)",
    )
    p.add_argument("--seed", type=int)
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    p.add_argument("--out", required=True, type=Path)
    p.set_defaults(handler=_compare)

    p = sub.add_parser("detectors", help="a run's detector XML as a table")
    p.add_argument("run_dir", type=Path)
    p.add_argument("--format", choices=("csv", "parquet"), default="csv")
    p.add_argument("--out", type=Path, help="output file (default: RUN_DIR/detectors.FORMAT)")
    p.set_defaults(handler=_detectors)


def _run(args) -> int:
    sc = scenario_from_args(args)
    summary = run_mod.run(
        sc, args.out, backend=args.backend, gui=args.gui, allow_long=args.allow_long
    )
    stats = summary["stats"]
    speed = stats["mean_speed_kmh"]
    print(
        f"{sc.name}: {summary['model']} on {summary['backend']}, {summary['n_vehicles']} "
        f"vehicles, {summary['steps']} steps in {summary['step_wall_s']:.1f} s; "
        f"mean speed {speed if speed is None else round(speed, 1)} km/h, "
        f"flow {stats['flow_veh_h']:.0f} veh/h -> {args.out}"
    )
    return 0


def _compare(args) -> int:
    if args.config is not None:
        from .plugin.compare import command

        return command(args)
    if (args.vtype or args.match_params or args.end is not None or args.seeds != "1"
            or args.override_step or settings_from_args(args).differs()):
        raise InputError("--vtype, --seeds, --match-params, --end, --override-step, "
                         "--plan-decel, --min-gap and --jm-advance go with -c USER.sumocfg")
    from .compare import compare, parse_models

    models = parse_models(args.models)
    extra = {} if args.seed is None else {"run.seed": args.seed}
    table = compare(args.scenario, models, args.out, args.overrides, extra, args.backend)
    for _, row in table.iterrows():
        print(
            f"{row['model']:>14}: {row['label']}, mean speed {row['mean_speed_kmh']:.1f} km/h, "
            f"flow {row['flow_veh_h']:.0f} veh/h"
        )
    print(f"comparison -> {args.out / 'comparison.md'}")
    return 0


def _detectors(args) -> int:
    from .record.detector_table import read_run_detectors

    table = read_run_detectors(args.run_dir)
    out = args.out or args.run_dir / f"detectors.{args.format}"
    with atomic_path(out) as tmp:
        if args.format == "csv":
            table.to_csv(tmp, index=False)
        else:
            table.to_parquet(tmp, index=False)
    note = ""
    with contextlib.suppress(InputError):
        summary = summary_of(args.run_dir)
        if not summary.get("complete"):
            note = f" (the run is incomplete: {summary.get('reason', 'no reason given')})"
    print(f"{len(table)} intervals -> {out}{note}", file=sys.stderr)
    return 0


def summary_of(run_dir: Path) -> dict:
    path = Path(run_dir) / "summary.json"
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError):
        raise InputError(f"{run_dir} has no readable summary.json") from None
