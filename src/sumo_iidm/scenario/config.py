"""Scenario files: TOML data in, a validated, fully resolved `Scenario` out.

A scenario file is data, never code. Every key has a default that depends on the set-up
(`setup = "ring" | "open_road" | "platoon"`), so a file only states what differs. The
resolved scenario (every default filled in) is written next to the results, so a run can
be repeated from its own output directory.
"""

import dataclasses
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from .. import models
from ..errors import InputError

SETUPS = ("ring", "open_road", "platoon")
INITS = ("homogeneous", "megajam")


@dataclass
class Road:
    length_m: float | None = None  # ring 5 km, open road 700 km, platoon 30 km


@dataclass
class Traffic:
    density_veh_km: float | None = None  # ring/open road; the platoon counts vehicles instead
    init: str = "homogeneous"  # ring: homogeneous | megajam
    initial_speed_kmh: float | None = None  # default v_max


@dataclass
class Run:
    duration_s: float = 1200.0
    step_s: float = 0.1  # the paper's Delta t; eqs (3) and (5) are defined per step
    seed: int = 1
    light_cone: bool = True  # open road: leave out vehicles that cannot reach the outputs


@dataclass
class Model:
    name: str = "2d-iidm"
    params: dict = field(default_factory=dict)  # overrides of the model's defaults


@dataclass
class Bottleneck:
    gamma: float = 0.0  # chance per step to rubberneck inside the zone (Section 3.2)
    phi: float = 0.0  # fraction of speed lost when rubbernecking (0.02 = the paper's 2 %)
    start_m: float | None = None  # default 0.9 L
    length_m: float = 300.0


@dataclass
class Platoon:
    vehicles: int = 25
    leader: str = "constant:50"  # constant:V_KMH, or a CSV file with columns t (s), v (m/s)


@dataclass
class Output:
    record_every_s: float = 1.0
    region_m: list | None = None  # [start, end]; default the whole ring, or Fig. 5's window
    detectors_m: list | None = None  # loop positions; default see `_default_detectors`
    detector_period_s: float = 60.0
    accelerations: bool = False  # also record a (m/s^2) and T (s)
    progress: bool = True


@dataclass
class Sumo:
    """Settings of the SUMO backend; SUMO's own models read their vType from here."""

    krauss_sigma: float = 0.5  # Krauss driver imperfection (SUMO's default, set explicitly)
    tau_s: float | None = None  # SUMO models' tau; default T3 + T4/2 of 2D-IIDM (1.65 s)
    check_every: int = 100  # steps between full read-backs of SUMO's state


@dataclass
class Scenario:
    name: str
    setup: str
    description: str = ""
    road: Road = field(default_factory=Road)
    traffic: Traffic = field(default_factory=Traffic)
    run: Run = field(default_factory=Run)
    model: Model = field(default_factory=Model)
    bottleneck: Bottleneck = field(default_factory=Bottleneck)
    platoon: Platoon = field(default_factory=Platoon)
    output: Output = field(default_factory=Output)
    sumo: Sumo = field(default_factory=Sumo)
    base_dir: Path = field(default=Path("."), repr=False)  # where relative paths point

    @property
    def params(self):
        """The model's validated parameter set."""
        return models.parameters(self.model.name, self.model.params)

    @property
    def steps(self) -> int:
        return round(self.run.duration_s / self.run.step_s)


_SECTIONS = {
    "road": Road,
    "traffic": Traffic,
    "run": Run,
    "bottleneck": Bottleneck,
    "platoon": Platoon,
    "output": Output,
    "sumo": Sumo,
}


def bundled_dir() -> Path:
    from ..bundled import path

    return path("scenarios")


def bundled_names() -> list[str]:
    return sorted(p.stem for p in bundled_dir().glob("*.toml"))


def load(ref: str, overrides: list[str] = (), extra: dict | None = None) -> Scenario:
    """Load a scenario by path or bundled name, apply `--set KEY=VALUE`s and resolve it."""
    path = Path(ref)
    if not path.is_file():
        candidate = bundled_dir() / f"{ref}.toml"
        if not candidate.is_file():
            raise InputError(
                f"unknown scenario {ref!r}: not a file, nor one of {', '.join(bundled_names())}"
            )
        path = candidate
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"malformed TOML in {path}: {exc}") from None
    except OSError as exc:
        raise InputError(f"cannot read scenario {path}: {exc.strerror}") from None
    for item in overrides:
        key, value = parse_assignment(item)
        set_dotted(data, key, value)
    for key, value in (extra or {}).items():
        set_dotted(data, key, value)
    return resolve(from_dict(data, name=path.stem, base_dir=path.parent))


