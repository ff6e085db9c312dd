"""`sumo-iidm compare -c USER.sumocfg`: the user's own scenario, several models, several seeds."""

import hashlib
import xml.etree.ElementTree as ET

import numpy as np
import pandas as pd
import pytest

from sumo_iidm.cli import main
from sumo_iidm.plugin import compare
from sumo_iidm.plugin.options import Options
from sumo_iidm.record.detector_table import read_e1
from sumo_iidm.sumo import citynets
from sumo_iidm.units import to_kmh

END = 120.0  # s: the zipper's first vehicles arrive after about 60 s


@pytest.fixture(scope="module")
def zipper(tmp_path_factory):
    return citynets.build("zipper", tmp_path_factory.mktemp("nets"), seed=1)


def _digest(paths) -> dict:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in paths}


@pytest.fixture(scope="module")
def compared(zipper, tmp_path_factory):
    """2D-IIDM (the plugin) and SUMO's Krauss, seeds 1-2, 120 s, on 2 Dask workers."""
    out = tmp_path_factory.mktemp("cmp") / "out"
    files = [zipper.config, *zipper.routes, zipper.types, zipper.detectors]
    before = _digest(files)
    code = main(["compare", "-c", str(zipper.config), "--vtype", "private", "--models",
                 "2d-iidm,krauss", "--seeds", "1-2", "--end", repr(END), "--out", str(out)])  # fmt: skip
    return code, out, before, _digest(files)


@pytest.mark.slow
def test_every_run_completes_and_writes_its_outputs(compared):
    code, out, before, after = compared
    assert code == 0
    assert before == after  # the user's files are not modified
    for name in ("report.md", "runs.csv", "detectors.csv", "models.csv", "detectors.png"):
        assert (out / name).is_file(), name
    runs = pd.read_csv(out / "runs.csv")
    assert sorted(zip(runs["model"], runs["seed"])) == [("2d-iidm", 1), ("2d-iidm", 2),
                                                        ("krauss", 1), ("krauss", 2)]  # fmt: skip
    assert runs["complete"].all()
    for model, seed in zip(runs["model"], runs["seed"], strict=True):
        d = out / "runs" / model / f"seed-{seed}"
        assert (d / "summary.json").is_file() and (d / "outputs" / "e1.xml").is_file()
        assert (d / "outputs" / "tripinfo.xml").is_file()
    # Ours drive every private car; SUMO's models none (they are SUMO's own).
    ours = runs[runs["model"] == "2d-iidm"]
    sumo = runs[runs["model"] == "krauss"]
    assert (ours["controlled_vehicles"] == ours["inserted"]).all()
    assert (sumo["controlled_vehicles"] == 0).all()


@pytest.mark.slow
def test_sumos_model_is_set_on_every_member_in_copies(compared, zipper):
    """Krauss's runs load copies of the types file where each of the distribution's three
    members names carFollowModel="Krauss"; the bus keeps SUMO's default; the copy is what
    SUMO ran (its run.sumocfg names it)."""
    _, out, _, _ = compared
    copies = list((out / "runs" / "krauss" / "seed-1" / "variant" / "inputs").glob("*.xml"))
    assert len(copies) == 1
    vtypes = {v.get("id"): v.get("carFollowModel") for v in ET.parse(copies[0]).iter("vType")}
    members = {m[0] for m in citynets.PRIVATE_MEMBERS}
    assert {k for k, v in vtypes.items() if v == "Krauss"} == members
    assert vtypes[citynets.BUS] is None
    ran = ET.parse(out / "runs" / "krauss" / "seed-1" / "run.sumocfg").getroot()
    adds = ran.find(".//additional-files").get("value")
    assert copies[0].name in adds and zipper.types.name not in adds.replace(copies[0].name, "")


