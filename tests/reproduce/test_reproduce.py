"""`reproduce` on the quick plan: every stage runs, report.md holds the claims table, and
each claim comes out as the README states it; one open-road run, one label: summary.json,
the sweep table, the report's claim rows and its pattern section all read the
classifier's label and never relabel (issue 13)."""

import json
from collections import Counter

import pandas as pd
import pytest

from sumo_iidm.analysis.classify import OPEN_ROAD_LABELS
from sumo_iidm.analysis.fundamental import Critical
from sumo_iidm.cli import build_parser
from sumo_iidm.reproduce import patterns, report
from sumo_iidm.reproduce.claims import OUTCOMES, Claim, evaluate, paper_claims, sumo_claims
from sumo_iidm.reproduce.plan import Plan


def test_evaluate_gives_the_share_over_seeds():
    c = Claim("x", "4b", "synchronized", "job", "S")
    runs = [{"complete": True, "label": lab, "mean_speed_kmh": 50.0} for lab in "SS"]
    runs.append({"complete": True, "label": "S+J", "mean_speed_kmh": 45.0})
    ev = evaluate(c, runs)
    assert ev["p"] == pytest.approx(2 / 3) and ev["n"] == 3 and ev["holds"] is True
    assert "2/3" in ev["measured"] and "S+J x1" in ev["measured"]
    none = evaluate(c, [{"complete": False, "reason": "boom"}])
    assert none["holds"] is None and "boom" in none["measured"]


def test_fig3_sync_is_undecided_without_a_grid_density_between_k1_and_k2():
    """fig3-sync counts the homogeneous starts strictly between K_1 and K_2: on a grid with
    none there (15 and 45 veh/km around K_1 = 30, K_2 = 31) it is undecided, P(S) = 0/0,
    not false; one S run at 30.5 veh/km decides it."""
    method = "test"
    k1 = Critical("K_1", 30.0, (15.0, 45.0), "megajam", method)
    k2 = Critical("K_2", 31.0, (15.0, 45.0), "homogeneous", method)
    kc = Critical("K_c", 20.0, (15.0, 45.0), "homogeneous", method)
    t1 = pd.DataFrame({"traffic.init": ["homogeneous"], "label": ["F"], "min_speed_kmh": [90.0]})
    g3 = pd.DataFrame({"nominal_density": [15.0, 45.0], "branch": ["homogeneous", "megajam"],
                       "flow_veh_h": [1500.0, 1200.0]})  # fmt: skip

    def sync(densities):
        t3 = pd.DataFrame({"traffic.density_veh_km": densities,
                           "traffic.init": ["homogeneous"] * len(densities),
                           "label": ["S"] * len(densities)})  # fmt: skip
        rows = {r["key"]: r for r in report.fd_claims([kc], t1, g3, (k1, k2), t3)}
        return rows["fig3-sync"]

    none = sync([15.0, 45.0])
    assert none["holds"] is None and none["p"] is None and none["measured"] == "P(S) = 0/0"
    one = sync([15.0, 30.5, 45.0])
    assert one["holds"] is True and one["measured"] == "P(S) = 1/1"


def _platoon(label, growth, v=49.0):
    return {"complete": True, "label": label, "growth_kmh": growth, "mean_speed_kmh": v}


PLATOON = Claim("p", "6/7", "grows", "job", "grows concave or linear", leader_kmh=50.0)


def test_a_platoon_whose_leader_ignored_v_l_is_not_a_result():
    runs = [_platoon("concave", 3.0, 113.0), _platoon("concave", 3.5, 113.0)]
    ev = evaluate(PLATOON, runs)
    assert ev["holds"] is None and "set-up not reproduced" in ev["measured"]
    for r in runs:
        r["mean_speed_kmh"] = 49.0
    assert evaluate(PLATOON, runs)["holds"] is True


def test_a_flat_platoon_fails_the_growth_claim():
    # issue 12: SUMO's IDM behind a constant leader, std 0.0 km/h for every car
    ev = evaluate(PLATOON, [_platoon("no oscillation", 0.0), _platoon("no oscillation", 0.0)])
    assert ev["holds"] is False and ev["p"] == 0.0
    assert evaluate(PLATOON, [_platoon("convex", 4.0), _platoon("convex", 4.2)])["holds"] is False


def test_platoon_growth_must_stand_out_of_the_run_to_run_noise():
    assert evaluate(PLATOON, [_platoon("concave", 3.0), _platoon("linear", 3.4)])["holds"]
    noisy = evaluate(PLATOON, [_platoon("concave", 1.1), _platoon("concave", 6.0)])
    assert noisy["holds"] is None and "within 2 sd" in noisy["measured"]
    one = evaluate(PLATOON, [_platoon("concave", 3.0)])
    assert one["holds"] is None and "2+ seeds" in one["measured"]


