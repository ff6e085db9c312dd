"""`sumo-iidm reproduce`: run every figure's job on one Dask cluster, decide the claims,
draw the figures and write `DIR/report.md`.

Layout of DIR: `jobs/<job>/` is a resumable sweep per job (so a rerun of `reproduce` on the
same DIR only runs what is missing), the figures are `DIR/*.png`, the claims table is also
`DIR/claims.csv`.

Readings of eqs (3) and (5) (`Plan.readings`, the default first): every job of the paper's
models runs under each reading, the default's under its plain key (`jobs/fig4c/`), the
others' under `<job>~<reading>` (`jobs/fig4c~literal/`); SUMO's jobs run once. The claims
table has one row per claim with a measured/P/holds column group per reading, and
claims.csv the default's `measured`, `p`, `holds` plus `measured_<reading>`... for the
others.
"""

import dataclasses
import json
import time
from pathlib import Path

import pandas as pd

from ..analysis import fundamental as fd
from ..errors import InputError
from ..io import atomic_path, atomic_write
from ..sweep import Sweep, expand, local_cluster, read_table, run_sweep
from . import figures, onramp, patterns
from . import jams as jam_section
from .claims import Claim, Job, evaluate, idm2d_platoon_claims, paper_claims, sumo_claims
from .plan import Plan

RING_PANELS = ("fig2a", "fig2b", "fig4a", "fig4b", "fig4c", "fig4d")
ROAD_PANELS = ("fig5a", "fig5b", "fig5c", "fig5d")
FD_JOBS = {"fig1": "2d-idm", "fig3": "2d-iidm"}
# Figs 1 and 3 as the paper states them; the package reproduces them (README).
FD_EXPECTED = True


SEP = "~"  # job key of a non-default reading: <job>~<reading>


def build_jobs(plan: Plan) -> dict[str, tuple[Job, list]]:
    """job key -> (job, --vary specs), each job of the paper's models once per reading."""
    jobs = {}
    ring = [f"run.duration_s={plan.ring_duration_s}"]
    for key in RING_PANELS:
        jobs[key] = (Job(key, key, ring, seeds=plan.ring_seeds), [])
    road = [f"run.duration_s={plan.open_road_duration_s}"]
    for key in ROAD_PANELS:
        jobs[key] = (Job(key, key, road, seeds=plan.open_road_seeds), [])
    for v in plan.platoon_speeds:
        over = [f"run.duration_s={plan.platoon_duration_s}", f"platoon.leader=constant:{v}"]
        jobs[f"fig6-{v}"] = (Job(f"fig6-{v}", "fig6", over, seeds=plan.platoon_seeds), [])
    fd_over = [
        f"run.duration_s={plan.fd_duration_s}",
        f"road.length_m={plan.fd_ring_m}",
        "output.record_every_s=10.0",
    ]
    for key in FD_JOBS:
        vary = [f"traffic.density_veh_km={plan.fd_densities}", "traffic.init=homogeneous,megajam"]
        jobs[key] = (Job(key, key, fd_over, seeds=plan.fd_seeds), vary)
    for c in model_claims(plan):
        base, _ = c.job.split("@")
        if c.job in jobs or base not in jobs:
            continue
        job, vary = jobs[base]
        over, seeds = job.overrides, job.seeds
        if c.backend == "sumo":
            over = [o for o in over if not o.startswith("run.duration_s")]
            over.append(f"run.duration_s={plan.sumo_duration_s}")
            seeds = plan.sumo_seeds
        jobs[c.job] = (Job(c.job, job.scenario, over, c.model, c.backend, seeds=seeds), vary)
    return per_reading(jobs, plan.readings)


def per_reading(jobs: dict, readings) -> dict:
    """Each reference-backend job (the paper's models) once per reading of eqs (3), (5),
    with `model.time_gap` set: the first reading under the job's own key, the others under
    <key>~<reading>. SUMO's models draw no time gaps: their jobs run once."""
    out = {}
    for key, (job, vary) in jobs.items():
        if job.backend != "reference":
            out[key] = (job, vary)
            continue
        for i, r in enumerate(readings):
            k = key if i == 0 else f"{key}{SEP}{r}"
            over = [*job.overrides, f"model.time_gap={r}"]
            out[k] = (dataclasses.replace(job, key=k, overrides=over), vary)
    return out


