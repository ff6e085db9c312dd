"""Drive SUMO with the shared stepper: SUMO owns road, vehicles and detectors; Python the model.

Each `step()` advances the `Fleet` by one step with the same compiled stepper the reference
engine uses (model kernel, time-gap process, rubbernecking, prescribed platoon leader), then
hands the new speeds to SUMO with `vehicle.setSpeed` under speed mode 32 and calls
`simulationStep()`. With `--step-method.ballistic` SUMO moves a vehicle by
(v + v')/2 * dt, which is the stepper's own update, so SUMO's state equals the fleet's to
rounding and need not be read back every step: every `check_every` steps all active vehicles
are read and any disagreement beyond 1e-6 m / 1e-9 m/s raises `RunError`.

Only speeds that changed are sent: under mode 32 a commanded speed persists, so standing
vehicles in a jam cost nothing.

End of the open road. SUMO arrives a vehicle once lane position > arrivalPos - 0.1 m
(MSVehicle::hasArrived, POSITION_EPS), with arrivalPos capped at the lane length. The stepper
drops the front vehicle once x > road_end. The network's last lane therefore runs
`nets.RUNOFF` (10 m) beyond the road end and the controller calls `vehicle.remove` for each
vehicle in the step the stepper drops it, before `simulationStep()`: SUMO never moves a
vehicle past the road end and never arrives one itself, so both agree by construction.
SUMO's own models get arrivalPos = road end + 0.1 m on the last edge, which makes SUMO's rule
read "x > road end" as well.

SUMO's own models (`sumo-krauss`, `sumo-idm`, `sumo-eidm`, `sumo-bkerner`): same files and
insertion, no control; the fleet only supplies the initial state and all state is read from
SUMO.

Run-loop use:

    ctl = Controller(fleet, road, out_dir, model, params, duration=..., det_pos=...)
    with ctl:                      # start(): write files, insert, launch SUMO at t = 0, verify
        for k in range(n_steps):
            ctl.step()
            x, v = ctl.read(indices)   # recorders read SUMO, not the fleet
    # close() ran, also on error or Ctrl-C: SUMO's detector XML is complete
"""

import contextlib
import hashlib
import math
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError, RunError, StepFault
from ..models import SUMO_MODELS
from . import files as sumo_files
from . import nets, tools
from .tools import sumo_binary

TOL_X = 1e-6  # m
TOL_V = 1e-9  # m/s
SPEED_MODE_CONTROLLED = 32  # every SUMO check off: the commanded speed is applied exactly


@dataclass(frozen=True)
class SumoOptions:
    seed: int = 0
    check_every: int = 100  # steps between full read-backs (controlled models)
    gui: bool = False
    det_period: float = 60.0  # s
    krauss_sigma: float = 0.5  # SUMO's default Krauss driver imperfection
    tau: float | None = None  # SUMO models' tau; default files.representative_tau
    extra_vtypes: tuple[str, ...] = ()  # further SUMO-model vTypes to load (benchmark)
    extra_args: tuple[str, ...] = ()


def _api(gui: bool):
    """libsumo (fast, in-process) headless; traci with sumo-gui, which libsumo can not open."""
    if gui:
        import traci

        return traci
    import libsumo

    return libsumo


def _errors(api) -> tuple:
    return (api.TraCIException, api.FatalTraCIError)


def sumo_seed(seed: int) -> int:
    """SUMO's --seed is a C int. Seeds below 2^31 pass unchanged; a larger package seed
    (they go up to 2^64 - 1) is hashed deterministically into [0, 2^31)."""
    if seed < 2**31:
        return seed
    digest = hashlib.blake2b(seed.to_bytes(8, "little"), digest_size=8).digest()
    return int.from_bytes(digest, "little") % 2**31


def preflight(files: sumo_files.RunFiles, source: Path | None = None) -> None:
    """Load network and additional files in a separate `sumo` first: libsumo segfaults on a
    corrupt network, which would take the whole run down without a word. `source`: the
    network `files.net` was copied from, which the message names."""
    args = [
        sumo_binary(False),
        "--net-file",
        str(files.net),
        "--additional-files",
        f"{files.types},{files.detectors}",
        "--end",
        "0",
        "--no-step-log",
        "true",
    ]
    tools.run(args, f"SUMO rejects the network or its detectors ({source or files.net})")