def test_degenerate_runs_never_make_a_claim_hold():
    free = Claim("f", "4a", "free", "job", "F")
    empty = {"complete": True, "label": "F", "mean_speed_kmh": None, "min_speed_kmh": None}
    ev = evaluate(free, [empty, empty])
    assert ev["holds"] is None and "2 run(s) cannot tell" in ev["measured"]
    # no samples is not a jam either (it used to count as one: min speed "0")
    assert evaluate(Claim("j", "2b", "stops", "job", "jammed"), [empty])["holds"] is None
    # a run that failed counts in n: 1 of 3 is not "typically"
    ok = {"complete": True, "label": "F", "mean_speed_kmh": 100.0, "min_speed_kmh": 90.0}
    failed = {"complete": False, "reason": "collision"}
    ev = evaluate(free, [ok, failed, failed])
    assert ev["p"] == pytest.approx(1 / 3) and ev["holds"] is None
    assert "2 run(s) failed" in ev["measured"]
    assert evaluate(free, [ok, ok, failed])["holds"] is True


def test_every_claim_says_what_would_make_it_false():
    plan = Plan.full()
    claims = [*paper_claims(plan.platoon_speeds), *report.model_claims(plan)]
    assert {c.outcome for c in claims} <= set(OUTCOMES)
    assert all(len(c.false_when) > 10 for c in claims)
    keys = {c.key for c in claims}
    # SUMO's Krauss and IDM at all five leader speeds, and 2D-IDM's platoon
    for v in (50, 40, 30, 15, 7):
        assert {f"fig6-{v}@sumo-krauss", f"fig6-{v}@sumo-idm", f"fig6-{v}@2d-idm"} <= keys


def test_model_rows_are_jobs_and_a_missing_job_is_not_run():
    plan = Plan.tiny()
    plan.sumo = True
    jobs = report.build_jobs(plan)
    sumo = [j for j, _ in jobs.values() if j.backend == "sumo"]
    assert {j.model for j in sumo} == {"sumo-krauss", "sumo-idm"}
    assert jobs["fig6-15@2d-idm"][0].backend == "reference"
    c = sumo_claims(paper_claims(plan.platoon_speeds))[0]
    row = report._claim_row(c, {})
    assert row["holds"] is None and row["measured"] == "not run"


def test_cli_registers_reproduce():
    args = build_parser().parse_args(["reproduce", "--quick", "--out", "x"])
    assert args.quick and args.handler is not None


def quick_plan() -> Plan:
    """`reproduce --quick` without the SUMO rows and the OpenACC section, which have tests
    of their own: every stage of the paper's jobs, about 3 min on 2 cores."""
    plan = Plan.quick()
    plan.sumo = False
    plan.validation = None
    return plan


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("rep")
    return out, report.reproduce(out, quick_plan())


@pytest.mark.slow  # the quick report
def test_report_has_one_row_per_claim_and_the_figures(quick):
    out, path = quick
    text = path.read_text()
    claims = pd.read_csv(out / "claims.csv")
    section = text.split("## Claims", 1)[1].split("\n## ", 1)[0]  # other sections have tables
    table = [ln for ln in section.splitlines() if ln.startswith("| ") and "---" not in ln]
    assert len(table) == 1 + len(claims)  # header + one row per claim
    keys = set(claims["key"])
    assert {"fig1-Kc", "fig3-branches", "fig2a", "fig4b", "fig4d", "fig5a", "fig6-50"} <= keys
    # Every reference claim was decided: the grid (every 3 veh/km) has densities between
    # K_1 and K_2 for fig3-sync, and a claim on no runs would be undecided.
    assert claims["holds"].isin([True, False]).all(), claims[["key", "holds", "measured"]]
    assert "K_c" in text and "K_1" in text and "K_2" in text
    assert "## Wide moving jams and synchronized flow, measured" in text  # reproduce/jams.py
    names = ("fig1", "fig2", "fig3", "fig4", "fig5", "fig6", "fig6-models", "fig7-50", "scatter")
    for name in names:
        assert (out / f"{name}.png").stat().st_size > 5_000
        assert f"({name}.png)" in text


@pytest.mark.slow  # the quick report
def test_the_quick_report_finds_every_claim_as_the_readme_states_it(quick):
    # Each claim with a stated outcome (claims.py `expected`: the README's reproduced claims
    # and its known limitations) must come out as stated.
    out, _ = quick
    claims = pd.read_csv(out / "claims.csv")
    stated = claims[claims["expected"].notna()]
    assert len(stated) >= 28  # Figs 1-7: every 2D-IIDM and 2D-IDM claim states one
    wrong = stated[stated["holds"].astype(str) != stated["expected"].astype(str)]
    assert wrong.empty, wrong[["key", "holds", "expected", "measured"]].to_string()


@pytest.mark.slow  # the quick report
def test_rerun_reuses_the_finished_jobs(quick):
    out, _ = quick
    before = {p: p.stat().st_mtime_ns for p in out.glob("jobs/*/runs/*/summary.json")}
    report.reproduce(out, quick_plan())
    after = {p: p.stat().st_mtime_ns for p in out.glob("jobs/*/runs/*/summary.json")}
    assert before == after and before


def test_validation_section_says_when_the_data_is_absent(tmp_path):
    from sumo_iidm.reproduce.validation import section

    lines = section(tmp_path, tmp_path / "no-such-dir", {"eval_runs": 5}, workers=1)
    assert lines[0].startswith("## Validation")
    assert any(line.startswith("Not run: no OpenACC") for line in lines)
    assert not (tmp_path / "validation").exists()  # nothing that looks like a result


