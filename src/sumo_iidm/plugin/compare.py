"""`sumo-iidm compare -c USER.sumocfg`: the user's own scenario with chosen vTypes driven by each
of several models, over several seeds, side by side.

    sumo-iidm compare -c city.sumocfg --vtype private --models 2d-iidm,krauss,idm --seeds 1-5 \
        --out DIR [--match-params] [--end S] [--workers N] [--override-step]

Models:
- SUMO's (`krauss`, `idm`, `eidm`, `bkerner`; also as `sumo-krauss` ...; here `idm` is SUMO's
  IDM): the chosen vTypes (a vTypeDistribution's members too) get that `carFollowModel` in
  copies of the route and additional files; the user's files are never modified. With
  `--match-params` they also get 2D-IIDM's parameters mapped as the package's SUMO backend
  maps them (`matched_attributes`: accel = a_max, decel = b, tau = the mean drawn high-speed
  time gap (1.2 s under the range reading), minGap = d0,
  Krauss sigma 0.5, IDM/EIDM delta 4); without it they keep their own attributes;
- the package's (`2d-iidm`, `2d-idm`, `2d-iidm-fcd`, `iidm`) drive the chosen vTypes through
  the plugin (`plugin.run.run`).

Every run resolves the same way (`plugin.sumocfg`: 0.1 s, ballistic, junction collisions
checked, the seed as SUMO's --seed, outputs redirected; with `--override-step` every model's
run of a config that names another step runs at 0.1 s), runs as one task on Dask (one SUMO
per worker process, `sweep.local_cluster`), and writes into DIR:
- `runs/<model>/seed-<seed>/`: the run's summary.json, run.sumocfg, sumo.log and
  outputs/ (every detector XML, tripinfo.xml); SUMO's models also `variant/` (the copies);
- `detectors.csv`: per detector and model, flow (veh/h), speed (km/h) and occupancy (%):
  mean over the run's intervals, then mean and standard deviation over the seeds;
- `models.csv`: per model, travel time (s, tripinfo duration), arrivals, collisions (on
  lanes, in junctions), teleports and emergency brakings, mean and spread over seeds;
- `runs.csv`: one row per run; `detectors.png`: the detector table as a figure;
- `report.md`: all of it, in words and tables.
A run that fails is a row with its reason; the others go on.
"""

import contextlib
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from .. import io
from ..errors import InputError
from ..models import MODELS, parameters
from . import sumocfg
from .options import DEFAULTS, Options, settings_from_args
from .vtype_settings import counts_at_contact

SUMO_CF = {"krauss": "Krauss", "idm": "IDM", "eidm": "EIDM", "bkerner": "BKerner"}
OURS = tuple(m for m in MODELS if m not in SUMO_CF)  # the package's own "idm" is SUMO's here
# Options whose values are input files, resolved against the config's directory.
_INPUTS = ("net-file", "route-files", "additional-files", "weight-files", "load-state",
           "gui-settings-file")  # fmt: skip
# Outputs every run writes (redirected into its outputs/), unless the config names them.
ADDED_OUTPUTS = {"tripinfo-output": "tripinfo.xml"}
MAX_SEEDS = 1000


def parse_models(text: str) -> list[str]:
    """`--models a,b,c` as canonical names (SUMO's without the `sumo-` prefix)."""
    names = [m.strip() for m in text.split(",") if m.strip()]
    if not names:
        raise InputError("--models needs at least one model name")
    out = []
    for name in names:
        canon = name.removeprefix("sumo-") if name.removeprefix("sumo-") in SUMO_CF else name
        if canon not in SUMO_CF and canon not in OURS:
            known = ", ".join([*OURS, *SUMO_CF])
            raise InputError(f"--models: unknown model {name!r} (known: {known})")
        out.append(canon)
    if len(set(out)) != len(out):
        raise InputError("--models lists a model twice")
    return out


