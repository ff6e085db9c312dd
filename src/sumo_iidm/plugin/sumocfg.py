"""A user's .sumocfg, read and checked before SUMO starts, and resolved into DIR/run.sumocfg.

What is decided here (the README explains why):
- step length: the models are defined at 0.1 s. A config that names another step is
  refused, unless the user asks for 0.1 s anyway (`--override-step`: then the other
  vehicles' models step at 0.1 s too, with a warning); one that names none (SUMO's default
  is 1 s) gets 0.1 s and a warning;
- update: the ballistic update is set, with a warning if the config asked for Euler or named
  none (SUMO's default is Euler);
- collisions inside junctions are checked (`collision.check-junctions`) unless the config
  says otherwise;
- `default.action-step-length` is left to the other vehicles; the plugin sets the controlled
  vTypes' action step to the step length at run time, with a warning;
- `--flow ID=VEH_H` rewrites that flow's rate in a copy of its route file under DIR/inputs;
- outputs stay where the config asks, unless redirected (`--redirect-outputs`, and always
  for the bundled examples): then every output option and every detector's `file` goes to
  DIR/outputs/ under its own name, via copies of the additional files;
- the resolved options are written by SUMO itself (`--save-configuration`) to
  DIR/run.sumocfg, which `sumo -c DIR/run.sumocfg` replays (without the plugin's control).

Scenario files are data: they are parsed as XML, never run.
"""

import gzip
import xml.etree.ElementTree as ET
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

from .. import io
from ..errors import InputError
from ..sumo import tools
from ..sumo.tools import sumo_binary
from ..units import sumo_time_s
from . import examples
from .assign import PREFIX, Assignment, assign, per_vtype
from .controller import DT

# SUMO's default vTypes, which a --vtype mapping may name without a file declaring them.
DEFAULT_VTYPES = ("DEFAULT_VEHTYPE", "DEFAULT_BIKETYPE", "DEFAULT_TAXITYPE",
                  "DEFAULT_RAILTYPE")  # fmt: skip
# Additional-file elements whose `file` attribute is an output.
_OUTPUT_ELEMENTS = ("inductionLoop", "e1Detector", "instantInductionLoop", "laneAreaDetector",
                    "e2Detector", "entryExitDetector", "e3Detector", "edgeData", "laneData",
                    "routeProbe", "vTypeProbe", "edgeRelation", "tazRelation")  # fmt: skip
_FLOW_RATES = ("vehsPerHour", "perHour", "period", "probability")


@dataclass(frozen=True)
class Request:
    """What the command line asks for."""

    config: str  # a .sumocfg path or a bundled example's name
    out: Path
    mapping: dict = field(default_factory=dict)  # vType or distribution -> assign.Choice
    settings: dict = field(default_factory=dict)  # vType or distribution -> {name: value}
    seed: int | None = None
    end: float | None = None
    flows: dict = field(default_factory=dict)  # flow id -> veh/h
    redirect: bool = False
    # False: a scenario with no mapped vType runs as plain SUMO (SUMO's own models, for
    # comparison on the same files and options); True refuses it as a likely mistake
    require_model: bool = True
    # True runs a config that names another step length at 0.1 s (a warning says so)
    override_step: bool = False
    # True counts collisions at contact (collision.mingap-factor 0) unless the config sets
    # the factor: for controlled vehicles with minGap = d0 (vtype_settings.MIN_GAP)
    contact_collisions: bool = False


@dataclass(frozen=True)
class Resolved:
    config: Path  # DIR/run.sumocfg
    source: Path  # the user's .sumocfg
    assignments: dict  # vType -> Assignment
    shares: dict  # vType -> the share of its vehicles the model drives (1 where not given)
    distributions: dict  # vTypeDistribution -> its member vTypes
    end: float  # s; inf: until every vehicle has left
    statistics: Path
    warnings: list


def plain_name(path: Path) -> str:
    """The name of a plain copy of `path` (a gzipped file's copy is written unzipped)."""
    return path.name.removesuffix(".gz")


def open_xml(path: Path):
    """An XML file for reading, gzipped or plain: SUMO reads both whatever the name."""
    with open(path, "rb") as f:
        gzipped = f.read(2) == b"\x1f\x8b"
    return gzip.open(path, "rb") if gzipped else open(path, "rb")


