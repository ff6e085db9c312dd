"""Pattern diagrams at the on-ramp, in SUMO: which open-road pattern each model forms for
which ramp and main-road inflow (Kerner's diagram of congested patterns at an on-ramp),
with 2D-IIDM driven through the plugin beside SUMO's Krauss, IDM, EIDM and BKerner.

A diagram is a sweep definition under `scenarios/sweeps/` (`onramp`, `onramp-quick`) with
backend "plugin" (`plugin.points`: the bundled on-ramp, one model per sweep): its first
varied key (`flow.ramp`) is the x axis, the second (`flow.main`) the y axis, and the third
(`run.duration_s`) holds one duration. Every model runs the same grid: the stochastic ones
(2D-IIDM, and Krauss through its sigma) the definition's seeds, the deterministic ones
(IDM, EIDM with its noise off, BKerner) one seed. Each model's sweep is resumable and all
run concurrently on one Dask cluster (`report.run_jobs`).

Every run is labelled by the open-road classifier on its main road's field, the merge as
the bottleneck (`plugin.points.classification`), and that label is what its summary.json
says; a cell shows the majority over the model's seeds (ties to the earlier label of
`OPEN_ROAD_LABELS`), and how many seeds gave it. A cell whose ramp delivered under
`BLOCKED_SHARE` of its demand (median over seeds) is hatched: there the ramp's vehicles
could not merge and SUMO held them on the ramp, so the main road did not carry the ramp's
flow.

Outputs in DIR: `<diagram>/jobs/<model>/` (the sweeps), `<diagram>.png`, `<diagram>.csv`
(per model and cell: label counts, the ramp's delivered share, the scatter index) and
`onramp.md` (the report's section).
"""

import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pandas as pd

from ..analysis.classify import OPEN_ROAD_LABELS
from ..errors import InputError
from ..io import atomic_path, atomic_write, save_figure
from ..sweep import PLUGIN, Sweep, definition, parse_vary
from . import patterns

MODELS = ("2d-iidm", "sumo-krauss", "sumo-idm", "sumo-eidm", "sumo-bkerner")
STOCHASTIC = ("2d-iidm", "sumo-krauss")
TITLES = {
    "2d-iidm": "2D-IIDM (plugin)",
    "sumo-krauss": "SUMO Krauss",
    "sumo-idm": "SUMO IDM",
    "sumo-eidm": "SUMO EIDM",
    "sumo-bkerner": "SUMO BKerner",
}
DEFAULT, QUICK = "onramp", "onramp-quick"
X, Y, DURATION = "flow.ramp", "flow.main", patterns.DURATION
BLOCKED_SHARE = 0.9  # a ramp that delivers less than this share of its demand is blocked
# the sweep of the tests' tiny diagram: 2 x 2 points, 300 s
TINY = Sweep("onramp", ["flow.ramp=100.0,1200.0", "flow.main=400.0,3000.0",
             "run.duration_s=300.0"], seeds=1, backend=PLUGIN)  # fmt: skip


@dataclass
class Diagram:
    name: str
    sweep: Sweep  # without a model; `seeds` is what the stochastic models run
    models: tuple = MODELS
    x: str = X
    y: str = Y


def diagram(ref: "str | Sweep", name: str | None = None, models=MODELS) -> Diagram:
    """A diagram from its sweep definition (a bundled name, a TOML path, or a Sweep)."""
    sweep = ref if isinstance(ref, Sweep) else definition(ref)
    keys = [parse_vary(v)[0] for v in sweep.vary]
    if sweep.backend != PLUGIN or keys[:2] != [X, Y] or keys[2:] != [DURATION]:
        raise InputError(
            f"an on-ramp diagram is a plugin sweep varying {X}, {Y} and {DURATION} (one "
            f"value), got backend {sweep.backend!r} and {keys}"
        )
    if len(parse_vary(sweep.vary[2])[1]) != 1:
        raise InputError(f"an on-ramp diagram runs one {DURATION}, got {sweep.vary[2]!r}")
    unknown = set(models) - set(MODELS)
    if unknown:
        raise InputError(f"unknown models {sorted(unknown)} (known: {', '.join(MODELS)})")
    label = name or (ref if isinstance(ref, str) else "onramp")
    return Diagram(Path(label).stem, sweep, tuple(models))


def model_sweep(d: Diagram, model: str) -> Sweep:
    seeds = d.sweep.seeds if model in STOCHASTIC else 1
    return replace(d.sweep, model=model, seeds=seeds)