@pytest.mark.slow
def test_the_detector_table_is_the_mean_and_spread_over_seeds_of_sumos_xml(compared, zipper):
    """Recomputed from each run's E1 XML: flow, speed (intervals with vehicles, km/h) and
    occupancy are each the mean over intervals, then mean and sample standard deviation
    over the two seeds."""
    _, out, _, _ = compared
    table = pd.read_csv(out / "detectors.csv")
    assert set(table["detector"]) == set(zipper.detector_ids)
    assert set(table["model"]) == {"2d-iidm", "krauss"}
    for _, row in table.iterrows():
        per_seed = []
        for seed in (1, 2):
            e1 = read_e1(out / "runs" / row["model"] / f"seed-{seed}" / "outputs" / "e1.xml")
            e1 = e1[e1["id"] == row["detector"]]
            assert len(e1) == END / citynets.E1_PERIOD_S  # 60 s intervals
            moving = e1[e1["nVehContrib"] > 0]
            per_seed.append((e1["flow"].mean(), to_kmh(moving["speed"]).mean(),
                             e1["occupancy"].mean()))  # fmt: skip
        a = np.array(per_seed)
        for j, q in enumerate(("flow_veh_h", "speed_kmh", "occupancy_pct")):
            assert row[f"{q}_mean"] == pytest.approx(a[:, j].mean(), rel=1e-5), (row, q)
            assert row[f"{q}_sd"] == pytest.approx(a[:, j].std(ddof=1), rel=1e-5, abs=1e-6)
        assert row["flow_veh_h_mean"] > 0 and row["seeds"] == 2


@pytest.mark.slow
def test_the_model_table_and_the_report_name_what_ran(compared):
    _, out, _, _ = compared
    models = pd.read_csv(out / "models.csv")
    assert list(models["model"]) == ["2d-iidm", "krauss"]
    runs = pd.read_csv(out / "runs.csv")
    for _, row in models.iterrows():
        mine = runs[runs["model"] == row["model"]]
        assert row["arrivals_mean"] == pytest.approx(mine["arrivals"].mean())
        assert row["teleports_mean"] == pytest.approx(mine["teleports"].mean())
        assert row["travel_time_s_mean"] > 0
    text = (out / "report.md").read_text()
    assert 'carFollowModel="Krauss"' in text and "the plugin (2d-iidm)" in text
    assert "4 of 4 runs complete" in text


def test_match_params_gives_sumos_models_2d_iidms_parameters_and_mean_time_gap():
    """--match-params gives SUMO's models 2D-IIDM's a_max, b, d0, and as tau the mean of
    eq. (5)'s high-speed draw under the model's reading: U(T3, T4) under "range" (1.2 s),
    T3 + r*T4 under "literal" (1.65 s); IDM's delta is 4, Krauss' sigma 0.5."""
    from sumo_iidm.models import parameters

    attrs = compare.matched_attributes("IDM")
    assert attrs == {"accel": "0.8", "decel": "1.5", "tau": "1.2", "minGap": "2.0",
                     "delta": "4"}  # fmt: skip
    # The paper's T3 = 0.9 s and T4 = 1.5 s: (T3 + T4)/2 and T3 + T4/2.
    for reading, tau in (("range", 1.2), ("literal", 1.65)):
        got = compare.matched_attributes("Krauss", parameters("2d-iidm", {"time_gap": reading}))
        assert float(got["tau"]) == pytest.approx(tau), reading
        assert got["sigma"] == "0.5"


@pytest.mark.parametrize("argv, words", [
    (["--models", "2d-iidm,nosuch"], "unknown model 'nosuch'"),
    (["--vtype", "nosuch"], "no vType or vTypeDistribution 'nosuch'"),
    (["--seeds", "5-1"], "--seeds expects"),
    (["--seeds", "a"], "--seeds expects"),
    (["--models", "krauss,sumo-krauss"], "lists a model twice"),
    (["--end", "-3"], "--end must be"),
], ids=["model", "vtype", "range", "word", "twice", "end"])  # fmt: skip
def test_bad_input_is_one_line_exit_2_and_nothing_finished(zipper, tmp_path, capsys, argv,
                                                           words):  # fmt: skip
    base = {"--vtype": "private", "--models": "2d-iidm,krauss", "--seeds": "1-2"}
    for k, v in zip(argv[::2], argv[1::2], strict=True):
        base[k] = v
    args = ["compare", "-c", str(zipper.config), "--out", str(tmp_path / "out")]
    for k, v in base.items():
        args += [k, v]
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and words in err, err
    assert not (tmp_path / "out" / "report.md").exists()


