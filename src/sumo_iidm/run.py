"""One run: scenario -> road and initial state -> stepping loop -> recorders -> outputs.

The backend (reference engine or SUMO) only advances the vehicles and reports their state;
what is recorded, and how, is the same for both. `run` has three parts:

1. `prepare`: everything that can refuse the input (the memory estimate, the fleet, the
   time estimate, the backend and its network). Nothing in the run directory is touched before it passed.
2. `open_outputs` and `step`: under the directory's lock (a second run into the same
   directory is refused), the previous run's outputs are removed, the summary is written
   with `complete = false`, and the backend is stepped while the recorders write.
3. `finish`: the recorders and the backend are closed whatever happened; a run that reached
   its end is classified and plotted; the summary is written last.

Outputs in the run directory:
- `summary.json`: written first with `complete = false`, rewritten at the end; `complete`
  becomes true only when the run finished;
- `scenario.toml`: the fully resolved scenario and the versions that ran it;
- `trajectories.parquet` (`trajectories.parts/` while running, or after a kill),
  `detectors.xml`, `spacetime.png`.
"""

import contextlib
import json
import math
import signal
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import tomli_w

from . import __version__, io, memory
from .errors import InputError, RunError, StepFault
from .progress import bar as progress_bar
from .record.detectors import LoopDetectors
from .record.stats import RegionStats
from .record.trajectories import PARTS, TrajectoryWriter
from .road import build_fleet, light_cone_tail
from .scenario import Scenario, to_dict
from .scenario.config import estimate
from .units import to_ms

BACKENDS = ("reference", "sumo")
# A kill loses at most this much wall time of trajectories: they reach a closed part at the
# first detector interval after CHECKPOINT_WALL_S, or after LONG_CHECKPOINT_WALL_S at most.
CHECKPOINT_WALL_S = 5.0
LONG_CHECKPOINT_WALL_S = 30.0

# What a run writes; a rerun into the same directory first removes the previous run's, so
# that a failed rerun never sits next to an older run's finished-looking results.
OUTPUTS = (
    "summary.json",
    "scenario.toml",
    "trajectories.parquet",
    PARTS,
    "detectors.xml",
    "spacetime.png",
    "run.sumocfg",
    "sumo.log",
    "detectors/e1.xml",
)


def versions() -> dict:
    from importlib.metadata import PackageNotFoundError, version

    import numba

    out = {"sumo_iidm": __version__, "numpy": np.__version__, "numba": numba.__version__}
    try:
        out["sumo"] = version("eclipse-sumo")
    except PackageNotFoundError:  # a source tree on sys.path without the SUMO wheel
        out["sumo"] = None
    return out


def write_json(path: Path, data: dict) -> None:
    """A run's summary as strict JSON, which has no NaN or Infinity. A summary that holds a
    number that is not finite is a failed run: it is written with null in that number's
    place, marked failed with the fields named, and RunError names them."""
    bad = list(_non_finite(data))
    if bad:
        reason = f"non-finite numbers in {Path(path).name}: {', '.join(bad)}"
        data.update(complete=False, status="failed", reason=reason)
        data = _finite_or_null(data)
    io.atomic_write(path, json.dumps(data, indent=2, default=_jsonable, allow_nan=False) + "\n")
    if bad:
        raise RunError(reason)


def _is_number(value) -> bool:
    return isinstance(value, float | np.floating)


def _non_finite(value, where: str = ""):
    """The fields of a summary (dotted names, list indices) that hold NaN or an infinity."""
    if isinstance(value, dict):
        for k, v in value.items():
            yield from _non_finite(v, f"{where}.{k}" if where else str(k))
    elif isinstance(value, list | tuple):
        for k, v in enumerate(value):
            yield from _non_finite(v, f"{where}[{k}]")
    elif _is_number(value) and not math.isfinite(value):
        yield f"{where} = {value}"