def parse_assignment(item: str) -> tuple[str, object]:
    """`KEY=VALUE` with VALUE read as TOML; a bare word is a string."""
    key, sep, text = item.partition("=")
    key = key.strip()
    if not sep or not key:
        raise InputError(f"--set expects KEY=VALUE, got {item!r}")
    text = text.strip()
    try:
        value = tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        value = text  # a bare word such as megajam
    return key, value


def set_dotted(data: dict, key: str, value) -> None:
    parts = key.split(".")
    node = data
    for part in parts[:-1]:
        node = node.setdefault(part, {})
        if not isinstance(node, dict):
            raise InputError(f"cannot set {key}: {part} is not a table")
    node[parts[-1]] = value


def from_dict(data: dict, name: str, base_dir: Path = Path(".")) -> Scenario:
    data = dict(data)
    setup = data.pop("setup", None)
    if setup not in SETUPS:
        raise InputError(f"scenario key setup must be one of {', '.join(SETUPS)} (got {setup!r})")
    description = data.pop("description", "")
    name = data.pop("name", name)
    data.pop("versions", None)  # a resolved scenario records what ran it: informational
    sections = {}
    for key, cls in _SECTIONS.items():
        sections[key] = _build(cls, key, data.pop(key, {}))
    model_table = dict(data.pop("model", {}))
    model = Model(name=model_table.pop("name", "2d-iidm"), params=model_table)
    if data:
        raise InputError(f"unknown scenario key {next(iter(data))!r}")
    return Scenario(
        name=name,
        setup=setup,
        description=description,
        model=model,
        base_dir=base_dir,
        **sections,
    )


def _build(cls, section: str, table):
    if not isinstance(table, dict):
        raise InputError(f"scenario key {section} must be a table")
    known = {f.name: f for f in dataclasses.fields(cls)}
    for key in table:
        if key not in known:
            raise InputError(f"unknown scenario key {section}.{key}")
    obj = cls(**table)
    for f in dataclasses.fields(cls):
        _check_type(f"{section}.{f.name}", getattr(obj, f.name), f.default)
    return obj


def _check_type(key: str, value, default) -> None:
    if value is None:
        return
    expected = type(default) if default is not None else None
    if isinstance(value, bool) != isinstance(default, bool) and default is not None:
        raise InputError(f"scenario key {key} must be {_kind(default)} (got {value!r})")
    if expected in (int, float) and not isinstance(value, int | float):
        raise InputError(f"scenario key {key} must be a number (got {value!r})")
    if expected is str and not isinstance(value, str):
        raise InputError(f"scenario key {key} must be a string (got {value!r})")


def _kind(default) -> str:
    return {bool: "true or false", str: "a string"}.get(type(default), "a number")