def run_models(d: Diagram, where: Path, workers: int = 2) -> dict[str, pd.DataFrame]:
    """Every model's sweep into where/jobs/<model>/, concurrently on one Dask cluster."""
    from .claims import Job
    from .report import run_jobs

    jobs = {}
    for m in d.models:
        s = model_sweep(d, m)
        jobs[m] = (Job(m, s.scenario, list(s.overrides), m, PLUGIN, s.seeds), list(s.vary))
    return run_jobs(jobs, Path(where), workers)


def _summary_fields(run_dir: Path) -> dict:
    """What a cell reports beside its label, from the run's summary.json."""
    import json

    try:
        s = json.loads((run_dir / "summary.json").read_text())
    except (OSError, ValueError):
        return {}
    ramp = (s.get("flows") or {}).get("ramp") or {}
    sc = (s.get("classification") or {}).get("scatter") or {}
    return {
        "ramp_share": ramp.get("share"),
        "scatter_index": sc.get("index"),
        "two_dimensional": sc.get("two_dimensional"),
        "emergency_brakings": (s.get("emergency_brakings") or {}).get("sumo_all_vehicles"),
    }


def runs_table(tables: dict, where: Path) -> pd.DataFrame:
    """Every model's runs, one row each, with the summary fields of `_summary_fields`."""
    frames = []
    for model, t in tables.items():
        if t.empty or "run_id" not in t:
            continue
        extra = [_summary_fields(Path(where) / "jobs" / model / "runs" / r) for r in t["run_id"]]
        frames.append(
            pd.concat([t.assign(model=model), pd.DataFrame(extra, index=t.index)], axis=1)
        )
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


def frequencies(runs: pd.DataFrame, d: Diagram) -> pd.DataFrame:
    """Per model and cell: `patterns.frequencies`' label counts and majority, the ramp's
    median delivered share and whether it was blocked, the median scatter index."""
    rows = []
    for model in d.models:
        t = runs[runs["model"] == model] if len(runs) else runs
        if t.empty:
            continue
        f = patterns.frequencies(t, d)
        ok = t[t["complete"].astype(bool)]
        g = ok.groupby([d.x, d.y])
        share = g["ramp_share"].median().rename("ramp_share")
        index = g["scatter_index"].median().rename("scatter_index")
        f = f.merge(share.reset_index(), on=[d.x, d.y], how="left")
        f = f.merge(index.reset_index(), on=[d.x, d.y], how="left")
        f["ramp_blocked"] = f["ramp_share"] < BLOCKED_SHARE
        rows.append(f.assign(model=model))
    return pd.concat(rows, ignore_index=True) if rows else pd.DataFrame()