@contextmanager
def _reading(path: Path, what: str):
    """`open_xml(path)`, a missing or malformed file raised as bad input that names it."""
    try:
        with open_xml(path) as f:
            yield f
    except FileNotFoundError:
        raise InputError(f"{what} {path} does not exist") from None
    except (OSError, EOFError, ET.ParseError) as err:
        raise InputError(f"{what} {path} is not valid XML: {err}") from None


def parse_xml(path: Path, what: str) -> ET.Element:
    """The root of an XML file (gzipped or plain); a missing or malformed one is bad input."""
    with _reading(path, what) as f:
        return ET.parse(f).getroot()


def _root_tag(path: Path, what: str) -> str:
    """The root element's tag of a well-formed XML file, read without keeping its tree (a
    city's network is large): a malformed one is bad input here, which SUMO would reject
    later with no message of its own."""
    tag = None
    with _reading(path, what) as f:
        for event, elem in ET.iterparse(f, events=("start", "end")):
            if tag is None:
                tag = elem.tag
            if event == "end":
                elem.clear()
    return tag


def _time(opts: dict, name: str, default: str, source) -> float:
    try:
        return sumo_time_s(opts.get(name, default))
    except ValueError:
        raise InputError(f"{name} {opts[name]!r} in {source} is not a time") from None


def options(root: ET.Element) -> dict[str, str]:
    """The options a .sumocfg sets, by name (sections do not matter to SUMO)."""
    return {e.tag: e.get("value") for e in root.iter() if e.get("value") is not None}


def _files(value: str | None, base: Path) -> list[Path]:
    if not value:
        return []
    return [(base / p.strip()).resolve() for p in value.replace(";", ",").split(",") if p.strip()]


def declared_vtypes(paths: list[Path]) -> dict[str, dict[str, str]]:
    """Every vType of the route and additional files, with its `sumo-iidm.*` params."""
    out: dict[str, dict[str, str]] = {}
    for path in paths:
        root = parse_xml(path, "SUMO input file")
        for vt in root.iter("vType"):
            vid = vt.get("id")
            if vid is None:
                continue
            out[vid] = {
                p.get("key"): p.get("value", "")
                for p in vt.iter("param")
                if (p.get("key") or "").startswith(PREFIX)
            }
    return out


def declared_distributions(paths: list[Path]) -> dict[str, list[str]]:
    """Every vTypeDistribution of the files, with its member vTypes (nested ones and those its
    `vTypes` attribute names)."""
    out: dict[str, list[str]] = {}
    for path in paths:
        root = parse_xml(path, "SUMO input file")
        for dist in root.iter("vTypeDistribution"):
            did = dist.get("id")
            if did is None:
                continue
            members = [vt.get("id") for vt in dist.iter("vType") if vt.get("id")]
            members += (dist.get("vTypes") or "").split()
            out[did] = members
    return out


def loaded_distributions(api) -> dict[str, list[str]]:
    """The vTypeDistributions of a running SUMO's route and additional files (SUMO reports
    those options with absolute paths); files that cannot be read give none."""
    paths = []
    for option in ("additional-files", "route-files"):
        value = str(api.simulation.getOption(option) or "")
        paths += [Path(p.strip()) for p in value.replace(";", ",").split(",") if p.strip()]
    try:
        return declared_distributions([p for p in paths if p.is_file()])
    except InputError:
        return {}


def _is_true(text: str | None) -> bool:
    return (text or "").strip().lower() in ("true", "1", "yes", "on", "x")


def _override_flows(route_files: list[Path], flows: dict, inputs: Path) -> list[Path]:
    """Copies of the route files that define the flows, with their rates set (veh/h)."""
    todo = dict(flows)
    out = []
    for path in route_files:
        root = parse_xml(path, "route file")
        hit = False
        for flow in root.iter("flow"):
            rate = todo.pop(flow.get("id"), None)
            if rate is None:
                continue
            for attr in _FLOW_RATES:
                flow.attrib.pop(attr, None)
            flow.set("vehsPerHour", repr(float(rate)))
            hit = True
        out.append(io.write_xml(root, inputs / plain_name(path)) if hit else path)
    if todo:
        raise InputError(f"--flow: no flow {', '.join(sorted(todo))} in the route files")
    return out


