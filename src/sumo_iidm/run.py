"""One run: scenario -> road and initial state -> stepping loop -> recorders -> outputs.

The backend (reference engine or SUMO) only advances the vehicles and reports their state;
what is recorded, and how, is the same for both.

Outputs in the run directory:
- `summary.json`: written first with `complete = false`, rewritten at the end; `complete`
  becomes true only when the run finished;
- `scenario.toml`: the fully resolved scenario and the versions that ran it;
- `trajectories.parquet`, `detectors.xml`, `spacetime.png`.
"""

import json
import math
import os
import time
from pathlib import Path

import numpy as np

from . import __version__
from .errors import InputError, RunError
from .progress import bar as progress_bar
from .record.detectors import LoopDetectors
from .record.stats import RegionStats
from .record.trajectories import TrajectoryWriter
from .road import build_fleet, light_cone_tail
from .scenario import Scenario, to_dict
from .scenario.toml_out import dumps

BACKENDS = ("reference", "sumo")


def versions() -> dict:
    import numba
    import numpy

    out = {"sumo_iidm": __version__, "numpy": numpy.__version__, "numba": numba.__version__}
    from importlib.metadata import PackageNotFoundError, version

    try:
        out["sumo"] = version("eclipse-sumo")
    except PackageNotFoundError:  # SUMO is optional for the reference backend
        out["sumo"] = None
    return out


def prepare_output(out: Path) -> None:
    """Create the run directory, or fail as bad input if it cannot be written."""
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / ".write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        raise InputError(f"cannot write to output directory {out}: {exc.strerror}") from None


# What a run writes; a rerun into the same directory first removes the previous run's, so
# that a failed rerun never sits next to an older run's finished-looking results.
OUTPUTS = (
    "summary.json",
    "scenario.toml",
    "trajectories.parquet",
    "detectors.xml",
    "spacetime.png",
    "run.sumocfg",
    "sumo.log",
    "detectors/e1.xml",
)


def clear_previous(out: Path) -> None:
    for name in OUTPUTS:
        (out / name).unlink(missing_ok=True)


def write_json(path: Path, data: dict) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(data, indent=2, default=_jsonable) + "\n")
    os.replace(tmp, path)


def _jsonable(value):
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    if isinstance(value, Path):
        return str(value)
    raise TypeError(type(value).__name__)


def make_backend(name: str, sc: Scenario, fleet, out: Path, gui: bool = False):
    if name == "reference":
        from .models import SUMO_MODELS

        if sc.model.name in SUMO_MODELS:
            raise InputError(f"model {sc.model.name} runs only with --backend sumo")
        if gui:
            raise InputError("--gui needs --backend sumo")
        from .engine.reference import ReferenceBackend

        return ReferenceBackend(fleet)
    if name == "sumo":
        try:
            from .sumo.backend import SumoBackend
        except ImportError:
            raise InputError("--backend sumo is not yet available") from None
        return SumoBackend(sc, fleet, out, gui=gui)
    raise InputError(f"unknown backend {name!r} (known: {', '.join(BACKENDS)})")