def parse_seeds(text: str) -> list[int]:
    """`--seeds 1-5`, `--seeds 1,4,9` or `--seeds 3`."""
    items = []
    try:
        for part in text.split(","):
            lo, sep, hi = part.strip().partition("-")
            a = int(lo)
            b = int(hi) if sep else a
            if a < 0 or b < a:
                raise ValueError
            items += range(a, b + 1)
    except ValueError:
        raise InputError(
            f"--seeds expects FIRST-LAST, a list or one seed, non-negative (got {text!r})"
        ) from None
    if len(set(items)) != len(items):
        raise InputError(f"--seeds lists a seed twice ({text!r})")
    if len(items) > MAX_SEEDS:
        raise InputError(f"--seeds: at most {MAX_SEEDS} seeds (got {len(items)})")
    return items


# SUMO's carFollowModel -> the package's name of that model (sumo.files).
_PACKAGE_NAME = {cf: f"sumo-{name}" for name, cf in SUMO_CF.items()}


def matched_attributes(cf: str, params=None) -> dict[str, str]:
    """vType attributes that give SUMO's model `cf` (Krauss, IDM, ...) 2D-IIDM's parameters
    (default: its preset) as the package's SUMO backend maps them (`sumo.files.sumo_vtype`):
    accel = a_max, decel = b, minGap = d0; Krauss sigma 0.5, IDM and EIDM delta 4, EIDM's own
    driver noise off. tau is the mean of the high-speed time gap T3 + r*w of eq. (5) under
    the model's reading: 1.2 s under "range" (the default), 1.65 s under "literal", so that
    SUMO's model keeps the time gaps of the drivers it stands in for (the package's own
    reproduction runs keep 1.65 s under both readings, `files.representative_tau`, so that
    their rows do not move with the reading). The vehicle's own length, maxSpeed and
    emergencyDecel stay."""
    from ..models.base import time_gap_span
    from ..sumo.files import sumo_vtype

    p = parameters("2d-iidm") if params is None else params
    tau = p.T3 + 0.5 * time_gap_span(p, "T3", "T4")
    vt = sumo_vtype(_PACKAGE_NAME[cf], p, tau=tau)
    out = {"accel": repr(vt.accel), "decel": repr(vt.decel), "tau": repr(vt.tau),
           "minGap": repr(vt.min_gap)}  # fmt: skip
    out.update(dict(vt.extra))
    return out


# ---- the user's files ------------------------------------------------------------------------


def _paths(value: str | None, base: Path) -> list[Path]:
    parts = (value or "").replace(";", ",").split(",")
    return [(base / p.strip()).resolve() for p in parts if p.strip()]


@dataclass(frozen=True)
class Inputs:
    """What a user's config loads, read before anything runs."""

    config: Path
    root: ET.Element
    routes: list[Path]
    additional: list[Path]
    vtypes: set  # declared vType ids
    distributions: dict  # vTypeDistribution -> member vTypes


def read_inputs(config) -> Inputs:
    path = Path(config).resolve()
    if path.suffix != ".sumocfg" or not path.is_file():
        raise InputError(f"-c {config}: no such .sumocfg file")
    root = sumocfg.parse_xml(path, "SUMO configuration")
    opts = sumocfg.options(root)
    routes = _paths(opts.get("route-files"), path.parent)
    adds = _paths(opts.get("additional-files"), path.parent)
    for p in [*routes, *adds]:
        if not p.is_file():
            raise InputError(f"SUMO input file {p} does not exist")
    files = [*routes, *adds]
    return Inputs(path, root, routes, adds, set(sumocfg.declared_vtypes(files)),
                  sumocfg.declared_distributions(files))  # fmt: skip


def members(inputs: Inputs, names: list[str]) -> list[str]:
    """The vTypes that `names` (vTypes or distributions) stand for; unknown names are bad
    input."""
    out = []
    for name in names:
        if name in inputs.distributions:
            out += inputs.distributions[name]
        elif name in inputs.vtypes or name in sumocfg.DEFAULT_VTYPES:
            out.append(name)
        else:
            raise InputError(
                f"--vtype {name}: no vType or vTypeDistribution {name!r} in {inputs.config}'s "
                "files"
            )
    return list(dict.fromkeys(out))