def test_a_scenario_and_a_config_together_are_refused(zipper, tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["compare", "ring", "-c", str(zipper.config), "--out", str(tmp_path)])
    assert exc.value.code == 2
    assert "not allowed with" in capsys.readouterr().err


def test_a_missing_config_or_vtype_is_refused(zipper, tmp_path, capsys):
    assert main(["compare", "-c", str(tmp_path / "nosuch.sumocfg"), "--vtype", "private",
                 "--out", str(tmp_path / "a")]) == 2  # fmt: skip
    assert "no such .sumocfg file" in capsys.readouterr().err
    assert main(["compare", "-c", str(zipper.config), "--out", str(tmp_path / "b")]) == 2
    assert "needs --vtype" in capsys.readouterr().err



def test_override_step_runs_every_model_of_a_config_with_another_step_at_0_1_s(zipper,
                                                                               tmp_path):  # fmt: skip
    """A copy of the zipper's config naming a 0.5 s step (as SUMO's own A10KW does): refused
    run by run without --override-step, each run's reason naming it; with it both the
    plugin's and SUMO's model's runs complete at 0.1 s."""
    root = ET.parse(zipper.config).getroot()
    ET.SubElement(root.find("time"), "step-length").set("value", "0.5")
    cfg = zipper.config.parent / "half.sumocfg"  # beside the files it names
    ET.ElementTree(root).write(cfg)
    args = ["compare", "-c", str(cfg), "--vtype", "private", "--models", "2d-iidm,krauss",
            "--seeds", "1", "--end", "30", "--workers", "1"]  # fmt: skip
    assert main([*args, "--out", str(tmp_path / "refused")]) == 1
    refused = pd.read_csv(tmp_path / "refused" / "runs.csv")
    assert not refused["complete"].any()
    assert refused["reason"].str.contains("--override-step").all()
    assert main([*args, "--override-step", "--out", str(tmp_path / "out")]) == 0
    runs = pd.read_csv(tmp_path / "out" / "runs.csv")
    assert runs["complete"].all() and len(runs) == 2
    for model in ("2d-iidm", "krauss"):
        text = (tmp_path / "out" / "runs" / model / "seed-1" / "run.sumocfg").read_text()
        assert '<step-length value="0.1"/>' in text, model
    assert "`--override-step`" in (tmp_path / "out" / "report.md").read_text()

@pytest.mark.slow
def test_the_same_seed_gives_the_same_detector_data(compared, zipper, tmp_path):
    """A second comparison of 2D-IIDM at seed 1 writes the same E1 intervals, byte for byte
    (SUMO's header comment, which holds the date and the paths, aside)."""
    _, out, _, _ = compared
    again = tmp_path / "again"
    assert main(["compare", "-c", str(zipper.config), "--vtype", "private", "--models",
                 "2d-iidm", "--seeds", "1", "--end", repr(END), "--out", str(again)]) == 0  # fmt: skip

    def intervals(root):
        text = (root / "runs" / "2d-iidm" / "seed-1" / "outputs" / "e1.xml").read_text()
        return [ln for ln in text.splitlines() if ln.strip().startswith("<interval")]

    assert intervals(again) == intervals(out) and len(intervals(out)) > 0


def test_an_interval_without_vehicles_has_no_speed(tmp_path):
    """SUMO writes speed -1 for an interval in which no vehicle passed: it counts towards
    the mean flow and occupancy (0) but not the mean speed."""
    (tmp_path / "outputs").mkdir()
    (tmp_path / "outputs" / "e1.xml").write_text(
        '<detector>\n'
        '<interval begin="0.00" end="60.00" id="d" nVehContrib="0" flow="0.00" occupancy="0.00"'
        ' speed="-1.00" harmonicMeanSpeed="-1.00" length="-1.00" nVehEntered="0"/>\n'
        '<interval begin="60.00" end="120.00" id="d" nVehContrib="3" flow="180.00"'
        ' occupancy="4.00" speed="10.00" harmonicMeanSpeed="10.00" length="5.00"'
        ' nVehEntered="3"/>\n</detector>\n')  # fmt: skip
    got = compare.detector_means(tmp_path, ["e1.xml"]).set_index("detector").loc["d"]
    assert got["flow_veh_h"] == pytest.approx(90.0)
    assert got["occupancy_pct"] == pytest.approx(2.0)
    assert got["speed_kmh"] == pytest.approx(36.0)  # 10 m/s, the empty interval left out