def plot(freq: pd.DataFrame, d: Diagram, out_png: Path) -> None:
    """The models side by side: majority label per cell, the seeds that gave it, hatching
    where the ramp was blocked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import BoundaryNorm, ListedColormap
    from matplotlib.patches import Patch

    models = [m for m in d.models if len(freq) and (freq["model"] == m).any()]
    n = max(1, len(models))
    fig, axes = plt.subplots(1, n, figsize=(3.3 * n + 1.6, 3.9), squeeze=False,
                             sharey=True, constrained_layout=True)  # fmt: skip
    colours = [patterns.COLOURS[lab] for lab in OPEN_ROAD_LABELS]
    cmap = ListedColormap(colours).with_extremes(bad="white")
    norm = BoundaryNorm(np.arange(len(OPEN_ROAD_LABELS) + 1) - 0.5, cmap.N)
    xs = sorted(freq[d.x].unique()) if len(freq) else []
    ys = sorted(freq[d.y].unique()) if len(freq) else []
    mesh = None
    for ax, model in zip(axes[0], models):
        f = freq[freq["model"] == model]
        grid = np.full((len(ys), len(xs)), np.nan)
        for r in f.to_dict("records"):
            i, j = ys.index(r[d.y]), xs.index(r[d.x])
            if pd.isna(r["majority"]):
                continue
            grid[i, j] = OPEN_ROAD_LABELS.index(r["majority"])
            dark = r["majority"] in ("WSP", "GP", "S")
            ax.text(j, i, f"{r['majority']}\n{r[r['majority']]}/{r['runs']}", ha="center",
                    va="center", fontsize=6, color="white" if dark else "black")  # fmt: skip
            if r["ramp_blocked"]:
                ax.add_patch(plt.Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, hatch="///",
                                           edgecolor="0.35", lw=0))  # fmt: skip
        mesh = ax.imshow(np.ma.masked_invalid(grid), cmap=cmap, norm=norm, origin="lower",
                         aspect="auto")  # fmt: skip
        ax.set_xticks(range(len(xs)), [f"{v:g}" for v in xs], fontsize=7)
        ax.set_yticks(range(len(ys)), [f"{v:g}" for v in ys], fontsize=7)
        ax.set_xlabel("ramp inflow q_on (veh/h)")
        seeds = model_sweep(d, model).seeds
        ax.set_title(f"{TITLES[model]}, {seeds} seed{'s' if seeds > 1 else ''}", fontsize=9)
    axes[0][0].set_ylabel("main-road inflow q_in (veh/h, 2 lanes)")
    if mesh is not None:
        bar = fig.colorbar(mesh, ax=axes, ticks=range(len(OPEN_ROAD_LABELS)), shrink=0.9)
        bar.ax.set_yticklabels(OPEN_ROAD_LABELS)
        bar.set_label("pattern on the main road (majority over seeds)")
        hatch = Patch(facecolor="white", edgecolor="0.35", hatch="///",
                      label=f"ramp delivered < {BLOCKED_SHARE:.0%} of its demand")  # fmt: skip
        fig.legend(handles=[hatch], loc="outside lower center", fontsize=7, frameon=False)
    duration = parse_vary(d.sweep.vary[2])[1][0]
    fig.suptitle(f"On-ramp pattern diagram in SUMO, {duration:g} s runs", fontsize=10)
    save_figure(fig, out_png, dpi=120)
    plt.close(fig)


def regions(freq: pd.DataFrame, d: Diagram) -> list[str]:
    """Per model: where each label is the majority, and the labels that only occur."""
    lines = []
    for model in d.models:
        f = freq[freq["model"] == model] if len(freq) else freq
        if f.empty:
            continue
        parts, minor = [], []
        for lab in OPEN_ROAD_LABELS:
            major = f[f["majority"] == lab]
            if major.empty:
                if f[lab].sum():
                    minor.append(
                        f"{lab} ({int(f[lab].sum())} runs at {int((f[lab] > 0).sum())} cells)"
                    )
                continue
            parts.append(
                f"**{lab}** at {len(major)} cell{'s' if len(major) > 1 else ''} (q_in {_span(major[d.y])}, "
                f"q_on {_span(major[d.x])} veh/h)"
            )
        blocked = f[f["ramp_blocked"]]
        text = f"- {TITLES[model]}: " + "; ".join(parts)
        if minor:
            text += f"; only in a minority: {', '.join(minor)}"
        if len(blocked):
            text += f"; ramp blocked at {len(blocked)} of {len(f)} cells"
        lines.append(text)
    return [*lines, ""]


def _span(values) -> str:
    lo, hi = float(min(values)), float(max(values))
    return f"{lo:g}" if lo == hi else f"{lo:g}-{hi:g}"


def scatter_lines(runs: pd.DataFrame, d: Diagram) -> list[str]:
    """The scatter index of the congested loop data upstream of the merge, per model."""
    lines = [
        "| model | congested runs measured | index (median, range) | two-dimensional |",
        "|---|---|---|---|",
    ]
    for model in d.models:
        t = runs[(runs["model"] == model) & runs["complete"].astype(bool)] if len(runs) else runs
        t = t[t["label"].ne("free") & t["scatter_index"].notna()] if len(t) else t
        if t.empty:
            lines.append(f"| {TITLES[model]} | 0 | - | - |")
            continue
        idx = t["scatter_index"].astype(float)
        two = int(t["two_dimensional"].astype(bool).sum())
        lines.append(
            f"| {TITLES[model]} | {len(t)} | {idx.median():.2f} ({idx.min():.2f}-{idx.max():.2f}) "
            f"| {two}/{len(t)} |"
        )
    return [*lines, ""]


def markdown(freq: pd.DataFrame, d: Diagram) -> list[str]:
    """Per model, the majority label per cell (rows q_in from the top, columns q_on)."""
    lines = []
    xs, ys = sorted(freq[d.x].unique()), sorted(freq[d.y].unique())
    for model in d.models:
        f = freq[freq["model"] == model]
        if f.empty:
            continue
        cell = {(r[d.x], r[d.y]): r for r in f.to_dict("records")}
        lines += [f"{TITLES[model]} (majority, seeds giving it / runs; * ramp blocked):", ""]
        lines += ["| q_in \\ q_on (veh/h) | " + " | ".join(f"{x:g}" for x in xs) + " |"]
        lines += ["|---|" + "---|" * len(xs)]
        for y in reversed(ys):
            row = []
            for x in xs:
                r = cell.get((x, y))
                if r is None or pd.isna(r["majority"]):
                    row.append("-")
                    continue
                star = "*" if r["ramp_blocked"] else ""
                row.append(f"{r['majority']} {r[r['majority']]}/{r['runs']}{star}")
            lines.append(f"| {y:g} | " + " | ".join(row) + " |")
        lines.append("")
    return lines


@dataclass
class Result(patterns.Result):
    table: pd.DataFrame  # every model's runs (`runs_table`)


def build(where: Path, d: Diagram, workers: int = 2, link_prefix: str = "") -> Result:
    """Run the diagram into where/<name>/, draw where/<name>.png, write where/<name>.csv
    and the section where/onramp.md (image links get `link_prefix`)."""
    t0 = time.perf_counter()
    where = Path(where)
    try:
        where.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot write to {where}: {exc.strerror}") from None
    tables = run_models(d, where / d.name, workers)
    runs = runs_table(tables, where / d.name)
    freq = frequencies(runs, d)
    with atomic_path(where / f"{d.name}.csv") as tmp:
        freq.to_csv(tmp, index=False)
    plot(freq, d, where / f"{d.name}.png")
    n = len(runs)
    failed = int((~runs["complete"].astype(bool)).sum()) if n else 0
    duration = parse_vary(d.sweep.vary[2])[1][0]
    lines = [
        "## Pattern diagrams at the on-ramp (SUMO)",
        "",
        (
            "The bundled on-ramp (two-lane main road, one-lane ramp, 300 m acceleration lane), "
            f"{duration:g} s per run, each model on the same network, flows and detectors: "
            "2D-IIDM through the plugin, SUMO's own models with the vType mapped from the "
            "2D-IIDM parameters. Each cell is the majority open-road label of the main road "
            "over its seeds (its two through lanes, the merge as the bottleneck, free flow "
            "relative to the run's inflow speed). Hatched: the ramp delivered under "
            f"{BLOCKED_SHARE:.0%} of its demand."
        ),
        "",
        f"![{d.name}]({link_prefix}{d.name}.png)",
        "",
        f"{n} runs, {failed} failed.",
        "",
        *regions(freq, d),
        (
            "Scatter index of the congested 1-minute loop data upstream of the merge "
            "(`analysis/mainroad.py`, runs not labelled free):"
        ),
        "",
        *scatter_lines(runs, d),
        *markdown(freq, d),
    ]
    wall = time.perf_counter() - t0
    lines += [f"On-ramp diagram: {n} runs, {wall:.0f} s wall time.", ""]
    atomic_write(where / "onramp.md", "\n".join(lines) + "\n")
    return Result(lines, n, failed, wall, runs)


def section(out: Path, plan) -> list[str]:
    """The report's section: the on-ramp diagram of the plan, or why it is left out."""
    if not plan.sumo or plan.name == "tiny":
        why = "--no-sumo" if not plan.sumo else "the tiny plan"
        return ["## Pattern diagrams at the on-ramp (SUMO)", "", f"Skipped ({why}).", ""]
    d = diagram(QUICK if plan.name == "quick" else DEFAULT)
    return build(Path(out) / "onramp", d, plan.workers, link_prefix="onramp/").lines