def _set_model(root: ET.Element, chosen: set, cf: str, attrs: dict) -> set:
    """Set carFollowModel (and attrs) on the vTypes of `root` named in `chosen`; returns
    the ids it changed."""
    done = set()
    for vt in root.iter("vType"):
        if vt.get("id") not in chosen:
            continue
        # A carFollowing-* child element would name a model of its own.
        for child in [c for c in vt if c.tag.startswith("carFollowing")]:
            vt.remove(child)
        vt.set("carFollowModel", cf)
        for k, v in attrs.items():
            vt.set(k, v)
        done.add(vt.get("id"))
    return done


def variant(inputs: Inputs, directory: Path, vtypes: list[str], cf: str | None = None,
            attrs: dict | None = None) -> Path:  # fmt: skip
    """A copy of the user's config in `directory` (inputs by absolute path, `ADDED_OUTPUTS`
    added), where `vtypes` get SUMO's car-following model `cf` and `attrs` in copies of the
    files that declare them (None: the files unchanged). Returns the new .sumocfg."""
    directory = Path(directory)
    root = ET.fromstring(ET.tostring(inputs.root))
    chosen = set(vtypes)
    files = {"route-files": list(inputs.routes), "additional-files": list(inputs.additional)}
    if cf is not None:
        left = set(chosen)
        for option, paths in files.items():
            for k, p in enumerate(paths):
                tree = sumocfg.parse_xml(p, "SUMO input file")
                hit = _set_model(tree, chosen, cf, attrs or {})
                if hit:
                    name = f"{option[0]}{k}_{sumocfg.plain_name(p)}"
                    paths[k] = io.write_xml(tree, directory / "inputs" / name)
                    left -= hit
        if left:  # SUMO's default vTypes, which no file declares: declare them
            extra = ET.Element("additional")
            for vid in sorted(left):
                _set_model(ET.SubElement(extra, "vType", id=vid), {vid}, cf, attrs or {})
            defaults = io.write_xml(extra, directory / "inputs" / "defaults.add.xml")
            files["additional-files"].insert(0, defaults)
    values = {e.tag: e for e in root.iter() if e.get("value") is not None}
    base = inputs.config.parent
    for option in _INPUTS:
        e = values.get(option)
        if e is not None and option not in files:
            e.set("value", ",".join(map(str, _paths(e.get("value"), base))))
    for option, paths in files.items():
        e = values.get(option)
        if e is None and paths:
            e = ET.SubElement(_section(root, "input"), option)
        if e is not None:
            e.set("value", ",".join(map(str, paths)))
    for option, name in ADDED_OUTPUTS.items():
        if option not in values:
            ET.SubElement(_section(root, "output"), option, value=name)
    return io.write_xml(root, directory / "scenario.sumocfg")


def _section(root: ET.Element, tag: str) -> ET.Element:
    e = root.find(tag)
    return e if e is not None else ET.SubElement(root, tag)


# ---- outcome of one run ------------------------------------------------------------------------


def arrivals(summary: dict) -> int | None:
    """Vehicles that left the network by the run's end: SUMO's inserted minus running."""
    st = summary.get("sumo_statistics") or {}
    if "vehicles_inserted" not in st:
        return None
    return st["vehicles_inserted"] - st.get("vehicles_running", 0)


