"""Run one scenario with several models, SUMO's own among them, and put the results side by side.

Writes, in the output directory:
- one run directory per model (the usual run outputs);
- `spacetime.png`: the space-time speed plots side by side, on one colour scale;
- `fundamental.png`: detector-based flow–occupancy and speed–flow scatter plots;
- `comparison.csv` and `comparison.md`: the summary statistics per model.

The paper's models run on the chosen backend; SUMO's models (`sumo-*`) always run on SUMO.
Detector data comes from SUMO's own E1 loops where the run has them, else from the
virtual loops, so each model is measured by the same kind of loop where possible.
"""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from .analysis.fundamental import run_loops
from .errors import InputError
from .io import atomic_path, atomic_write, save_figure
from .models import MODELS, SUMO_MODELS
from .record.stats import STAT_COLUMNS
from .run import run
from .scenario import Scenario, load
from .units import to_kmh


def parse_models(text: str) -> list[str]:
    names = [m.strip() for m in text.split(",") if m.strip()]
    if not names:
        raise InputError("--models needs at least one model name")
    for name in names:
        if name not in MODELS and name not in SUMO_MODELS:
            known = ", ".join([*MODELS, *SUMO_MODELS])
            raise InputError(f"unknown model {name!r} (known: {known})")
    if len(set(names)) != len(names):
        raise InputError("--models lists a model twice")
    return names


def compare(
    ref: str,
    models: list[str],
    out: Path,
    overrides: list[str] = (),
    extra: dict | None = None,
    backend: str = "sumo",
) -> pd.DataFrame:
    """Run scenario `ref` once per model and write the comparison; returns its table."""
    out = Path(out)
    scenarios = {m: load(ref, overrides, {**(extra or {}), "model.name": m}) for m in models}
    rows = []
    for model, sc in scenarios.items():
        run_backend = "sumo" if model in SUMO_MODELS else backend
        summary = run(sc, out / model, backend=run_backend)
        stats = summary["stats"]
        rows.append(
            {
                "model": model,
                "backend": run_backend,
                "label": (summary.get("classification") or {}).get("label"),
                **{c: stats.get(c) for c in STAT_COLUMNS},
                "collisions": summary["collisions"],
                "step_wall_s": summary["step_wall_s"],
            }
        )
    table = pd.DataFrame(rows)
    with atomic_path(out / "comparison.csv") as tmp:
        table.to_csv(tmp, index=False)
    atomic_write(out / "comparison.md", markdown(table, next(iter(scenarios.values()))))
    plot_spacetime(out, scenarios)
    plot_fundamental(out, list(scenarios))
    return table


def markdown(table: pd.DataFrame, sc: Scenario) -> str:
    head = (
        f"# {sc.name}: model comparison\n\n{sc.description}\n\n"
        f"Statistics over the second half of the run ({sc.run.duration_s / 2:.0f} s) in "
        f"[{sc.output.region_m[0]:.0f}, {sc.output.region_m[1]:.0f}] m; `label` is the "
        "classified phase (ring), pattern (open road) or growth of the speed spread "
        "(platoon).\n\n"
    )
    cols = list(table.columns)
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for _, row in table.iterrows():
        lines.append("| " + " | ".join(_cell(row[c]) for c in cols) + " |")
    return head + "\n".join(lines) + "\n"


def _cell(value) -> str:
    if value is None or (isinstance(value, float) and np.isnan(value)):
        return "–"
    if isinstance(value, float):
        return f"{value:.3g}" if abs(value) < 1 else f"{value:.1f}"
    return str(value)


def plot_spacetime(out: Path, scenarios: dict[str, Scenario]) -> None:
    from .plots.spacetime import draw, load_samples

    n = len(scenarios)
    fig, axes = plt.subplots(
        1, n, figsize=(4.2 * n + 1.2, 4.2), sharey=True, constrained_layout=True, squeeze=False
    )
    mappable = None
    v_top = max(sc.params.v_max_kmh for sc in scenarios.values())
    for ax, (model, sc) in zip(axes[0], scenarios.items(), strict=True):
        t, x, v = load_samples(out / model / "trajectories.parquet")
        mappable = draw(ax, t, x, v, v_top, model)
        ax.set_ylim(sc.output.region_m[0] / 1000.0, sc.output.region_m[1] / 1000.0)
        if ax is not axes[0][0]:
            ax.set_ylabel("")
    fig.colorbar(mappable, ax=axes[0].tolist(), label="speed (km/h)")
    save_figure(fig, out / "spacetime.png", dpi=120)
    plt.close(fig)


def detector_table(run_dir: Path) -> pd.DataFrame:
    """SUMO's own E1 output where the run has it, else the virtual loops."""
    table = run_loops(run_dir)
    return table[table["nVehContrib"] > 0]


def plot_fundamental(out: Path, models: list[str]) -> None:
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4.2), constrained_layout=True)
    for model in models:
        d = detector_table(out / model)
        ax1.scatter(d["occupancy"], d["flow"], s=8, alpha=0.6, label=model)
        ax2.scatter(d["flow"], to_kmh(d["speed"]), s=8, alpha=0.6, label=model)
    ax1.set_xlabel("occupancy (%)")
    ax1.set_ylabel("flow (veh/h)")
    ax1.set_title("flow–occupancy, 1-min loop data", fontsize=10)
    ax2.set_xlabel("flow (veh/h)")
    ax2.set_ylabel("time-mean speed (km/h)")
    ax2.set_title("speed–flow, 1-min loop data", fontsize=10)
    ax1.legend(fontsize=8, markerscale=2)
    save_figure(fig, out / "fundamental.png", dpi=120)
    plt.close(fig)