def _redirect_additionals(paths: list[Path], outputs: Path, inputs: Path) -> list[Path]:
    """Copies of the additional files whose outputs (detector `file`s) now go to outputs/."""
    out = []
    for path in paths:
        root = parse_xml(path, "additional file")
        hit = False
        for tag in _OUTPUT_ELEMENTS:
            for e in root.iter(tag):
                if e.get("file"):
                    e.set("file", str(outputs / Path(e.get("file")).name))
                    hit = True
        out.append(io.write_xml(root, inputs / plain_name(path)) if hit else path)
    return out


def _output_options(opts: dict[str, str]) -> list[str]:
    """The config's output-file options (those SUMO's `--save-configuration` lists as output)."""
    names = [k for k in opts if k.endswith("-output") or k in ("summary", "tripinfo", "fcd")]
    return [k for k in names if opts[k] and not _is_true(opts[k]) and opts[k] != "false"]


def resolve(req: Request) -> Resolved:
    """Check the user's config and write DIR/run.sumocfg; bad input raises InputError."""
    warnings: list[str] = []
    bundled = examples.scenario_path(req.config)
    source = Path(bundled if bundled is not None else req.config).resolve()
    if source.suffix != ".sumocfg" and bundled is None and not source.is_file():
        raise InputError(
            f"{req.config} is neither a .sumocfg file nor a bundled example "
            f"({', '.join(examples.SCENARIOS)})"
        )
    root = parse_xml(source, "SUMO configuration")
    opts = options(root)
    base = source.parent
    redirect = req.redirect or bundled is not None
    args: list[str] = []
    if bundled is not None:
        net = examples.net_path(examples.SCENARIOS[req.config])
        args += ["--net-file", str(net)]
    else:
        nets_ = _files(opts.get("net-file"), base)
        if not nets_:
            raise InputError(f"SUMO configuration {source} names no net-file")
        net = nets_[0]
    tag = _root_tag(net, "SUMO network")
    if tag != "net":
        raise InputError(f"SUMO network {net} is not a SUMO network (root <{tag}>)")
    routes = _files(opts.get("route-files"), base)
    adds = _files(opts.get("additional-files"), base)
    for p in [*routes, *adds]:
        if not p.is_file():
            raise InputError(f"SUMO input file {p} does not exist")

    # Step length and update rule.
    step = opts.get("step-length")
    if step is None:
        warnings.append(f"the config names no step-length (SUMO's default is 1 s): set {DT} s")
        args += ["--step-length", repr(DT)]
    else:
        try:
            dt = float(step)
        except ValueError:
            raise InputError(f"step-length {step!r} in {source} is not a number") from None
        if abs(dt - DT) > 1e-9 and not req.override_step:
            raise InputError(
                f"{source} runs SUMO with step-length {dt:g} s; 2D-IIDM is defined at {DT} s "
                '(set <step-length value="0.1"/>, or pass --override-step)'
            )
        if abs(dt - DT) > 1e-9:
            # SUMO's command line overrides the config's value, for every vehicle.
            warnings.append(
                f"the config names step-length {dt:g} s: run at {DT} s (--override-step); "
                "the other vehicles' models step at 0.1 s too"
            )
            args += ["--step-length", repr(DT)]
    if not _is_true(opts.get("step-method.ballistic")):
        warnings.append("the config uses the Euler update: the ballistic update is set")
    args += ["--step-method.ballistic", "true"]
    asl = opts.get("default.action-step-length")
    if asl is not None and abs(float(asl) - DT) > 1e-9:
        warnings.append(
            f"default.action-step-length {asl} s applies to the uncontrolled vehicles only"
        )

    # Which vTypes a model drives: a distribution's name stands for its members.
    declared = declared_vtypes([*routes, *adds])
    dists = declared_distributions([*routes, *adds])
    known = set(declared) | set(dists) | set(DEFAULT_VTYPES)
    for vtype in req.mapping:
        if vtype not in known:
            raise InputError(
                f"--vtype {vtype}: no vType or vTypeDistribution {vtype!r} in the config's files"
            )
    for vtype in req.settings:
        if vtype not in known:
            raise InputError(
                f"--set {vtype}.*: no vType or vTypeDistribution {vtype!r} in the config's files"
            )
    mapping = per_vtype(req.mapping, dists)
    settings = per_vtype(req.settings, dists)
    assignments: dict[str, Assignment] = {}
    for vtype in sorted(set(declared) | set(mapping)):
        model = {vtype: mapping[vtype].model} if vtype in mapping else None
        a = assign(vtype, declared.get(vtype, {}), model, settings.get(vtype))
        if a is not None:
            assignments[vtype] = a
    for name in req.settings:
        if not any(v in assignments for v in dists.get(name, [name])):
            raise InputError(f"--set {name}.*: vType {name!r} is not driven by a model")
    if not assignments and req.require_model:
        raise InputError(
            f'no vehicle type in {source} maps to a model: add <param key="sumo-iidm.model" '
            'value="2d-iidm"/> to a vType, or pass --vtype TYPE=2d-iidm'
        )

    out = Path(req.out).resolve()
    inputs, outputs = out / "inputs", out / "outputs"
    if req.flows:
        routes = _override_flows(routes, req.flows, inputs)
        args += ["--route-files", ",".join(map(str, routes))]
    if redirect:
        outputs.mkdir(parents=True, exist_ok=True)
        adds = _redirect_additionals(adds, outputs, inputs)
        if adds:
            args += ["--additional-files", ",".join(map(str, adds))]
        for name in _output_options(opts):
            args += [f"--{name}", str(outputs / Path(opts[name]).name)]
    statistics = _files(opts.get("statistic-output"), base)
    if redirect and statistics:
        statistics = [outputs / statistics[0].name]
    if not statistics:
        statistics = [out / "statistics.xml"]
        args += ["--statistic-output", str(statistics[0])]
    if "collision.check-junctions" not in opts:
        # Right of way is SUMO's (controller.py): collisions inside junctions must be seen.
        args += ["--collision.check-junctions", "true"]
    if req.contact_collisions and "collision.mingap-factor" not in opts:
        args += ["--collision.mingap-factor", "0"]
    if req.seed is not None:
        args += ["--seed", str(int(req.seed))]
    if req.end is not None:
        args += ["--end", repr(float(req.end))]
    args += ["--error-log", str(out / "sumo.log")]
    end = float(req.end) if req.end is not None else _time(opts, "end", "-1", source)
    begin = _time(opts, "begin", "0", source)
    config = out / "run.sumocfg"
    _sumo([sumo_binary(False), "-c", str(source), *args, "--save-configuration", str(config)])
    # Load network and additional files once in a separate process: libsumo takes the whole
    # interpreter down on a corrupt network.
    _sumo([sumo_binary(False), "-c", str(config), *_one_step(begin, end),
           "--no-step-log", "true"])  # fmt: skip
    shares = {v: mapping[v].share if v in mapping else 1.0 for v in assignments}
    return Resolved(
        config, source, assignments, shares, dists, end if end >= 0 else float("inf"),
        statistics[0], warnings,
    )  # fmt: skip