def outcome(summary: dict) -> dict:
    """The safety and throughput figures of one run's summary.json, flat."""
    col = summary.get("collisions") or {}
    st = summary.get("sumo_statistics") or {}
    return {
        "complete": bool(summary.get("complete")),
        "collisions": col.get("events"),
        "collisions_on_lanes": col.get("on_lanes"),
        "collisions_in_junctions": col.get("in_junctions"),
        "controlled_rear_ends": col.get("controlled_rear_ends"),
        "collisions_with_persons": col.get("with_persons"),
        "teleports": (summary.get("teleports") or {}).get("all"),
        # SUMO's own count, all vehicles: it counts the controlled ones too (their applied
        # deceleration reaching emergencyDecel), whoever commanded it.
        "emergency_brakings": st.get("emergencyBraking"),
        "emergency_brakings_applied": summary.get("emergency_brakings_applied"),
        "zero_gap_reactions": summary.get("zero_gap_reactions"),
        "arrivals": arrivals(summary),
        "inserted": st.get("vehicles_inserted"),
        "controlled_vehicles": summary.get("controlled_vehicles"),
        "wall_s": summary.get("wall_s"),
    }


def is_finite(x) -> bool:
    return x is not None and math.isfinite(x)


# ---- the plan: validated before anything runs ----------------------------------------------------


@dataclass(frozen=True)
class Plan:
    inputs: Inputs
    vtypes: tuple  # as given: vTypes or vTypeDistributions
    members: tuple  # the vTypes they stand for
    models: tuple
    seeds: tuple
    out: Path
    match_params: bool = False
    end: float | None = None
    override_step: bool = False  # a config's other step length runs at 0.1 s, for every model
    # The plugin's options (its runs'; SUMO's models run under the defaults). With min_gap
    # "d0" every model's runs count collisions at contact (collision.mingap-factor 0), so
    # that they are counted alike.
    options: Options = DEFAULTS

    def run_dir(self, model: str, seed: int) -> Path:
        return self.out / "runs" / model / f"seed-{seed}"


def plan(config, vtypes: list[str], models: str, seeds: str, out, match_params: bool = False,
         end: float | None = None, override_step: bool = False,
         options: Options = DEFAULTS) -> Plan:  # fmt: skip
    """Check everything the command line names; bad input raises InputError."""
    if not vtypes:
        raise InputError("-c needs --vtype TYPE (a vType or vTypeDistribution of the config)")
    names = parse_models(models)
    seed_list = parse_seeds(seeds)
    if end is not None and not (end > 0 and math.isfinite(end)):
        raise InputError(f"--end must be a positive number of seconds (got {end})")
    inputs = read_inputs(config)
    chosen = members(inputs, vtypes)
    return Plan(inputs, tuple(vtypes), tuple(chosen), tuple(names), tuple(seed_list),
                Path(out).resolve(), bool(match_params), end, bool(override_step),
                options)  # fmt: skip


def how(p: Plan, model: str) -> str:
    """How `model` drives the chosen vTypes, in words."""
    if model in OURS:
        o = p.options
        decel = ", SUMO plans with decel = b (`--plan-decel b`)" if o.plan_decel == "b" else ""
        gap = ", minGap = d0 (`--min-gap d0`)" if o.min_gap == "d0" else ""
        jm = (", jmAdvance = 0 (waits at the stop line for junction foes)"
              if o.jm_advance == "0" else ", the vTypes' own jmAdvance (`--jm-advance vtype`)")
        return f"the plugin ({model}){decel}{gap}{jm}"
    attrs = ", ".join(f"{k}={v}" for k, v in sorted(_attrs(p, model).items()))
    return f'SUMO, carFollowModel="{SUMO_CF[model]}"' + (f", {attrs}" if attrs else "")


def _attrs(p: Plan, model: str) -> dict:
    if not p.match_params:
        return {}
    return matched_attributes(SUMO_CF[model])


# ---- one run, in a worker ----------------------------------------------------------------------