def test_each_paper_job_runs_under_both_readings_and_sumo_jobs_once():
    plan = Plan.tiny()
    plan.sumo = True
    plan.readings = ("range", "literal")
    jobs = report.build_jobs(plan)
    ring, other = jobs["fig4c"][0], jobs["fig4c~literal"][0]
    assert ring.overrides[-1] == "model.time_gap=range"  # the first reading: plain key
    assert other.overrides[-1] == "model.time_gap=literal" and other.key == "fig4c~literal"
    assert "fig6-15@2d-idm~literal" in jobs  # 2D-IDM draws time gaps too
    sumo = [k for k, (j, _) in jobs.items() if j.backend == "sumo"]
    assert sumo and not any(report.SEP in k for k in sumo)  # SUMO's models draw none
    tables = {k: k for k in jobs}
    lit = report.view(tables, plan.readings, "literal")
    assert lit["fig4c"] == "fig4c~literal" and lit["fig4b@sumo-idm"] == "fig4b@sumo-idm"
    assert report.view(tables, plan.readings, "range")["fig4c"] == "fig4c"


def test_claims_side_by_side_and_the_count_of_claims_that_hold():
    def rows(holds):
        keys = ("fig4c-free", "fig5a", "fig6-50@2d-idm")
        return [
            {"key": k, "figure": "4c", "claim": k, "model": "2d-iidm", "backend": "reference",
             "measured": f"m{h}", "p": 0.5, "holds": h, "expected": True}
            for k, h in zip(keys, holds, strict=True)
        ]  # fmt: skip

    table = report.side_by_side(
        {"range": rows([True, True, False]), "literal": rows([False, None, True])},
        ("range", "literal"),
    )
    assert list(table["holds"]) == [True, True, False]
    assert list(table["holds_literal"]) == [False, None, True]
    # the paper's own claims only: the model comparison row (claim@model) is not counted
    assert report.holding_counts(table, ("range", "literal")) == {
        "range": (2, 2),
        "literal": (0, 2),
    }
    plan = Plan.tiny()
    plan.readings = ("range", "literal")
    text = report.render(plan, table, {"range": [], "literal": []}, 1.0)
    assert "range 2 of 2; literal 0 of 2" in text
    row = next(ln for ln in text.splitlines() if ln.startswith("| 4c | fig5a"))
    assert "| mTrue | 0.50 | yes | mNone | 0.50 | undecided | holds |" in row


def _summary_label(run_dir):
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["complete"]
    return summary["classification"]["label"], summary["classification"]["thresholds"]


@pytest.mark.slow  # the quick report
def test_the_report_gives_each_open_road_run_its_summary_label(quick):
    out, _ = quick
    claims = pd.read_csv(out / "claims.csv").set_index("key")
    seen = set()
    for key in report.ROAD_PANELS:
        job = out / "jobs" / key
        table = pd.read_parquet(job / "sweep.parquet")
        labels = []
        for r in table.to_dict("records"):
            label, th = _summary_label(job / "runs" / r["run_id"])
            assert label in OPEN_ROAD_LABELS
            # the run's own thresholds: free flow relative to its inflow, recorded
            assert th["v_free_kmh"] == pytest.approx(
                th["open_road_free_fraction"] * th["inflow_speed_kmh"]
            )
            assert r["label"] == label
            labels.append(label)
        seen.update(labels)
        for label, n in Counter(labels).items():
            assert f"{label} x{n}" in claims.loc[key, "measured"]
    assert len(seen) >= 2  # the runs show different patterns: equal labels are no accident


@pytest.mark.slow  # the quick report
def test_the_pattern_section_counts_the_summary_labels(quick):
    out, _ = quick
    where = out / "patterns"
    text = (out / "report.md").read_text()
    assert "## Pattern diagrams at the rubbernecking bottleneck" in text
    for name in patterns.PLAN_DIAGRAMS["quick"]:
        freq = pd.read_csv(where / f"{name}.csv")
        axes = list(freq.columns[: list(freq.columns).index("runs")])  # the diagram's cells
        table = pd.read_parquet(where / name / "sweep.parquet")
        counts = Counter()
        for r in table.to_dict("records"):
            label, _ = _summary_label(where / name / "runs" / r["run_id"])
            counts[(*(r[a] for a in axes), label)] += 1
        for (*cell, label), n in counts.items():
            row = freq[(freq[axes] == cell).all(axis=1)]
            assert len(row) == 1 and row.iloc[0][label] == n
        assert sum(counts.values()) == freq["runs"].sum() == len(table)
        assert f"(patterns/{name}.png)" in text
        assert (where / f"{name}.png").is_file()
    for fig in ("5a", "5b", "5c", "5d"):
        table = pd.read_parquet(where / "points" / f"fig{fig}" / "sweep.parquet")
        label, _ = _summary_label(where / "points" / f"fig{fig}" / "runs" / table["run_id"][0])
        assert f"| {fig} |" in text and f"{label} x1" in text