def _finite_or_null(value):
    if isinstance(value, dict):
        return {k: _finite_or_null(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite_or_null(v) for v in value]
    return None if _is_number(value) and not math.isfinite(value) else value


def _jsonable(value):
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    if isinstance(value, Path):
        return str(value)
    raise TypeError(type(value).__name__)


# ---- 1. prepare: validate everything, touch nothing -------------------------------------


@dataclass
class Job:
    sc: Scenario
    out: Path
    backend: str
    engine: object  # ReferenceBackend or SumoBackend
    n_vehicles: int  # before the light-cone truncation
    n_simulated: int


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
        from .sumo.backend import SumoBackend

        return SumoBackend(sc, fleet, out, gui=gui)
    raise InputError(f"unknown backend {name!r} (known: {', '.join(BACKENDS)})")


def simulated_fleet(sc: Scenario):
    """The fleet at t = 0 and its size before the light-cone truncation (`fleet.tail` after)."""
    try:
        fleet = build_fleet(sc)
    except StepFault as exc:  # a non-finite initial state is bad input
        raise InputError(str(exc)) from None
    n_vehicles = fleet.tail
    fleet.truncate(light_cone_tail(sc, fleet))
    return fleet, n_vehicles


def time_estimate(sc: Scenario, fleet, backend: str) -> memory.Duration:
    """The lower bound on the run's wall time (memory.duration) for the simulated vehicles."""
    x = fleet.x[fleet.head : fleet.tail]
    v_max = to_ms(sc.params.v_max_kmh)
    return memory.duration(sc.steps, sc.run.step_s, x, fleet.road_end, v_max, backend)


def prepare(
    sc: Scenario, out: Path, backend: str, gui: bool = False, allow_long: bool = False
) -> Job:
    """Build the fleet and the backend; raise InputError for anything that cannot run
    (also a run estimated to take more than a day, unless `allow_long`)."""
    if backend not in BACKENDS:
        raise InputError(f"unknown backend {backend!r} (known: {', '.join(BACKENDS)})")
    memory.require(estimate(sc, backend))
    fleet, n_vehicles = simulated_fleet(sc)
    memory.require_time(time_estimate(sc, fleet, backend), allow_long)
    engine = make_backend(backend, sc, fleet, out, gui)
    return Job(sc, Path(out), backend, engine, n_vehicles, fleet.tail)


# ---- 2. open the outputs and step ---------------------------------------------------------


@contextlib.contextmanager
def open_directory(out: Path):
    """Create the run directory and hold its lock; refuse one that cannot be written."""
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot write to output directory {out}: {exc.strerror}") from None
    with io.directory_lock(out):
        try:
            tempfile.TemporaryFile(dir=out).close()
        except OSError as exc:
            raise InputError(f"cannot write to output directory {out}: {exc.strerror}") from None
        yield


def clear_previous(out: Path) -> None:
    io.remove_temporaries(out)
    for name in OUTPUTS:
        io.remove(out / name)


@dataclass
class Recorders:
    """What the run writes while it steps: trajectories, region statistics, virtual loops."""

    sc: Scenario
    traj: TrajectoryWriter
    stats: RegionStats
    loops: LoopDetectors | None = None
    last_checkpoint: float = field(default_factory=time.perf_counter)

    def record(self, engine, t: float) -> None:
        sc = self.sc
        ring = sc.road.length_m if sc.setup == "ring" else 0.0
        lo, hi = sc.output.region_m

        def select(x):
            pos = np.mod(x, ring) if ring else x
            return (pos >= lo) & (pos <= hi)

        ids, x, v, a, T = engine.snapshot(select)
        if ring:
            x = np.mod(x, ring)
        self.traj.add(t, ids, x, v, a, T)
        self.stats.add(t, v)

    def add_events(self, events) -> None:
        if self.loops is not None and events is not None:
            self.loops.add(events)

    def checkpoint(self) -> None:
        self.traj.checkpoint()
        self.last_checkpoint = time.perf_counter()


def open_outputs(job: Job) -> tuple[dict, Recorders]:
    """Replace the previous run's outputs by this run's summary (incomplete) and recorders."""
    sc, out = job.sc, job.out
    clear_previous(out)
    summary = {
        "complete": False,
        "status": "incomplete",
        # What a run that is killed leaves behind; a run that ends in any other way says why.
        "reason": "the run has not finished: it is still running, or it was killed",
        "scenario": sc.name,
        "setup": sc.setup,
        "backend": job.backend,
        "model": sc.model.name,
        # the reading of eqs (3), (5) for the models that draw time gaps (models.base)
        **({"time_gap": p.time_gap} if hasattr(p := sc.params, "time_gap") else {}),
        "seed": sc.run.seed,
        "n_vehicles": job.n_vehicles,
        "n_simulated": job.n_simulated,
        "steps": 0,
        "duration_s": sc.run.duration_s,
        "step_s": sc.run.step_s,
    }
    write_json(out / "summary.json", summary)
    resolved = to_dict(sc)
    resolved["versions"] = versions()
    io.atomic_write(out / "scenario.toml", tomli_w.dumps(resolved))
    half = 0.5 * sc.run.duration_s
    lo, hi = sc.output.region_m
    rec = Recorders(
        sc,
        TrajectoryWriter(out / "trajectories.parquet", sc.output.accelerations),
        RegionStats(half, sc.run.duration_s - half, (hi - lo) / 1000.0),
    )
    if job.engine.virtual_detectors:
        rec.loops = LoopDetectors(
            sc.output.detectors_m,
            sc.output.detector_period_s,
            sc.params.L_veh,
            out / "detectors.xml",
        )
    return summary, rec


@dataclass
class Ending:
    """How stepping ended: `reason` is None when the run reached its end."""

    done: int = 0  # steps advanced
    step_wall: float = 0.0
    reason: str | None = None
    fault: StepFault | None = None
    interrupted: bool = False
    error: Exception | None = None  # a bug: re-raised once the outputs are closed


def step(job: Job, rec: Recorders, progress: bool | None = None) -> Ending:
    """Start the backend and advance it to the end, recording; never raises."""
    sc, engine = job.sc, job.engine
    dt, steps = sc.run.step_s, sc.steps
    record_every = round(sc.output.record_every_s / dt)
    period = round(sc.output.detector_period_s / dt)
    chunk = math.gcd(record_every, period)
    end = Ending()
    try:
        engine.start()
        rec.record(engine, 0.0)
        # output.progress: on a terminal; run(progress=...) overrides it either way.
        enabled = progress if progress is not None else (None if sc.output.progress else False)
        bar = progress_bar(steps, "step", enabled, delay=3.0)
        while end.done < steps:
            n = min(chunk, steps - end.done)
            t0 = time.perf_counter()
            try:
                events = engine.advance(n)
            finally:
                end.step_wall += time.perf_counter() - t0
            end.done += n
            bar.update(n)
            rec.add_events(events)
            since = time.perf_counter() - rec.last_checkpoint
            if end.done % period == 0:
                if rec.loops is not None:
                    rec.loops.close_interval(end.done * dt)
                if since >= CHECKPOINT_WALL_S:  # trajectories as far as the loops
                    rec.checkpoint()
            elif since >= LONG_CHECKPOINT_WALL_S:  # a detector period that takes long
                rec.checkpoint()
            if end.done % record_every == 0:
                rec.record(engine, end.done * dt)
            if engine.done():
                # Everyone has left the open road; the rest of the run is empty road.
                bar.update(steps - end.done)
                end.done = steps
        bar.close()
    except RunError as exc:  # also a StepFault: a collision or a non-finite state
        # The crossings found before the failure, up to the step it happened at.
        rec.add_events(getattr(exc, "events", None))
        end.done = getattr(exc, "step", end.done)
        end.reason = str(exc)
        end.fault = exc if isinstance(exc, StepFault) else None
    except InputError as exc:
        end.reason = str(exc)
    except KeyboardInterrupt:
        end.reason = "interrupted (Ctrl-C or SIGTERM)"
        end.interrupted = True
    except OSError as exc:  # a full disk, a directory removed under the run
        end.reason = f"cannot write the outputs: {exc}"
    except Exception as exc:  # noqa: BLE001 - a bug: raised by run() once outputs are closed
        end.reason = f"internal error: {type(exc).__name__}: {exc}"
        end.error = exc
    return end


# ---- 3. finish ----------------------------------------------------------------------------


@contextlib.contextmanager
def deferred_interrupts():
    """Hold back Ctrl-C and SIGTERM while the outputs are closed; re-raise afterwards."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught = []
    handlers = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    for s in handlers:
        signal.signal(s, lambda signum, frame: caught.append(signum))
    try:
        yield
    finally:
        for s, h in handlers.items():
            signal.signal(s, h)
    if caught:
        raise KeyboardInterrupt


def _close_all(job: Job, rec: Recorders, end: Ending) -> list[str]:
    """Close recorders and backend, each even if another failed; return what went wrong."""
    problems = []
    closers = [
        ("trajectories.parquet", rec.traj.close),
        ("the backend", lambda: job.engine.close(end.reason is None)),
    ]
    if rec.loops is not None:
        closers.insert(0, ("detectors.xml", lambda: rec.loops.finish(end.done * job.sc.run.step_s)))
    for what, close in closers:
        try:
            close()
        except (OSError, RunError) as exc:
            problems.append(f"closing {what} failed: {exc}")
    return problems


def _analyse(job: Job, summary: dict, plot: bool) -> None:
    sc, out = job.sc, job.out
    from .analysis.summary import classification

    summary["classification"] = classification(sc, out / "trajectories.parquet")
    if plot:
        from .plots.spacetime import plot_run

        plot_run(
            out / "trajectories.parquet",
            out / "spacetime.png",
            sc.params.v_max_kmh,
            f"{sc.name}: {sc.model.name}, {job.backend} backend, seed {sc.run.seed}",
            sc.output.region_m,
        )


def finish(job: Job, rec: Recorders, end: Ending, summary: dict, wall0: float, plot: bool):
    """Close everything, analyse a run that reached its end, write the summary; return it."""
    problems = _close_all(job, rec, end)
    engine = job.engine
    summary.update(
        steps=end.done,
        wall_s=time.perf_counter() - wall0,
        step_wall_s=end.step_wall,
        collisions=engine.collisions,
        stats=rec.stats.result(),
        versions=versions(),
        **engine.extra_summary(),
    )
    if end.fault is not None:
        f = end.fault
        summary["fault"] = {
            "quantity": f.quantity,
            "step": f.step,
            "time_s": f.step * job.sc.run.step_s,
            "vehicle": f.vehicle,
        }
    reason = end.reason or (problems[0] if problems else None)
    if reason is None:
        try:
            _analyse(job, summary, plot)
        except OSError as exc:
            reason = f"cannot write the outputs: {exc}"
        except Exception as exc:  # noqa: BLE001 - a bug: in the summary, then raised by run()
            reason = f"internal error in the analysis: {type(exc).__name__}: {exc}"
            end.error = exc
    summary["complete"] = reason is None
    summary["status"] = "complete" if reason is None else "incomplete"
    summary.pop("reason", None)
    if reason is not None:
        summary["reason"] = reason
    try:
        write_json(job.out / "summary.json", summary)
    except OSError as exc:
        summary["complete"] = False
        summary["reason"] = f"{reason or 'finished'}; summary.json could not be updated: {exc}"
    return summary


def run(
    sc: Scenario,
    out: Path,
    backend: str = "reference",
    gui: bool = False,
    progress: bool | None = None,
    plot: bool = True,
    allow_long: bool = False,
) -> dict:
    """Run `sc` and write its outputs to `out`; return the summary.

    The library's default backend is "reference", the SUMO-free engine: it is what tests,
    sweeps and analyses call by default, and it gives SUMO's trajectories to rounding. The
    `sumo-iidm` command defaults to "sumo", because the tool is there to run the models in
    SUMO. Raises InputError before touching `out`, RunError for a run that started and
    failed, KeyboardInterrupt after closing the outputs of an interrupted run.
    `allow_long`: run even if the time estimate exceeds a day (memory.require_time).
    """
    wall0 = time.perf_counter()
    job = prepare(sc, Path(out), backend, gui, allow_long)
    with open_directory(job.out):
        try:
            summary, rec = open_outputs(job)
        except OSError as exc:
            raise RunError(f"cannot write the outputs: {exc}") from None
        end = step(job, rec, progress)
        with deferred_interrupts():
            summary = finish(job, rec, end, summary, wall0, plot)
    if end.error is not None:
        raise end.error
    if end.interrupted:
        raise KeyboardInterrupt
    if end.fault is not None:
        raise end.fault
    if not summary["complete"]:
        raise RunError(summary["reason"])
    return summary