def run_one(p: Plan, model: str, seed: int) -> dict:
    """Run `model` at `seed` into its directory; returns the run's row (never raises for a
    failed run: the row says why)."""
    import time

    from ..errors import RunError
    from .assign import Choice
    from .run import run

    t0 = time.perf_counter()
    run_dir = p.run_dir(model, seed)
    row = {"model": model, "seed": seed, "run_dir": str(run_dir.relative_to(p.out))}
    # Every model's run counts collisions as the plugin's runs must (counts_at_contact).
    same = {"seed": seed, "end": p.end, "redirect": True, "override_step": p.override_step,
            "contact_collisions": counts_at_contact(p.options.min_gap)}  # fmt: skip
    try:
        if model in SUMO_CF:
            cfg = variant(p.inputs, run_dir / "variant", list(p.members), SUMO_CF[model],
                          _attrs(p, model))  # fmt: skip
            req = sumocfg.Request(str(cfg), run_dir, require_model=False, **same)
        else:
            cfg = variant(p.inputs, run_dir / "variant", [])
            mapping = {name: Choice(model) for name in p.vtypes}
            req = sumocfg.Request(str(cfg), run_dir, mapping=mapping, **same)
        with _quiet():
            summary = run(req, options=DEFAULTS if model in SUMO_CF else p.options)
    except (InputError, RunError) as err:
        return {**row, "complete": False, "reason": str(err),
                "wall_s": round(time.perf_counter() - t0, 3)}  # fmt: skip
    except Exception as err:  # noqa: BLE001 - one run's bug must not end the comparison
        return {**row, "complete": False, "reason": f"internal error: {type(err).__name__}: {err}",
                "wall_s": round(time.perf_counter() - t0, 3)}  # fmt: skip
    row.update(outcome(summary))
    row["reason"] = ""
    row["travel_time_s"] = mean_travel_time(run_dir / "outputs" / "tripinfo.xml", p.members)
    row["wall_s"] = round(time.perf_counter() - t0, 3)
    return row


@contextlib.contextmanager
def _quiet():
    """SUMO's warnings go to the run's sumo.log (--error-log), the plugin's to its
    summary.json: keep the workers' terminal clear of them (one task per worker process)."""
    import os
    import warnings

    saved = os.dup(2)
    try:
        with open(os.devnull, "w") as null, warnings.catch_warnings():
            warnings.simplefilter("ignore")
            os.dup2(null.fileno(), 2)
            yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)


def mean_travel_time(path: Path, vtypes) -> float | None:
    """Mean tripinfo duration (s) of the vehicles of `vtypes` that arrived (a controlled
    vehicle's vType reads TYPE@VEHICLE: the plugin set its minGap and tau)."""
    import sumolib

    if not path.is_file():
        return None
    chosen = set(vtypes)
    # parse_fast wants the attributes in the order SUMO writes them
    trips = sumolib.xml.parse_fast(str(path), "tripinfo", ["duration", "vType"])
    durations = [float(t.duration) for t in trips if t.vType.split("@")[0] in chosen]
    return float(sum(durations) / len(durations)) if durations else None


# ---- detectors ----------------------------------------------------------------------------------

_E1 = ("inductionLoop", "e1Detector")


def e1_files(inputs: Inputs) -> list[str]:
    """The file names the config's E1 detectors write (redirected into each run's outputs/)."""
    names = []
    for path in inputs.additional:
        root = sumocfg.parse_xml(path, "additional file")
        for tag in _E1:
            names += [Path(e.get("file")).name for e in root.iter(tag) if e.get("file")]
    return list(dict.fromkeys(names))


def detector_means(run_dir: Path, files: list[str]):
    """Per detector of one run: flow (veh/h), speed (km/h, intervals with vehicles only) and
    occupancy (%), each the mean over the run's intervals."""
    import pandas as pd

    from ..record.detector_table import read_e1
    from ..units import to_kmh

    tables = [read_e1(run_dir / "outputs" / f) for f in files if (run_dir / "outputs" / f).is_file()]
    if not tables:
        return pd.DataFrame(columns=["detector", "flow_veh_h", "speed_kmh", "occupancy_pct"])
    t = pd.concat(tables, ignore_index=True)
    t["speed_kmh"] = to_kmh(t["speed"].where(t["nVehContrib"] > 0))
    g = t.groupby("id", sort=True)
    return pd.DataFrame({
        "detector": list(g.groups),
        "flow_veh_h": g["flow"].mean().to_numpy(),
        "speed_kmh": g["speed_kmh"].mean().to_numpy(),
        "occupancy_pct": g["occupancy"].mean().to_numpy(),
    })  # fmt: skip