def resolve(sc: Scenario) -> Scenario:
    """Fill in set-up dependent defaults and check that the scenario makes sense."""
    p = sc.params  # validates the model parameters (names the bad one)
    defaults = {"ring": 5000.0, "open_road": 700_000.0, "platoon": 30_000.0}
    if sc.road.length_m is None:
        sc.road.length_m = defaults[sc.setup]
    L = _positive("road.length_m", sc.road.length_m)
    _positive("run.duration_s", sc.run.duration_s)
    _positive("run.step_s", sc.run.step_s)
    _positive("output.record_every_s", sc.output.record_every_s)
    _positive("output.detector_period_s", sc.output.detector_period_s)
    if not isinstance(sc.run.seed, int) or sc.run.seed < 0:
        raise InputError(
            f"scenario key run.seed must be a non-negative integer (got {sc.run.seed})"
        )
    for key, value in (
        ("output.record_every_s", sc.output.record_every_s),
        ("output.detector_period_s", sc.output.detector_period_s),
    ):
        ratio = value / sc.run.step_s
        if abs(ratio - round(ratio)) > 1e-9:
            raise InputError(f"scenario key {key} must be a multiple of run.step_s")
    if sc.traffic.init not in INITS:
        raise InputError(f"scenario key traffic.init must be one of {', '.join(INITS)}")
    jam = 1000.0 / (p.L_veh + p.d0)
    if sc.setup in ("ring", "open_road"):
        if sc.traffic.density_veh_km is None:
            raise InputError("scenario key traffic.density_veh_km is required for this set-up")
        rho = _positive("traffic.density_veh_km", sc.traffic.density_veh_km)
        if rho > jam:
            raise InputError(
                f"traffic.density_veh_km {rho} is above the jam density 1000/(L_veh + d0) "
                f"= {jam:.1f} veh/km"
            )
        if round(rho * L / 1000.0) < 1:
            raise InputError("traffic.density_veh_km and road.length_m give no vehicle")
    if sc.traffic.initial_speed_kmh is None:
        sc.traffic.initial_speed_kmh = p.v_max_kmh
    if sc.traffic.initial_speed_kmh < 0:
        raise InputError("scenario key traffic.initial_speed_kmh must be >= 0")
    bn = sc.bottleneck
    if bn.start_m is None:
        bn.start_m = 0.9 * L
    if not 0.0 <= bn.gamma <= 1.0:
        raise InputError(f"scenario key bottleneck.gamma must lie in [0, 1] (got {bn.gamma})")
    if not 0.0 <= bn.phi < 1.0:
        raise InputError(f"scenario key bottleneck.phi must lie in [0, 1) (got {bn.phi})")
    if sc.setup == "platoon":
        if not isinstance(sc.platoon.vehicles, int) or sc.platoon.vehicles < 1:
            raise InputError("scenario key platoon.vehicles must be a positive integer")
        if sc.platoon.vehicles * (p.L_veh + p.d0) > L:
            raise InputError("the platoon's megajam does not fit on road.length_m")
        leader = sc.platoon.leader
        if leader.startswith("constant:"):
            try:
                speed = float(leader.removeprefix("constant:"))
            except ValueError:
                speed = -1.0
            if not speed > 0:
                raise InputError(f"platoon.leader {leader!r}: expected constant:V_KMH with V > 0")
        else:
            path = (sc.base_dir / leader).resolve()
            if not path.is_file():
                raise InputError(f"platoon.leader: no such speed-profile file {leader!r}")
            sc.platoon.leader = str(path)
    if sc.output.region_m is None:
        if sc.setup == "open_road":
            sc.output.region_m = [0.9 * L - 4000.0, 0.9 * L + 2000.0]  # Fig. 5's window
        else:
            sc.output.region_m = [0.0, L]
    sc.output.region_m = _interval("output.region_m", sc.output.region_m)
    if sc.output.detectors_m is None:
        sc.output.detectors_m = _default_detectors(sc)
    if not all(isinstance(d, int | float) and 0.0 <= d <= L for d in sc.output.detectors_m):
        raise InputError("scenario key output.detectors_m must list positions on the road")
    sc.output.detectors_m = sorted(float(d) for d in sc.output.detectors_m)
    if not 0.0 <= sc.sumo.krauss_sigma <= 1.0:
        raise InputError("scenario key sumo.krauss_sigma must lie in [0, 1]")
    if sc.sumo.tau_s is not None:
        _positive("sumo.tau_s", sc.sumo.tau_s)
    if not isinstance(sc.sumo.check_every, int) or sc.sumo.check_every < 1:
        raise InputError("scenario key sumo.check_every must be a positive integer")
    return sc


def _default_detectors(sc: Scenario) -> list[float]:
    L = sc.road.length_m
    if sc.setup == "ring":
        return [1000.0 * k for k in range(int(L // 1000.0))] or [0.0]
    if sc.setup == "open_road":
        lo, hi = sc.output.region_m
        first = math.ceil(lo / 500.0) * 500.0
        return [first + 500.0 * k for k in range(int((hi - first) // 500.0) + 1)]
    return [500.0 * k for k in range(1, int(L // 500.0))]


def _positive(key: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0:
        raise InputError(f"scenario key {key} must be a positive number (got {value!r})")
    if not math.isfinite(value):
        raise InputError(f"scenario key {key} must be finite")
    return float(value)


def _interval(key: str, value) -> list[float]:
    ok = (
        isinstance(value, list)
        and len(value) == 2
        and all(isinstance(v, int | float) for v in value)
        and value[0] < value[1]
    )
    if not ok:
        raise InputError(f"scenario key {key} must be [start, end] with start < end")
    return [float(value[0]), float(value[1])]


def to_dict(sc: Scenario) -> dict:
    """The resolved scenario as plain data (the inverse of `from_dict`)."""
    out = {"name": sc.name, "setup": sc.setup, "description": sc.description}
    for key in _SECTIONS:
        out[key] = {k: v for k, v in dataclasses.asdict(getattr(sc, key)).items() if v is not None}
    out["model"] = {"name": sc.model.name, **dataclasses.asdict(sc.params)}
    return out