def register(sub) -> None:
    p = sub.add_parser(
        "onramp-patterns",
        help="on-ramp pattern diagrams in SUMO: 2D-IIDM (plugin) beside SUMO's models (Dask)",
    )
    p.add_argument("diagram", nargs="?", metavar="DIAGRAM",
                   help=f"a sweep definition (bundled name or TOML; default {DEFAULT})")  # fmt: skip
    p.add_argument("--quick", action="store_true", help=f"the coarse {QUICK}")
    p.add_argument("--models", help=f"comma-separated subset of {','.join(MODELS)}")
    p.add_argument("--workers", type=int, default=2, help="local worker processes")
    p.add_argument("--out", required=True, type=Path, help="output directory (resumable)")
    p.set_defaults(handler=_handle)


def _handle(args) -> int:
    if args.diagram and args.quick:
        raise InputError("--quick picks the diagram itself: give either DIAGRAM or --quick")
    if not isinstance(args.workers, int) or args.workers < 1:
        raise InputError("--workers must be a positive integer")
    models = tuple(m.strip() for m in args.models.split(",")) if args.models else MODELS
    d = diagram(args.diagram or (QUICK if args.quick else DEFAULT), models=models)
    res = build(args.out, d, args.workers)
    print(
        f"{d.name}: {res.runs} runs ({res.failed} failed), {res.wall_s:.0f} s -> "
        f"{args.out / 'onramp.md'}"
    )
    return 1 if res.failed else 0