QUANTITIES = {"flow_veh_h": "flow (veh/h)", "speed_kmh": "speed (km/h)",
              "occupancy_pct": "occupancy (%)"}  # fmt: skip
MODEL_COLUMNS = {
    "travel_time_s": "travel time (s)",
    "arrivals": "arrivals",
    "collisions_on_lanes": "collisions on lanes",
    "collisions_in_junctions": "collisions in junctions",
    "collisions_with_persons": "of them with pedestrians",
    "teleports": "teleports",
    "emergency_brakings": "emergency brakings",
}


def detector_table(p: Plan, rows: list[dict]):
    """Per detector and model: the mean and standard deviation over seeds of each quantity."""
    import pandas as pd

    files = e1_files(p.inputs)
    parts = []
    for row in rows:
        if row.get("complete"):
            d = detector_means(p.out / row["run_dir"], files)
            parts.append(d.assign(model=row["model"], seed=row["seed"]))
    if not parts:
        return pd.DataFrame()
    per_run = pd.concat(parts, ignore_index=True)
    return _over_seeds(per_run, ["detector", "model"], list(QUANTITIES), p.models)


def model_table(p: Plan, rows: list[dict]):
    import pandas as pd

    done = pd.DataFrame([r for r in rows if r.get("complete")])
    if done.empty:
        return pd.DataFrame()
    return _over_seeds(done, ["model"], list(MODEL_COLUMNS), p.models)


def _over_seeds(per_run, keys: list[str], columns: list[str], models):
    import pandas as pd

    per_run = per_run.copy()
    for c in columns:
        per_run[c] = pd.to_numeric(per_run[c], errors="coerce")
    g = per_run.groupby(keys, sort=False)
    out = g.size().rename("seeds").to_frame()
    for c in columns:
        out[f"{c}_mean"] = g[c].mean()
        out[f"{c}_sd"] = g[c].std(ddof=1)
    out = out.reset_index()
    order = {m: k for k, m in enumerate(models)}
    sort = [*keys[:-1], "_order"] if len(keys) > 1 else ["_order"]
    return (out.assign(_order=out["model"].map(order)).sort_values(sort, kind="stable")
            .drop(columns="_order").reset_index(drop=True))  # fmt: skip


# ---- what is written -----------------------------------------------------------------------------