def view(by_key: dict, readings, reading: str) -> dict:
    """One reading's entries (tables, job directories) under their jobs' plain keys."""
    out = {k: v for k, v in by_key.items() if SEP not in k}
    if reading != readings[0]:
        tail = f"{SEP}{reading}"
        out.update({k[: -len(tail)]: v for k, v in by_key.items() if k.endswith(tail)})
    return out


def model_claims(plan: Plan) -> list[Claim]:
    """The rows beyond the paper's 2D-IIDM ones: 2D-IDM's platoon (Jiang et al. 2014 found
    its growth concave too) and, unless switched off, SUMO's Krauss and IDM."""
    paper = paper_claims(plan.platoon_speeds)
    return idm2d_platoon_claims(paper) + (sumo_claims(paper) if plan.sumo else [])


def _job_sweep(job: Job, vary: list) -> Sweep:
    return Sweep(job.scenario, vary, job.seeds, None, job.overrides, job.model, job.backend)


def _failed(exc: InputError) -> pd.DataFrame:
    return pd.DataFrame([{"complete": False, "reason": str(exc)}])


def _missing(sweep: Sweep, job_dir: Path) -> bool:
    """Whether the job still has points to run (a finished job needs no cluster)."""
    table = read_table(job_dir)
    done = set() if table.empty else set(table.loc[table["complete"].astype(bool), "run_id"])
    return any(p["id"] not in done for p in expand(sweep))


def run_job(sweep: Sweep, job_dir: str) -> pd.DataFrame:
    """One job, as a task on the report's cluster: the sweep's points go to the same
    cluster through a worker client, which frees this task's worker slot meanwhile
    (distributed's tasks launching tasks)."""
    from distributed import worker_client

    try:
        with worker_client() as client:
            return run_sweep(sweep, Path(job_dir), client=client, progress=False).table
    except InputError as exc:  # e.g. a SUMO model this build cannot run
        return _failed(exc)


def run_jobs(jobs: dict, out: Path, workers: int) -> dict[str, pd.DataFrame]:
    """Every job as a sweep on one shared Dask cluster. The jobs run concurrently (each a
    task that submits its points), so single-seed jobs do not leave a worker idle; a
    rerun with nothing left to run starts no cluster."""
    tables, todo = {}, {}
    for key, (job, vary) in jobs.items():
        sweep, job_dir = _job_sweep(job, vary), out / "jobs" / key.replace("@", "_")
        try:
            if _missing(sweep, job_dir):
                todo[key] = (sweep, job_dir)
            else:
                tables[key] = run_sweep(sweep, job_dir, progress=False).table
        except InputError as exc:
            tables[key] = _failed(exc)
    if not todo:
        return tables
    from distributed import Client, as_completed

    with local_cluster(workers) as cluster, Client(cluster) as client:
        futures = {
            client.submit(run_job, sweep, str(job_dir), key=f"job-{key}", pure=False): key
            for key, (sweep, job_dir) in todo.items()
        }
        for fut in as_completed(futures):
            tables[futures[fut]] = fut.result()
    return tables


def attach_platoon_growth(table: pd.DataFrame, job_dir: Path) -> pd.DataFrame:
    """Each platoon run's growth sigma_N - sigma_2 (km/h) from its summary.json, which the
    sweep table does not carry; the claim compares it with the run-to-run noise."""
    table = table.copy()
    if "run_id" not in table:
        return table
    growth = []
    for row in table.to_dict("records"):
        path = job_dir / "runs" / str(row["run_id"]) / "summary.json"
        c = json.loads(path.read_text()).get("classification") if path.is_file() else None
        growth.append((c or {}).get("growth_kmh"))
    table["growth_kmh"] = growth
    return table


def fd_analysis(
    key: str, model: str, table: pd.DataFrame, job_dir: Path, out: Path, plan, tag: str = ""
):
    g = fd.global_points(table)
    d = fd.detector_points(job_dir, table)
    crit = fd.critical_densities(g, model)
    name = "2D-IDM" if model == "2d-idm" else "2D-IIDM"
    title = (
        f"Fig. {key[3:]}: {name}, {plan.fd_ring_m / 1000:g} km ring, "
        f"{plan.fd_duration_s:g} s (second half)"
    )
    fd.plot(g, d, out / f"{key}{tag}.png", title, crit)
    return g, crit