def insert_vehicles(files: sumo_files.RunFiles, dt: float, seed: int) -> None:
    """Let a separate `sumo` insert every vehicle and save the state `run.sumocfg` loads at
    t = 0 (see `files`: this is what keeps SUMO's clock on the fleet's)."""
    files.state.unlink(missing_ok=True)
    args = [sumo_binary(False), *sumo_files.insertion_args(files, dt, seed)]
    tools.run(args, "SUMO could not insert the vehicles", user_input=False, timeout=3600.0)
    if not files.state.is_file():
        raise RunError("SUMO could not insert the vehicles: no state written")


class Controller:
    def __init__(
        self,
        fleet,
        road: nets.Road,
        out_dir: Path,
        model: str,
        params,
        duration: float,
        det_pos=(),
        options: SumoOptions = SumoOptions(),
    ):
        self.fleet = fleet
        self.road = road
        self.out_dir = Path(out_dir)
        self.model = model
        self.params = params
        self.duration = float(duration)
        self.det_pos = np.asarray(det_pos, dtype=np.float64)
        self.opt = options
        self.native = model in SUMO_MODELS
        self._prescribed = fleet.leader_speed.shape[0] > 0  # a platoon leader's profile
        self.dt = fleet.dt
        self.api = None
        self.files = None
        self._checked = False  # preflight() passed
        self.collisions = 0  # steps at which SUMO saw a collision (the run stops at the first)
        self.steps = 0
        self.checks = 0  # full read-backs that found SUMO equal to the fleet
        self.ids = [str(int(i)) for i in fleet.ids]
        self.index = {vid: k for k, vid in enumerate(self.ids)}
        self.x0 = np.array(fleet.x, dtype=np.float64)  # departure positions, unwrapped
        self.present = np.ones(len(self.ids), dtype=bool)  # still in SUMO
        self._head = fleet.head
        # The last speed commanded per vehicle. NaN at first: until a vehicle has been sent a
        # speed SUMO drives it with its own model, so the first step sends every speed, even
        # one that did not change (a free vehicle already at v_max).
        self._sent = np.full(len(self.ids), np.nan)
        if road.is_ring != (fleet.ring_length > 0) or (
            road.is_ring and abs(road.ring_length - fleet.ring_length) > 1e-9
        ):
            raise InputError("the SUMO network does not match the scenario's road")
        if not road.is_ring and not self.native and fleet.road_end > road.road_end:
            raise InputError(
                f"road end {fleet.road_end} m lies beyond the SUMO network's {road.road_end} m"
            )

    # ---- life cycle ------------------------------------------------------------------------

    def __enter__(self):
        self.start()
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def vtypes(self) -> list[sumo_files.VType]:
        o = self.opt
        names = [] if not self.native else [self.model]
        names += [m for m in o.extra_vtypes if m not in names]
        out = [sumo_files.controlled_vtype(self.params)]
        out += [sumo_files.sumo_vtype(m, self.params, o.krauss_sigma, o.tau) for m in names]
        return out

    def _write_files(self, out_dir: Path) -> sumo_files.RunFiles:
        f = self.fleet
        arrival = None
        if self.native and not self.road.is_ring:
            last = len(self.road.edges) - 1
            arrival = f.road_end - float(self.road.offsets[last]) + nets.POSITION_EPS
            if not math.isfinite(arrival):
                arrival = None
        active = slice(f.head, f.tail)
        return sumo_files.write_run_files(
            out_dir,
            self.road,
            self.vtypes(),
            self.model if self.native else sumo_files.CONTROLLED,
            f.ids[active],
            f.x[active],
            f.v[active],
            self.det_pos,
            self.dt,
            sumo_seed(self.opt.seed),
            self.duration,
            arrival,
            self.opt.det_period,
            from_state=True,
        )

    def preflight(self) -> None:
        """Check the network and the run's files with a separate `sumo`, in a temporary
        directory: a bad network is refused before the run directory is touched."""
        if not Path(self.road.net).is_file():
            raise InputError(f"SUMO network {self.road.net} is missing")
        if ":" in str(self.out_dir.resolve()):
            # SUMO reads an output path with a colon as host:port (a socket), and fails.
            raise InputError(
                f"SUMO cannot write into a directory whose path has a ':' ({self.out_dir})"
            )
        with tempfile.TemporaryDirectory(prefix="sumo-iidm-preflight-") as tmp:
            preflight(self._write_files(Path(tmp)), source=Path(self.road.net))
        self._checked = True

    def start(self) -> None:
        """Write the run files, start SUMO from run.sumocfg, insert and verify every vehicle."""
        if not self._checked:
            self.preflight()
        f = self.fleet
        active = slice(f.head, f.tail)
        self.present[:] = False
        self.present[active] = True
        self.files = self._write_files(self.out_dir)
        self.api = _api(self.opt.gui)
        # SUMO's warnings and errors are kept in a log beside the results; on the terminal
        # a repeated warning (e.g. a native model's emergency braking) is shown only 5 times.
        log = self.out_dir / "sumo.log"
        args = [
            sumo_binary(self.opt.gui),
            "-c",
            str(self.files.config),
            "--error-log",
            str(log),
            "--aggregate-warnings",
            "5",
            *self.opt.extra_args,
        ]
        if self.opt.gui:
            # Start at once, and close the window when the run ends: the run's outputs are
            # finalised only once SUMO has exited (traci.close waits for it).
            args += ["--start", "true", "--quit-on-end", "true"]
        insert_vehicles(self.files, self.dt, sumo_seed(self.opt.seed))
        try:
            self.api.start(args)
        except _errors(self.api) as err:
            self.api = None
            raise RunError(f"SUMO failed to start ({' '.join(args)}): {err}") from None
        self._bind()
        if self.api.simulation.getTime() != 0.0:
            raise RunError(f"SUMO starts at {self.api.simulation.getTime()} s, not at 0")
        self._verify_insertion()
        mode = self.api.vehicle.setSpeedMode
        if not self.native:
            for vid in self.ids[active]:
                mode(vid, SPEED_MODE_CONTROLLED)
        elif self._prescribed:
            # The platoon leader drives its profile under SUMO's models too (Section 3.3).
            mode(self.ids[0], SPEED_MODE_CONTROLLED)

    def close(self) -> None:
        """End SUMO; this flushes and closes its detector XML. Safe to call twice."""
        api, self.api = self.api, None
        if api is not None:
            # SUMO may already have died; there is nothing more to flush then.
            with contextlib.suppress(*_errors(api)):
                api.close()

    # ---- stepping --------------------------------------------------------------------------

    def _bind(self) -> None:
        api = self.api
        self._errors = _errors(api)
        try:
            import libsumo._libsumo as raw  # skips one Python frame per call

            fast = api.__name__ == "libsumo"
        except ImportError:
            fast = False
        self._set_speed = raw.vehicle_setSpeed if fast else api.vehicle.setSpeed
        self._batch = None
        if fast:
            from . import compiled

            self._batch = compiled.load()
        self._get_speed = raw.vehicle_getSpeed if fast else api.vehicle.getSpeed
        self._get_distance = raw.vehicle_getDistance if fast else api.vehicle.getDistance
        self._remove = api.vehicle.remove
        self._simulation_step = api.simulationStep
        self._collisions = api.simulation.getCollisions
        self._teleports = api.simulation.getStartingTeleportNumber
        self._arrived = api.simulation.getArrivedIDList
        self._count = api.vehicle.getIDCount

    def _api_call(self, fn, *args):
        try:
            return fn(*args)
        except self._errors as err:
            raise RunError(f"SUMO failed at t = {self.time:.1f} s: {err}") from None

    @property
    def time(self) -> float:
        """Simulated time of the current state (the fleet's clock)."""
        return self.steps * self.dt

    def step(self):
        """Advance one step; return the fleet's detector crossings (None for SUMO's models)."""
        events = None
        if self.native:
            if self._prescribed and self.present[0]:
                self._api_call(
                    self._set_speed, self.ids[0], float(self.fleet.leader_speed[self.steps + 1])
                )
            self._api_call(self._simulation_step)
            self.steps += 1
            for vid in self._arrived():
                self.present[self.index[vid]] = False
        else:
            events = self._controlled_step()
        self._check_events()
        if not self.native and self.opt.check_every > 0 and self.steps % self.opt.check_every == 0:
            self.check()
        return events

    def _controlled_step(self):
        f = self.fleet
        events = f.advance(1)
        head, tail = f.head, f.tail
        ids = self.ids
        if head > self._head:
            # The stepper dropped these at the road end; SUMO must not move them again.
            for i in range(self._head, head):
                self._api_call(self._remove, ids[i])
                self.present[i] = False
            self._head = head
        v = f.v[head:tail]
        try:
            if self._batch is not None:  # the fleet's setSpeed in one call (compiled.py)
                self._batch.set_speeds(ids[head:tail], v, self._sent[head:tail])
            else:
                changed = np.flatnonzero(v != self._sent[head:tail])
                if changed.size == tail - head:
                    targets, speeds = ids[head:tail], v.tolist()
                else:
                    targets = [ids[i] for i in (changed + head).tolist()]
                    speeds = v[changed].tolist()
                for _ in map(self._set_speed, targets, speeds):
                    pass
        except self._errors as err:
            raise RunError(f"SUMO failed at t = {self.time:.1f} s setting speeds: {err}") from None
        self._sent[head:tail] = v
        self._api_call(self._simulation_step)
        self.steps += 1
        return events

    def _check_events(self) -> None:
        collisions = self._collisions()
        if collisions:
            self.collisions += 1
            c = collisions[0]
            raise StepFault(
                f"collision in SUMO: vehicle {c.collider} ran into vehicle {c.victim} at step "
                f"{self.steps} (t = {self.time:.1f} s)",
                quantity="collision",
                step=self.steps,
                vehicle=int(c.collider) if c.collider.isdigit() else c.collider,
            )
        if self._teleports():
            raise RunError(f"SUMO teleported a vehicle at t = {self.time:.1f} s")

    # ---- reading ---------------------------------------------------------------------------

    def read(self, indices) -> tuple[np.ndarray, np.ndarray]:
        """SUMO's positions (unwrapped, front bumper) and speeds of fleet vehicles `indices`;
        NaN for vehicles no longer in SUMO."""
        indices = np.asarray(indices, dtype=np.int64)
        x = np.full(indices.shape[0], np.nan)
        v = np.full(indices.shape[0], np.nan)
        ids = self.ids
        get_x, get_v = self._get_distance, self._get_speed
        try:
            for k, i in enumerate(indices.tolist()):
                if self.present[i]:
                    vid = ids[i]
                    x[k] = get_x(vid)
                    v[k] = get_v(vid)
        except self._errors as err:
            raise RunError(f"reading SUMO's state failed at t = {self.time:.1f} s: {err}") from None
        x += self.x0[indices]
        return x, v

    def check(self) -> None:
        """Raise RunError unless SUMO holds exactly the fleet's vehicles, states within
        tolerance, on the fleet's clock."""
        f = self.fleet
        sumo_time = self._api_call(self.api.simulation.getTime)
        if abs(sumo_time - self.time) > 1e-6 * self.dt:
            raise RunError(f"SUMO's clock reads {sumo_time} s, the controller's {self.time:.1f} s")
        n = f.tail - f.head
        if self._count() != n:
            raise RunError(
                f"SUMO holds {self._count()} vehicles at t = {self.time:.1f} s, the controller {n}"
            )
        idx = np.arange(f.head, f.tail)
        x, v = self.read(idx)
        dx = np.abs(x - f.x[idx])
        dv = np.abs(v - f.v[idx])
        if not (np.all(dx <= TOL_X) and np.all(dv <= TOL_V)):
            worst = int(np.argmax(np.nan_to_num(dx, nan=np.inf)))
            raise RunError(
                f"SUMO and the controller disagree at t = {self.time:.1f} s: max |dx| = "
                f"{np.nanmax(dx):.3g} m, max |dv| = {np.nanmax(dv):.3g} m/s "
                f"(vehicle {self.ids[idx[worst]]})"
            )
        self.checks += 1

    def _verify_insertion(self) -> None:
        """Every vehicle must be in SUMO at its exact departure state."""
        idx = np.flatnonzero(self.present)
        inside = set(self.api.vehicle.getIDList())
        missing = [self.ids[i] for i in idx if self.ids[i] not in inside]
        if missing:
            raise RunError(
                f"SUMO refused to insert {len(missing)} vehicle(s), e.g. {', '.join(missing[:5])}"
            )
        x, v = self.read(idx)
        bad = np.flatnonzero(
            (np.abs(x - self.fleet.x[idx]) > TOL_X) | (np.abs(v - self.fleet.v[idx]) > TOL_V)
        )
        if bad.size:
            i = idx[bad[0]]
            raise RunError(
                f"SUMO inserted vehicle {self.ids[i]} at {x[bad[0]]} m, {v[bad[0]]} m/s instead "
                f"of {self.fleet.x[i]} m, {self.fleet.v[i]} m/s"
            )