def figure(p: Plan, table, path: Path) -> None:
    """One panel per quantity: per detector, a bar per model (mean over seeds) with the
    standard deviation as error bar."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from ..io import save_figure

    detectors = list(dict.fromkeys(table["detector"]))
    n, k = len(detectors), len(p.models)
    fig, axes = plt.subplots(len(QUANTITIES), 1, figsize=(max(6.0, 0.9 * n * k / 2 + 3), 9.0),
                             constrained_layout=True, sharex=True)  # fmt: skip
    colours = plt.get_cmap("tab10")
    width = 0.8 / k
    x = np.arange(n)
    for ax, (q, label) in zip(axes, QUANTITIES.items(), strict=True):
        for j, model in enumerate(p.models):
            sub = table[table["model"] == model].set_index("detector").reindex(detectors)
            ax.bar(x + (j - (k - 1) / 2) * width, sub[f"{q}_mean"], width,
                   yerr=sub[f"{q}_sd"].fillna(0.0), capsize=2, color=colours(j % 10),
                   label=model)  # fmt: skip
        ax.set_ylabel(label)
        ax.grid(axis="y", alpha=0.3)
    axes[-1].set_xticks(x, detectors, rotation=45, ha="right", fontsize=8)
    axes[-1].set_xlabel("detector (E1 loop)")
    axes[0].legend(title="model", fontsize=8, ncols=min(k, 5))
    axes[0].set_title(f"{p.inputs.config.name}: mean over seeds {_seed_text(p.seeds)}, "
                      "error bars one standard deviation", fontsize=10)  # fmt: skip
    save_figure(fig, path, dpi=120)
    plt.close(fig)


def _seed_text(seeds) -> str:
    s = list(seeds)
    if s == list(range(s[0], s[-1] + 1)) and len(s) > 1:
        return f"{s[0]}-{s[-1]}"
    return ", ".join(map(str, s))


def _cell(mean, sd) -> str:
    if not math.isfinite(mean):
        return "–"
    return _digits(mean, 3) if not math.isfinite(sd) else f"{_digits(mean, 3)} ± {_digits(sd, 2)}"


def _digits(x: float, n: int) -> str:
    """`x` to `n` significant digits, and whole numbers beyond them: 3363, not 3.36e+03."""
    return f"{x:.0f}" if abs(x) >= 10**n else f"{x:.{n}g}"


def _md_table(table, columns: dict, keys: list[str]) -> list[str]:
    head = [*keys, *columns.values(), "seeds"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for _, r in table.iterrows():
        cells = [str(r[k]) for k in keys]
        cells += [_cell(float(r[f"{c}_mean"]), float(r[f"{c}_sd"])) for c in columns]
        cells.append(str(int(r["seeds"])))
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def report(p: Plan, rows, detectors, models) -> str:
    failed = [r for r in rows if not r.get("complete")]
    end = f"end {p.end:g} s" if p.end else "the config's end"
    if p.match_params:
        params = ("2D-IIDM's mapped as the package's SUMO backend maps them (accel = a_max, "
                  "decel = b, tau = T3 + T4/2, minGap = d0; Krauss sigma 0.5, IDM/EIDM delta 4)")
    else:
        params = "the vTypes' own attributes (`--match-params` maps 2D-IIDM's)"
    lines = [
        f"# {p.inputs.config.name}: models compared",
        "",
        f"- config: `{p.inputs.config}` (its files are not modified)",
        f"- vTypes driven by each model: {', '.join(p.vtypes)} (vTypes {', '.join(p.members)})",
        (f"- seeds {_seed_text(p.seeds)}; {end}; 0.1 s steps"
         + (" (the config's own step length overridden, `--override-step`)" if p.override_step
            else "")
         + ", the ballistic update, junction collisions checked (as `sumo-iidm sumo`)"
         + (", collisions counted at contact for every model (`--min-gap d0`)"
            if counts_at_contact(p.options.min_gap) else "")),
        f"- parameters of SUMO's models: {params}",
        "",
        "| model | driven by |",
        "|---|---|",
        *[f"| {m} | {how(p, m)} |" for m in p.models],
        "",
        "## Per model",
        "",
        ("Mean ± standard deviation over the seeds. Travel time: tripinfo duration of the "
         "chosen vTypes' vehicles that arrived. Emergency brakings: SUMO's count (all "
         "vehicles, the controlled ones included)."),
        "",
        *(_md_table(models, MODEL_COLUMNS, ["model"]) if len(models) else ["(no complete run)"]),
        "",
        "## Per detector",
        "",
        ("Means over each run's intervals (speed over intervals with vehicles), then mean ± "
         "standard deviation over the seeds. Figure: `detectors.png`."),
        "",
        *(_md_table(detectors, QUANTITIES, ["detector", "model"]) if len(detectors)
          else ["(no E1 detector output)"]),
        "",
        "## Runs",
        "",
        (f"{len(rows) - len(failed)} of {len(rows)} runs complete; each run's directory is "
         "`runs/<model>/seed-<seed>/` (summary.json, run.sumocfg, sumo.log, outputs/)."),
    ]  # fmt: skip
    lines += [f"- {r['model']} seed {r['seed']}: {r['reason']}" for r in failed]
    return "\n".join(lines) + "\n"


def write(p: Plan, rows: list[dict]) -> tuple:
    import pandas as pd

    from ..io import atomic_path, atomic_write

    runs = pd.DataFrame(rows).sort_values(["model", "seed"], key=lambda s: s.map(
        {m: k for k, m in enumerate(p.models)}) if s.name == "model" else s, kind="stable")
    with atomic_path(p.out / "runs.csv") as tmp:
        runs.to_csv(tmp, index=False)
    detectors, models = detector_table(p, rows), model_table(p, rows)
    for name, table in (("detectors.csv", detectors), ("models.csv", models)):
        with atomic_path(p.out / name) as tmp:
            table.to_csv(tmp, index=False, float_format="%.6g")
    if len(detectors):
        figure(p, detectors, p.out / "detectors.png")
    # The report last: its presence marks a finished comparison.
    atomic_write(p.out / "report.md", report(p, rows, detectors, models))
    return detectors, models


# ---- the comparison --------------------------------------------------------------------------------


def compare(p: Plan, workers: int = 2, progress: bool | None = None, client=None) -> list[dict]:
    """Run every (model, seed) of the plan on Dask, write the tables, the figure and the
    report; returns the runs' rows."""
    from distributed import Client, as_completed

    from .. import io
    from ..progress import bar
    from ..sweep import local_cluster, warm_up

    if not (isinstance(workers, int) and workers >= 1):
        raise InputError("--workers must be a positive integer")
    try:
        p.out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise InputError(f"cannot write to {p.out}: {err.strerror}") from None
    with io.directory_lock(p.out):
        io.remove(p.out / "report.md")
        cluster = None
        own = client is None
        if own:
            cluster = local_cluster(workers)
            client = Client(cluster)
        rows = []
        try:
            ours = [m for m in p.models if m in OURS]
            if ours:
                client.run(warm_up, ours)  # compile once per worker
            tasks = [(m, s) for m in p.models for s in p.seeds]
            futures = {client.submit(run_one, p, m, s, key=f"compare-{m}-{s}-{id(p)}"): (m, s)
                       for m, s in tasks}  # fmt: skip
            progress_bar = bar(len(tasks), "run", progress)
            for fut in as_completed(futures):
                try:
                    rows.append(fut.result())
                except Exception as err:  # noqa: BLE001 - a worker died: that run failed
                    m, s = futures[fut]
                    rows.append({"model": m, "seed": s, "complete": False,
                                 "reason": f"worker failed: {type(err).__name__}: {err}"})  # fmt: skip
                progress_bar.update(1)
            progress_bar.close()
        finally:
            if own:
                client.close()
                cluster.close()
        write(p, rows)
    return rows