def test_report_cells_keep_significant_digits_and_never_an_exponent():
    """A run's 3,363 arrivals read "3363" in report.md, not "3.36e+03"; small means keep
    three significant digits and spreads two."""
    nan = float("nan")
    assert compare._cell(3363.0, nan) == "3363"
    assert compare._cell(3363.0, 150.4) == "3363 ± 150"
    assert compare._cell(93.13, 2.345) == "93.1 ± 2.3"
    assert compare._cell(0.01234, 0.0041) == "0.0123 ± 0.0041"
    assert compare._cell(nan, 1.0) == "–"


def test_plan_decel_reaches_the_plugins_runs_and_is_checked(zipper, tmp_path):
    """`--plan-decel b` is the plugin's (its runs say so in report.md's model table), and a
    value other than vtype or b is refused by name before anything runs."""
    from sumo_iidm.errors import InputError

    p = compare.plan(zipper.config, ["private"], "2d-iidm,krauss", "1", tmp_path / "out",
                     options=Options(plan_decel="b"))  # fmt: skip
    assert p.options.plan_decel == "b"
    assert "decel = b" in compare.how(p, "2d-iidm")
    assert "decel = b" not in compare.how(p, "krauss")
    with pytest.raises(InputError, match="plan_decel"):
        compare.plan(zipper.config, ["private"], "2d-iidm", "1", tmp_path / "out",
                     options=Options(plan_decel="comfortable"))  # fmt: skip
    assert not (tmp_path / "out").exists()


def _factor(config) -> str | None:
    """collision.mingap-factor of a resolved run.sumocfg (None: SUMO's default)."""
    e = next(ET.parse(config).getroot().iter("collision.mingap-factor"), None)
    return None if e is None else e.get("value")


def test_min_gap_d0_counts_every_models_collisions_at_contact_and_is_checked(zipper, tmp_path):
    """`--min-gap d0` is the plugin's (its runs say so in report.md's model table), and then
    every model's runs count collisions at contact (collision.mingap-factor 0 in each
    resolved config), so that the models' collisions are counted alike. The default leaves
    SUMO's factor as it is; a value other than half or d0 is refused by name before
    anything runs."""
    import json

    from sumo_iidm.errors import InputError

    p = compare.plan(zipper.config, ["private"], "2d-iidm,krauss", "1", tmp_path / "out",
                     end=2.0, options=Options(min_gap="d0"))  # fmt: skip
    assert "minGap = d0" in compare.how(p, "2d-iidm")
    assert "minGap" not in compare.how(p, "krauss")
    rows = compare.compare(p, workers=1, progress=False)
    assert all(r["complete"] for r in rows), rows
    for model in ("2d-iidm", "krauss"):
        assert _factor(p.run_dir(model, 1) / "run.sumocfg") == "0", model
    assert "collisions counted at contact for every model" in (p.out / "report.md").read_text()
    summary = json.loads((p.run_dir("2d-iidm", 1) / "summary.json").read_text())
    assert summary["min_gap"] == "d0"
    half = compare.plan(zipper.config, ["private"], "krauss", "1", tmp_path / "half", end=2.0)
    assert compare.run_one(half, "krauss", 1)["complete"]
    assert _factor(half.run_dir("krauss", 1) / "run.sumocfg") is None
    with pytest.raises(InputError, match="min_gap"):
        compare.plan(zipper.config, ["private"], "2d-iidm", "1", tmp_path / "bad",
                     options=Options(min_gap="tight"))  # fmt: skip
    assert not (tmp_path / "bad").exists()