def fd_claims(crit1, t1, g3, crit3, t3) -> list[dict]:
    """The claims of Figs 1 and 3, each with what would make it false next to it."""
    rows = []
    # False when P(jammed) never crosses 1/2 on 2D-IDM's homogeneous branch (no K_c).
    kc = crit1[0]
    rows.append(
        _row(
            "fig1-Kc",
            "1",
            "2D-IDM: a critical density K_c separates free flow from F->J",
            kc.text(),
            None,
            kc.value is not None,
            expected=FD_EXPECTED,
        )
    )
    # False when more than 5 % of the homogeneous starts settle to S without stopping;
    # undecided without any homogeneous run.
    hom = t1[t1.get("traffic.init") == "homogeneous"] if "traffic.init" in t1 else t1
    sync = hom[(hom["label"] == "S") & (hom["min_speed_kmh"] >= fd.STOP_KMH)]
    share = len(sync) / len(hom) if len(hom) else None
    rows.append(
        _row(
            "fig1-nosync",
            "1",
            "2D-IDM: no synchronized-flow branch (share of "
            "homogeneous-start runs that settle to S)",
            f"{len(sync)}/{len(hom)}",
            share,
            None if share is None else share <= 0.05,
            expected=FD_EXPECTED,
        )
    )
    # False when K_1 or K_2 is missing, K_1 >= K_2, or between them the homogeneous
    # (synchronized) branch does not carry more flow than the megajam (F+J) branch.
    k1, k2 = crit3
    ok = k1.value is not None and k2.value is not None and k1.value < k2.value
    text = f"{k1.text()}; {k2.text()}"
    if ok:
        mid = g3[(g3["nominal_density"] > k1.value) & (g3["nominal_density"] < k2.value)]
        q = mid.groupby("branch")["flow_veh_h"].mean()
        upper = q.get("homogeneous", float("nan")) > q.get("megajam", float("nan"))
        text += (
            f"; mean flow between them: homogeneous {q.get('homogeneous', float('nan')):.0f}"
            f", megajam {q.get('megajam', float('nan')):.0f} veh/h"
        )
        ok = bool(upper)
    rows.append(
        _row(
            "fig3-branches",
            "3",
            "2D-IIDM: two branches for K_1 < K < K_2, the "
            "homogeneous (synchronized) one above the megajam (F+J) one",
            text,
            None,
            ok,
            expected=FD_EXPECTED,
        )
    )
    if k1.value is not None and k2.value is not None:
        dens = t3["traffic.density_veh_km"]
        mid = t3[(t3["traffic.init"] == "homogeneous") & (dens > k1.value) & (dens < k2.value)]
        s = int((mid["label"] == "S").sum())
        # False when most homogeneous starts between K_1 and K_2 are not S; undecided when
        # no grid density lies between them.
        p = s / len(mid) if len(mid) else None
        rows.append(
            _row(
                "fig3-sync",
                "3",
                "2D-IIDM: from homogeneous, K_1 < K < K_2 is synchronized flow",
                f"P(S) = {s}/{len(mid)}",
                p,
                None if p is None else p >= 0.5,
                # README, known limitations: under the range reading the homogeneous ring
                # stays free up to about 27 veh/km, above K_1 (literal: S between them)
                expected=False,
            )
        )
        # False when most runs below K_1 are not free flow; undecided without any.
        low = t3[dens < k1.value]
        f = int((low["label"] == "F").sum())
        p = f / len(low) if len(low) else None
        rows.append(
            _row(
                "fig3-free",
                "3",
                "2D-IIDM: below K_1 only free flow (both starts)",
                f"P(F) = {f}/{len(low)}",
                p,
                None if p is None else p >= 0.5,
                expected=FD_EXPECTED,
            )
        )
    return rows


def _row(key, figure, text, measured, p, holds, model="", backend="reference", expected=None):
    """One row of claims.csv; `expected` is what the README states (True, False, None)."""
    return {
        "key": key,
        "figure": figure,
        "claim": text,
        "model": model,
        "backend": backend,
        "measured": measured,
        "p": p,
        "holds": holds,
        "expected": expected,
    }