# s: where the load check steps when the run has no end (after every departure, output begin)
FAR_S = 1.0e7


def _one_step(begin: float, end: float) -> list[str]:
    """SUMO's time options for the load check: one step, the run's last one, or one far
    beyond every departure where the run has no end. Not `--end BEGIN`: a meandata output
    (edgeData, laneData) without an end of its own ends with the simulation, and SUMO
    rejects one that would end at or before its begin ("End before or at begin for meandata
    dump"; SUMO's own A10KW scenario has two)."""
    last = max(begin, end - DT) if end >= 0 else begin + FAR_S
    return ["--begin", repr(last), "--end", repr(last + DT)]


def _sumo(args: list[str]) -> None:
    tools.run(args, "SUMO rejects the configuration")


def read_statistics(path: Path) -> dict:
    """SUMO's own totals (collisions, emergency brakings, teleports) from --statistic-output."""
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError):
        return {}
    out = {}
    safety = root.find("safety")
    if safety is not None:
        out.update({k: int(float(v)) for k, v in safety.attrib.items()})
    tele = root.find("teleports")
    if tele is not None:
        out["teleports"] = int(float(tele.get("total", "0")))
    veh = root.find("vehicles")
    if veh is not None:
        out.update({f"vehicles_{k}": int(float(v)) for k, v in veh.attrib.items()})
    return out
