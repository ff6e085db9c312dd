"""One run of a user's SUMO scenario with the plugin, headless (libsumo) or in sumo-gui (traci).

Outputs in DIR:
- `summary.json`: written first with `complete = false`, rewritten when the run ends;
- `run.sumocfg` (+ `inputs/` for rewritten flows and redirected detectors): the resolved
  configuration, replayable in plain SUMO;
- `sumo.log`: SUMO's warnings and errors; `statistics.xml`: SUMO's own totals;
- `outputs/`: SUMO's outputs, when redirected.
"""

import contextlib
import math
import time
from pathlib import Path

from .. import io
from ..errors import InputError, RunError
from ..progress import bar as progress_bar
from ..run import open_directory, versions, write_json
from ..sumo.tools import sumo_binary
from . import sumocfg
from .assign import Choice
from .controller import Plugin
from .options import DEFAULTS, Options

OUTPUTS = ("summary.json", "run.sumocfg", "sumo.log", "statistics.xml")


def _api(gui: bool):
    if gui:
        import traci

        return traci
    import libsumo

    return libsumo


def run(req: sumocfg.Request, gui: bool = False, options: Options = DEFAULTS) -> dict:
    """Run the scenario of `req` to its end with the plugin driving by `options`; return the
    summary."""
    out = Path(req.out)
    with open_directory(out):  # one run per directory
        return _run(req, out, gui, options)


def _zone(z) -> dict:
    """A rubbernecking zone for summary.json: a zone to the lane's end has end_m null
    (strict JSON has no Infinity)."""
    return {**vars(z), "end_m": z.end_m if math.isfinite(z.end_m) else None}


def _run(req, out: Path, gui: bool, opts: Options) -> dict:
    for name in OUTPUTS:
        io.remove(out / name)
    wall0 = time.perf_counter()
    res = sumocfg.resolve(req)
    summary = {
        "complete": False,
        "status": "running",
        "config": str(res.source),
        "sumocfg": "run.sumocfg",
        "seed": req.seed,
        "lookahead_m": opts.lookahead,
        "cooperate": opts.cooperate,
        "right_of_way": opts.right_of_way,
        "plan_decel": opts.plan_decel,
        "min_gap": opts.min_gap,
        "jm_advance": opts.jm_advance,
        "rubberneck": [_zone(z) for z in opts.rubberneck],
        "vtypes": {
            t: {"model": a.model, "share": res.shares[t], "params": vars(a.params)}
            for t, a in res.assignments.items()
        },
        "versions": versions(),
    }
    write_json(out / "summary.json", summary)
    api = _api(gui)
    args = [sumo_binary(gui), "-c", str(res.config)]
    if gui:
        args += ["--start", "true", "--quit-on-end", "true"]
    plugin = None
    steps = 0
    step_wall = 0.0
    sim_time = None
    status, reason = "failed", "the run did not finish"
    try:
        try:
            api.start(args)
        except (api.TraCIException, api.FatalTraCIError) as err:
            raise RunError(f"SUMO failed to start: {err}") from None
        mapping = {t: Choice(a.model, res.shares[t]) for t, a in res.assignments.items()}
        settings = req.settings  # by vType or distribution: the plugin expands them
        plugin = Plugin(api, seed=req.seed or 0, vtypes=mapping, settings=settings,
                        distributions=res.distributions, **opts.keywords())  # fmt: skip
        # "everywhere" where the config turns on SUMO's sublane model (Plugin.modes)
        summary["right_of_way_applied"] = plugin.modes
        # libsumo's calls from compiled code, or from Python and why (sumo/compiled.py)
        summary["libsumo_calls"] = plugin.calls
        sim = api.simulation
        t_end = res.end
        begin = sim.getTime()
        # Simulated seconds on a terminal, after 3 s of wall time; a bar without a total
        # where the run ends only when the last vehicle has left.
        total = round(t_end - begin) if math.isfinite(t_end) else None
        with progress_bar(total, "s", delay=3.0) as bar:
            shown = begin
            while sim.getMinExpectedNumber() > 0 and sim.getTime() < t_end - 1e-9:
                t0 = time.perf_counter()
                api.simulationStep()
                plugin.step()
                step_wall += time.perf_counter() - t0
                steps += 1
                sim_time = sim.getTime()
                if sim_time - shown >= 1.0:
                    bar.update(round(sim_time - shown))
                    shown += round(sim_time - shown)
        status, reason = "complete", None
    except KeyboardInterrupt:
        status, reason = "interrupted", "interrupted (Ctrl-C or SIGTERM)"
        raise
    except (RunError, InputError) as err:
        status, reason = "failed", str(err)
        raise
    finally:
        # SUMO may already be gone; then there is nothing left to flush.
        with contextlib.suppress(api.TraCIException, api.FatalTraCIError):
            api.close()  # flushes SUMO's outputs
        summary.update(_result(plugin, res, status, reason, steps, step_wall, wall0, sim_time))
        write_json(out / "summary.json", summary)
    return summary


def _result(plugin, res, status, reason, steps, step_wall, wall0, sim_time) -> dict:
    c = plugin.counts if plugin is not None else None
    warnings = list(res.warnings) + (list(plugin.warnings) if plugin is not None else [])
    if c is not None:
        for vtype in res.assignments:
            if c.per_vtype.get(vtype, 0) == 0:
                warnings.append(
                    f"vType {vtype!r} maps to a model but none of its vehicles departed"
                )
    stats = sumocfg.read_statistics(res.statistics) if status == "complete" else {}
    out = {
        "complete": status == "complete",
        "status": status,
        "steps": steps,
        "sim_end_s": sim_time,
        "wall_s": round(time.perf_counter() - wall0, 3),
        "step_wall_s": round(step_wall, 3),
        "warnings": warnings,
    }
    if reason:
        out["reason"] = reason
    if c is not None:
        out.update(c.summary())
        out["emergency_brakings_sumo_all_vehicles"] = stats.get("emergencyBraking")
        out["us_per_controlled_vehicle_step"] = (
            round(1e6 * step_wall / c.controlled_vehicle_steps, 3)
            if c.controlled_vehicle_steps
            else None
        )
    out["sumo_statistics"] = stats or None
    return out