def reproduce(out: Path, plan: Plan | None = None) -> Path:
    plan = plan or Plan.full()
    out = Path(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot write to {out}: {exc.strerror}") from None
    t0 = time.perf_counter()
    jobs = build_jobs(plan)
    jobs.update(jam_section.extra_jobs(plan))
    all_tables = run_jobs(jobs, out, plan.workers)
    all_dirs = {k: out / "jobs" / k.replace("@", "_") for k in jobs}
    rows, crit, views = {}, {}, {}
    for i, r in enumerate(plan.readings):
        tables, job_dir = (view(x, plan.readings, r) for x in (all_tables, all_dirs))
        views[r] = tables, job_dir
        tag = "" if i == 0 else f"-{r}"
        rows[r] = claim_rows(plan, tables, job_dir)
        _, crit1 = fd_analysis("fig1", "2d-idm", tables["fig1"], job_dir["fig1"], out, plan, tag)
        g3, crit3 = fd_analysis("fig3", "2d-iidm", tables["fig3"], job_dir["fig3"], out, plan, tag)
        rows[r][:0] = fd_claims(crit1, tables["fig1"], g3, crit3, tables["fig3"])
        crit[r] = crit1 + crit3
    claims_table = side_by_side(rows, plan.readings)
    with atomic_path(out / "claims.csv") as tmp:
        claims_table.to_csv(tmp, index=False)

    first = plan.readings[0]
    _figures(out, *views[first], plan)
    extra = [*jam_section.section(out, *views[first])]
    for r in plan.readings[1:]:
        extra += [f"### Wide moving jams under the {r} reading", "", *jam_section.jams(*views[r])]
    for i, r in enumerate(plan.readings):
        extra += patterns.section(out, plan.name, plan.workers, r, default=i == 0)
    extra += onramp.section(out, plan)
    if plan.validation is not None:
        from .validation import section

        for i, r in enumerate(plan.readings):
            extra += section(out, plan.openacc_dir, plan.validation, plan.workers, r, i == 0)
    text = render(plan, claims_table, crit, time.perf_counter() - t0, extra)
    atomic_write(out / "report.md", text)
    return out / "report.md"


READING_COLUMNS = ("measured", "p", "holds")


def side_by_side(rows: dict[str, list[dict]], readings) -> pd.DataFrame:
    """One row per claim: the first reading's `measured`, `p`, `holds` (and the README's
    `expected`, which states the default's), then `measured_<r>`, `p_<r>`, `holds_<r>`."""
    table = pd.DataFrame(rows[readings[0]])
    for r in readings[1:]:
        other = pd.DataFrame(rows[r]).set_index("key")[list(READING_COLUMNS)]
        other = other.rename(columns={c: f"{c}_{r}" for c in READING_COLUMNS})
        table = table.join(other, on="key")
    return table


def claim_rows(plan: Plan, tables: dict, job_dir: dict) -> list[dict]:
    """One row per paper and model claim, decided from its job's runs (`claims.evaluate`)."""
    for key, table in list(tables.items()):
        if key.split("@")[0].startswith("fig6-"):
            tables[key] = attach_platoon_growth(table, job_dir[key])
    return [
        _claim_row(c, tables) for c in [*paper_claims(plan.platoon_speeds), *model_claims(plan)]
    ]


def _claim_row(c: Claim, tables) -> dict:
    ev = {"measured": "not run", "p": None, "holds": None}
    if c.job in tables:
        ev = evaluate(c, tables[c.job].to_dict("records"))
    return _row(
        c.key,
        c.figure,
        c.text,
        ev["measured"],
        ev["p"],
        ev["holds"],
        model=c.model,
        backend=c.backend,
        expected=c.expected,
    )


def _first_run(table: pd.DataFrame, job_dir: Path):
    done = table[table["complete"].astype(bool)] if "complete" in table else table.iloc[:0]
    if done.empty:
        return job_dir / "missing"
    return job_dir / "runs" / done.sort_values("seed").iloc[0]["run_id"]


def _figures(out, tables, job_dir, plan):
    def panels(keys, what):
        return [(f"{k}: {what[k]}", _first_run(tables[k], job_dir[k])) for k in keys]

    ring_titles = {
        "fig2a": "2D-IDM, 19 veh/km",
        "fig2b": "2D-IDM, 22 veh/km",
        "fig4a": "19 veh/km, megajam",
        "fig4b": "31 veh/km, homogeneous",
        "fig4c": "31 veh/km, megajam",
        "fig4d": "43 veh/km, homogeneous",
    }
    figures.spacetime_panels(panels(("fig2a", "fig2b"), ring_titles), out / "fig2.png")
    figures.spacetime_panels(panels(RING_PANELS[2:], ring_titles), out / "fig4.png")
    road_titles = {k: f"2D-IIDM, label {_first_label(tables[k])}" for k in ROAD_PANELS}
    figures.spacetime_panels(panels(ROAD_PANELS, road_titles), out / "fig5.png")
    runs = _platoon_runs(tables, job_dir, plan)
    figures.platoon_spread(runs["2D-IIDM"], out / "fig6.png")
    figures.platoon_models(runs, out / "fig6-models.png")
    firsts = {v: _first_run(tables[f"fig6-{v}"], job_dir[f"fig6-{v}"]) for v in runs["2D-IIDM"]}
    figures.platoon_spacetime(firsts, out)


PLATOON_MODELS = {"2D-IIDM": "", "2D-IDM": "@2d-idm", "SUMO IDM": "@sumo-idm"}
PLATOON_MODELS["SUMO Krauss"] = "@sumo-krauss"


def _platoon_runs(tables, job_dir, plan) -> dict:
    """model name -> {v_l: the run directories of its finished seeds} (empty if not run)."""
    out = {}
    for name, tag in PLATOON_MODELS.items():
        out[name] = {}
        for v in plan.platoon_speeds:
            key = f"fig6-{v}{tag}"
            t = tables.get(key)
            if t is None or "run_id" not in t:
                out[name][v] = []
                continue
            done = t[t["complete"].astype(bool)]
            out[name][v] = [job_dir[key] / "runs" / r for r in done["run_id"]]
    return out


def _first_label(table):
    done = table[table["complete"].astype(bool)] if "complete" in table else table.iloc[:0]
    return done.sort_values("seed").iloc[0]["label"] if len(done) else "-"


def _sumo_line(plan: Plan) -> str:
    if not plan.sumo:
        return "- SUMO comparison rows: skipped (--no-sumo)."
    return (
        f"- SUMO comparison rows (Krauss, IDM): SUMO backend, {plan.sumo_seeds} seeds, "
        f"{plan.sumo_duration_s:g} s, same scenarios with SUMO's own car-following model."
    )


def _fmt_expected(e) -> str:
    """What the README states: reproduced, a known limitation, or nothing."""
    if e is None or (isinstance(e, float) and pd.isna(e)):
        return ""
    return "holds" if e else "known not to hold"


def _fmt_holds(h, measured: str = "") -> str:
    if h is None:
        return "not run" if measured.startswith("not run") else "undecided"
    return "yes" if h else "**no**"


def holding_counts(claims: pd.DataFrame, readings) -> dict[str, tuple[int, int]]:
    """Per reading: how many of the paper's own claims (Figs 1-7, 2D-IIDM and 2D-IDM as the
    paper states them; not the model comparison rows, keyed claim@model) hold, of how many."""
    paper = claims[~claims["key"].str.contains("@")]
    out = {}
    for i, r in enumerate(readings):
        col = "holds" if i == 0 else f"holds_{r}"
        out[r] = (int((paper[col].astype(str) == "True").sum()), len(paper))
    return out


def _reading_cells(r: dict, suffix: str) -> str:
    p = r.get(f"p{suffix}")
    p = "" if p is None or pd.isna(p) else f"{p:.2f}"
    measured = str(r.get(f"measured{suffix}", ""))
    return f"{measured} | {p} | {_fmt_holds(_none(r.get(f'holds{suffix}')), measured)}"


def _none(value):
    return None if value is None or (isinstance(value, float) and pd.isna(value)) else value


def render(plan: Plan, claims: pd.DataFrame, crit: dict, wall_s: float, extra=()) -> str:
    readings = plan.readings
    counts = holding_counts(claims, readings)
    lines = [
        "# Reproduction of Tian et al., improved 2D-IDM (Figs 1-7)",
        "",
        f"Plan `{plan.name}`, {plan.workers} Dask worker processes, {wall_s:.0f} s wall time.",
        "",
        "## Readings of the time-gap draw, eqs (3) and (5)",
        "",
        (
            "- literal: the formula as printed, T = T1 + r*T2 (and T3 + r*T4), r ~ U(0, 1): "
            "T in [0.5, 2.4] s at low speed and [0.9, 2.4] s at high speed;"
        ),
        (
            '- range: "the parameters T1 and T2 indicating the range of the time gap '
            'variations" (below eq. (3)): T ~ U(T1, T2) = [0.5, 1.9] s and U(T3, T4) = '
            "[0.9, 1.5] s."
        ),
        "",
        (
            f"Every job of the paper's models runs under each reading; the default, "
            f"`{readings[0]}`, comes first, and its runs make the figures. The paper's own "
            "claims (Figs 1-7, not the model comparison rows) that hold: "
            + "; ".join(f"{r} {k} of {n}" for r, (k, n) in counts.items())
            + "."
        ),
        "",
        "## Set-up (choices the paper leaves open)",
        "",
        (
            f"- Fundamental diagrams: {plan.fd_ring_m / 1000:g} km ring, {plan.fd_duration_s:g} s "
            f"per run, densities `{plan.fd_densities}` veh/km (STOP included), both initial "
            f"conditions, {plan.fd_seeds} seed(s); points from the second half of each run."
        ),
        (
            f"- Ring panels (Figs 2, 4): 5 km ring, {plan.ring_duration_s:g} s, "
            f"{plan.ring_seeds} seeds per claim."
        ),
        (
            f"- Open road (Fig. 5): 700 km, {plan.open_road_duration_s:g} s, "
            f"{plan.open_road_seeds} seed(s); labels as in each run's summary.json (free flow "
            "relative to the run's inflow speed, `analysis/classify.py`)."
        ),
        (
            f"- Platoon (Figs 6, 7): 25 cars, {plan.platoon_duration_s:g} s, "
            f"{plan.platoon_seeds} seed(s) per leader speed; std of speed over the last half "
            "of the run; growth = last car minus car 2, at least 1 km/h and twice its "
            "run-to-run sd, else no oscillation or undecided."
        ),
        "",
        _sumo_line(plan),
        "",
        "A claim holds when the share P of seeds that show the stated outcome is at least 1/2",
        "(a run that failed or cannot tell counts against it); it is undecided when too many",
        "runs cannot tell. The README column says what the README states for the claim under",
        f"the default reading ({readings[0]}).",
        "Metastable outcomes depend on duration and ring length; P is measured for those above.",
        "",
        "## Critical densities",
        "",
    ]
    for r in readings:
        lines += [f"- {r}: {c.text()}" for c in crit[r]]
    head = "".join(f" measured ({r}) | P | holds |" for r in readings)
    lines += [
        "",
        "## Claims",
        "",
        f"| figure | claim | model | backend |{head} README |",
        "|---|---|---|---|" + "---|---|---|" * len(readings) + "---|",
    ]
    for r in claims.to_dict("records"):
        cells = " | ".join(
            _reading_cells(r, "" if i == 0 else f"_{x}") for i, x in enumerate(readings)
        )
        lines.append(
            f"| {r['figure']} | {r['claim']} | {r['model'] or ''} | {r['backend']} | "
            f"{cells} | {_fmt_expected(r.get('expected'))} |"
        )
    lines += ["", *extra, "## Figures", ""]
    for name, caption in (
        ("fig1", "Fig. 1: 2D-IDM flow- and speed-density, (a) ring averages, (b) loops"),
        ("fig2", "Fig. 2: 2D-IDM space-time speed, 19 and 22 veh/km"),
        ("fig3", "Fig. 3: 2D-IIDM flow- and speed-density, both branches"),
        ("fig4", "Fig. 4: 2D-IIDM space-time speed, 19 (megajam), 31, 31 (megajam), 43"),
        ("fig5", "Fig. 5: open road with a rubbernecking bottleneck"),
        ("fig6", "Fig. 6: standard deviation of speed along the platoon"),
        ("fig6-models", "Fig. 6 for 2D-IIDM, 2D-IDM, SUMO's IDM and Krauss, side by side"),
    ):
        lines += [f"![{caption}]({name}.png)", "", f"*{caption}*", ""]
    for v in plan.platoon_speeds:
        lines += [f"![Fig. 7, v_l = {v} km/h](fig7-{v}.png)", ""]
    return "\n".join(lines) + "\n"