def command(args) -> int:
    """`sumo-iidm compare -c ...` (the parser is in sumo_iidm.commands)."""
    if args.overrides or args.seed is not None:
        raise InputError("with -c, give seeds as --seeds and no --set (that is for TOML scenarios)")
    p = plan(args.config, args.vtype, args.models, args.seeds, args.out, args.match_params,
             args.end, args.override_step, settings_from_args(args))  # fmt: skip
    rows = compare(p, workers=args.workers)
    _detectors, models = _read_back(p)
    for _, r in models.iterrows():
        print(f"{r['model']:>10}: arrivals {r['arrivals_mean']:.0f}, travel time "
              f"{_cell(r['travel_time_s_mean'], math.nan)} s, collisions "
              f"{r['collisions_on_lanes_mean'] + r['collisions_in_junctions_mean']:.1f}, "
              f"teleports {r['teleports_mean']:.1f}, emergency brakings "
              f"{r['emergency_brakings_mean']:.1f} (mean of {int(r['seeds'])} seeds)")  # fmt: skip
    failed = [r for r in rows if not r.get("complete")]
    for r in failed:
        print(f"failed: {r['model']} seed {r['seed']}: {r['reason']}")
    print(f"report -> {p.out / 'report.md'}")
    return 1 if failed else 0


def _read_back(p: Plan):
    import pandas as pd

    def read(name):
        path = p.out / name
        return pd.read_csv(path) if path.stat().st_size > 1 else pd.DataFrame()

    return read("detectors.csv"), read("models.csv")