def run(
    sc: Scenario,
    out: Path,
    backend: str = "reference",
    gui: bool = False,
    progress: bool | None = None,
    plot: bool = True,
) -> dict:
    """Run `sc` and write its outputs to `out`; return the summary."""
    out = Path(out)
    if backend not in BACKENDS:
        raise InputError(f"unknown backend {backend!r} (known: {', '.join(BACKENDS)})")
    prepare_output(out)
    clear_previous(out)
    wall0 = time.perf_counter()
    p = sc.params
    fleet = build_fleet(sc)
    n_total = fleet.tail
    fleet.truncate(light_cone_tail(sc, fleet))
    summary = {
        "complete": False,
        "status": "running",
        "scenario": sc.name,
        "setup": sc.setup,
        "backend": backend,
        "model": sc.model.name,
        "seed": sc.run.seed,
        "n_vehicles": n_total,
        "n_simulated": fleet.tail,
        "steps": 0,
        "duration_s": sc.run.duration_s,
        "step_s": sc.run.step_s,
    }
    write_json(out / "summary.json", summary)
    resolved = to_dict(sc)
    resolved["versions"] = versions()
    (out / "scenario.toml").write_text(dumps(resolved))

    dt = sc.run.step_s
    steps = sc.steps
    record_every = round(sc.output.record_every_s / dt)
    period = round(sc.output.detector_period_s / dt)
    chunk = math.gcd(record_every, period)
    ring = sc.road.length_m if sc.setup == "ring" else 0.0
    lo, hi = sc.output.region_m
    traj = TrajectoryWriter(out / "trajectories.parquet", sc.output.accelerations)
    loops = None  # the virtual loops, for backends that step the shared fleet
    half = 0.5 * sc.run.duration_s
    stats = RegionStats(half, sc.run.duration_s - half, (hi - lo) / 1000.0)
    engine = None
    step_wall = 0.0
    done = 0
    reason = None
    finished = False
    try:
        engine = make_backend(backend, sc, fleet, out, gui)
        if engine.virtual_detectors:
            loops = LoopDetectors(
                sc.output.detectors_m, sc.output.detector_period_s, p.L_veh, out / "detectors.xml"
            )
        engine.start()

        def select(x):
            pos = np.mod(x, ring) if ring else x
            return (pos >= lo) & (pos <= hi)

        def record(t):
            ids, x, v, a, T = engine.snapshot(select)
            if ring:
                x = np.mod(x, ring)
            traj.add(t, ids, x, v, a, T)
            stats.add(t, v)

        record(0.0)
        # output.progress: on a terminal; run(progress=...) overrides it either way.
        enabled = progress if progress is not None else (None if sc.output.progress else False)
        bar = progress_bar(steps, "step", enabled, delay=3.0)
        while done < steps:
            n = min(chunk, steps - done)
            t_step = time.perf_counter()
            events = engine.advance(n)
            step_wall += time.perf_counter() - t_step
            done += n
            bar.update(n)
            if loops is not None:
                loops.add(events)
                if done % period == 0:
                    loops.close_interval(done * dt)
            if done % record_every == 0:
                record(done * dt)
            if engine.done():
                # Everyone has left the open road; the rest of the run is empty road.
                bar.update(steps - done)
                done = steps
        bar.close()
        finished = True
        if engine.collisions:
            reason = f"{engine.collisions} collisions (step, pair) with a negative bumper gap"
    except KeyboardInterrupt:
        reason = "interrupted (Ctrl-C)"
        raise
    except (RunError, InputError) as exc:
        reason = str(exc)
        raise
    except Exception as exc:
        reason = f"internal error: {type(exc).__name__}: {exc}"
        raise
    finally:
        complete = finished and reason is None
        if loops is not None:
            loops.finish(done * dt)
        traj.close()
        extra = {}
        if engine is not None:
            try:
                engine.close(complete)
                extra = engine.extra_summary()
            except RunError as exc:
                reason = reason or str(exc)
                complete = False
        summary.update(
            steps=done,
            wall_s=time.perf_counter() - wall0,
            step_wall_s=step_wall,
            collisions=engine.collisions if engine is not None else 0,
            stats=stats.result(),
            versions=versions(),
            **extra,
        )
        if complete:
            from .analysis.summary import classification

            summary["classification"] = classification(sc, out / "trajectories.parquet")
        if complete and plot:
            from .plots.spacetime import plot_run

            plot_run(
                out / "trajectories.parquet",
                out / "spacetime.png",
                p.v_max_kmh,
                f"{sc.name}: {sc.model.name}, {backend} backend, seed {sc.run.seed}",
                sc.output.region_m,
            )
        summary["complete"] = complete
        summary["status"] = "complete" if complete else "incomplete"
        if not complete:
            summary["reason"] = reason or "the run stopped early"
        write_json(out / "summary.json", summary)
    if not complete:
        raise RunError(summary["reason"])
    return summary
