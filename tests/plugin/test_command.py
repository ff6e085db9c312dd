"""`sumo-iidm sumo`: bad input is one line and exit code 2; a complete run says so."""

import json
import xml.etree.ElementTree as ET

import pytest

from sumo_iidm.cli import main
from sumo_iidm.plugin import examples

ROUTES = """<routes>
    <vType id="car" length="5" minGap="2" accel="0.8" decel="1.5" speedDev="0">{params}</vType>
    <vType id="spare" length="5" minGap="2"><param key="sumo-iidm.model" value="2d-iidm"/></vType>
    <route id="r" edges="m1 m2"/>
    <flow id="cars" type="car" route="r" begin="0" end="20" vehsPerHour="1800" departSpeed="max"/>
</routes>
"""
CONFIG = """<configuration>
    <input><net-file value="{net}"/><route-files value="r.rou.xml"/></input>
    <time><end value="{end}"/>{step}</time>
</configuration>
"""
MODEL = '<param key="sumo-iidm.model" value="{model}"/>'


IIDM = MODEL.format(model="2d-iidm")


def scenario(tmp_path, params=IIDM, step=0.1, net=None, end=30):
    d = tmp_path / "in"
    d.mkdir(exist_ok=True)
    (d / "r.rou.xml").write_text(ROUTES.format(params=params))
    step_xml = "" if step is None else f'<step-length value="{step}"/>'
    net = net or examples.net_path("motorway")
    (d / "my.sumocfg").write_text(CONFIG.format(net=net, end=end, step=step_xml))
    return d / "my.sumocfg"


def run_cli(capsys, *args):
    code = main(["sumo", *map(str, args)])
    return code, capsys.readouterr().err


def test_a_run_completes_and_reports_what_it_controlled(tmp_path, capsys):
    cfg = scenario(tmp_path, step=None)
    code, err = run_cli(capsys, "-c", cfg, "--seed", "2", "--out", tmp_path / "out")
    assert code == 0, err
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["complete"] and s["status"] == "complete"
    assert s["controlled_vehicles"] == s["controlled_per_vtype"]["car"] > 5
    assert s["controlled_vehicle_steps"] > 100 * s["controlled_vehicles"]
    assert s["overridden_speeds"] == 0
    assert s["collisions"]["events"] == 0 and s["teleports"]["all"] == 0
    assert s["sumo_statistics"]["vehicles_inserted"] == s["controlled_vehicles"]
    # No step length in the config: 0.1 s set, with a warning; the idle vType is a warning.
    assert any("step-length" in w for w in s["warnings"])
    assert any("'spare'" in w and "departed" in w for w in s["warnings"])
    # The resolved configuration runs again in plain SUMO, at the plugin's step and update.
    text = (tmp_path / "out" / "run.sumocfg").read_text()
    assert '<step-length value="0.1"/>' in text and "ballistic" in text



def _strict(name):
    raise ValueError(f"summary.json holds {name}, which strict JSON has not")


def test_summary_json_is_strict_json_with_a_zone_to_the_lanes_end_and_the_options(
    tmp_path, capsys
):
    """A rubbernecking zone without START:END runs to the lane's end: summary.json writes
    its end_m as null, not Infinity (which jq and JavaScript reject), and records the
    run's options."""
    cfg = scenario(tmp_path, end=10)
    code, err = run_cli(capsys, "-c", cfg, "--rubberneck", "m1:0.1:0.3", "--plan-decel", "b",
                        "--out", tmp_path / "out")  # fmt: skip
    assert code == 0, err
    s = json.loads((tmp_path / "out" / "summary.json").read_text(), parse_constant=_strict)
    assert s["rubberneck"] == [{"edge": "m1", "gamma": 0.1, "phi": 0.3, "start_m": 0.0,
                                "end_m": None}]  # fmt: skip
    assert s["plan_decel"] == "b" and s["right_of_way"] == "junctions" and s["cooperate"]
    assert s["min_gap"] == "half"
    assert "collision.mingap-factor" not in (tmp_path / "out" / "run.sumocfg").read_text()


def test_min_gap_d0_reaches_the_plugin_and_counts_collisions_at_contact(tmp_path, capsys):
    """`--min-gap d0`: the summary records it, the resolved config counts collisions at
    contact (collision.mingap-factor 0), and no warning asks for that factor."""
    cfg = scenario(tmp_path, end=10)
    code, err = run_cli(capsys, "-c", cfg, "--min-gap", "d0", "--out", tmp_path / "out")
    assert code == 0, err
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["complete"] and s["min_gap"] == "d0"
    assert '<collision.mingap-factor value="0"/>' in (tmp_path / "out" / "run.sumocfg").read_text()
    assert not any("mingap-factor" in w for w in s["warnings"]), s["warnings"]
    with pytest.raises(SystemExit) as refused:  # argparse's choices: one line, exit 2
        run_cli(capsys, "-c", cfg, "--min-gap", "tight", "--out", tmp_path / "bad")
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert refused.value.code == 2 and "--min-gap" in err and not (tmp_path / "bad").exists()


def test_a_config_with_another_step_runs_at_the_models_step_only_when_asked(tmp_path, capsys):
    """A config naming 1 s is refused, the message naming the way out; with
    --override-step it runs at 0.1 s, every vehicle, and the summary says so."""
    cfg = scenario(tmp_path, step=1.0)
    code, err = run_cli(capsys, "-c", cfg, "--out", tmp_path / "refused")
    assert code == 2 and "--override-step" in err, err
    code, err = run_cli(capsys, "-c", cfg, "--override-step", "--seed", "1",
                        "--out", tmp_path / "out")  # fmt: skip
    assert code == 0, err
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["complete"] and s["steps"] == 300  # 30 s at 0.1 s, not 30 steps of 1 s
    assert any("step-length 1 s" in w and "--override-step" in w for w in s["warnings"])
    text = (tmp_path / "out" / "run.sumocfg").read_text()
    assert '<step-length value="0.1"/>' in text


def test_gzipped_files_and_sumos_clock_times_are_read_as_sumo_reads_them(tmp_path, capsys):
    """Real scenarios ship a .net.xml.gz and route files gzipped, and write times as
    H:M:S (SUMO's own fokr_bs_demo: begin "15:0:0"). Both are read; the copies the plugin
    writes of a gzipped file are plain XML."""
    import gzip

    cfg = scenario(tmp_path, step=None, end="0:0:30")
    d = cfg.parent
    net = d / "n.net.xml.gz"
    net.write_bytes(gzip.compress(examples.net_path("motorway").read_bytes()))
    routes = d / "r.rou.xml.gz"
    routes.write_bytes(gzip.compress((d / "r.rou.xml").read_bytes()))
    text = cfg.read_text().replace(str(examples.net_path("motorway")), net.name)
    cfg.write_text(text.replace('"r.rou.xml"', '"r.rou.xml.gz"')
                   .replace("<time>", '<time><begin value="0:0:0"/>'))  # fmt: skip
    code, err = run_cli(capsys, "-c", cfg, "--vtype", "car=2d-iidm", "--flow", "cars=900",
                        "--seed", "1", "--out", tmp_path / "out")  # fmt: skip
    assert code == 0, err
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["complete"] and s["steps"] == 300 and s["controlled_vehicles"] > 0
    copy = tmp_path / "out" / "inputs" / "r.rou.xml"  # --flow rewrote it: unzipped
    assert 'vehsPerHour="900.0"' in copy.read_text()
    # A time SUMO would not read is one line, exit 2.
    cfg.write_text(cfg.read_text().replace('value="0:0:30"', 'value="half past"'))
    code, err = run_cli(capsys, "-c", cfg, "--out", tmp_path / "bad")
    assert code == 2 and "end 'half past'" in err and "not a time" in err, err

@pytest.mark.parametrize(
    "case, words",
    [
        ("missing", ["does not exist"]),
        ("malformed config", ["not valid XML"]),
        ("malformed net", ["network"]),
        ("no model", ["no vehicle type", "maps to a model"]),
        ("unknown model", ["'car'", "unknown model", "3d-idm"]),
        ("bad parameter", ["'car'", "T3", "number"]),
        ("step length", ["step-length 1", "0.1"]),
        ("unwritable", ["cannot write"]),
        ("unknown vtype", ["--vtype", "lorry"]),
    ],
)
def test_bad_input_is_one_line_exit_2_and_nothing_finished(tmp_path, capsys, case, words):
    out = tmp_path / "out"
    cfg = scenario(tmp_path)
    extra = []
    if case == "missing":
        cfg = tmp_path / "nowhere.sumocfg"
    elif case == "malformed config":
        cfg.write_text("<configuration><input>")
    elif case == "malformed net":
        bad = tmp_path / "bad.net.xml"
        bad.write_text("<net><edge")
        cfg = scenario(tmp_path, net=bad)
    elif case == "no model":
        cfg = scenario(tmp_path, params="")
        (cfg.parent / "r.rou.xml").write_text(
            (cfg.parent / "r.rou.xml").read_text().replace("sumo-iidm.model", "other.key")
        )
    elif case == "unknown model":
        cfg = scenario(tmp_path, params=MODEL.format(model="3d-idm"))
    elif case == "bad parameter":
        cfg = scenario(tmp_path, params=MODEL.format(model="2d-iidm")
                       + '<param key="sumo-iidm.T3" value="slow"/>')  # fmt: skip
    elif case == "step length":
        cfg = scenario(tmp_path, step=1.0)
    elif case == "unwritable":
        (tmp_path / "file").write_text("")
        out = tmp_path / "file" / "out"
    elif case == "unknown vtype":
        extra = ["--vtype", "lorry=2d-iidm"]
    code, err = run_cli(capsys, "-c", cfg, *extra, "--out", out)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert all(w in lines[0] for w in words), lines[0]
    summary = out / "summary.json"
    assert not summary.exists() or not json.loads(summary.read_text())["complete"]


def test_bundled_examples_run_by_name_and_their_outputs_land_under_out(tmp_path, capsys):
    code, err = run_cli(capsys, "-c", "mixed", "--end", "120", "--seed", "1", "--out", tmp_path)
    assert code == 0, err
    s = json.loads((tmp_path / "summary.json").read_text())
    # The vTypeDistribution draws 2D-IIDM with probability 0.3: over the ~80 vehicles of
    # 120 s the binomial standard deviation is 0.05, so 0.15-0.45 is three of them.
    n = s["sumo_statistics"]["vehicles_inserted"]
    share = s["controlled_vehicles"] / n
    assert n > 60 and 0.15 < share < 0.45, (s["controlled_vehicles"], n)
    assert (tmp_path / "outputs" / "motorway.e1.xml").is_file()
    # ...and the example's own folder got nothing.
    assert not list(examples.scenario_path("mixed").parent.glob("*.e1.xml"))


@pytest.mark.slow
def test_mixed_traffic_is_as_safe_as_sumos_own_models_on_the_same_run(tmp_path, capsys):
    """`mixed` whole (700 s, 400 vehicles, 30 % 2D-IIDM among Krauss), then its resolved
    run.sumocfg in plain SUMO, where SUMO's IDM drives the 2D-IIDM vType: no collisions, no
    speed SUMO overrode (the motorway has no junction with foes), and no more emergency
    brakings than SUMO's own models (measured, seeds 1-10: 0 in both)."""
    import subprocess
    import xml.etree.ElementTree as ET

    from sumo_iidm.sumo.tools import sumo_binary

    code, err = run_cli(capsys, "-c", "mixed", "--seed", "3", "--out", tmp_path / "plugin")
    assert code == 0, err
    s = json.loads((tmp_path / "plugin" / "summary.json").read_text())
    assert s["complete"] and s["controlled_vehicles"] > 80
    assert s["collisions"]["events"] == 0 and s["teleports"]["all"] == 0
    assert s["overridden_speeds"] == 0 and s["safe_mode_steps"] == 0
    plain = tmp_path / "plain.xml"
    subprocess.run([sumo_binary(False), "-c", str(tmp_path / "plugin" / "run.sumocfg"),
                    "--statistic-output", str(plain), "--no-warnings", "true",
                    "--error-log", str(tmp_path / "plain.log"), "--tripinfo-output",
                    str(tmp_path / "plain.trips.xml"), "--collision-output",
                    str(tmp_path / "plain.collisions.xml")], check=True)  # fmt: skip
    own = ET.parse(plain).getroot().find("safety").attrib
    assert int(own["collisions"]) == 0
    assert s["sumo_statistics"]["emergencyBraking"] <= int(own["emergencyBraking"])
    assert s["emergency_brakings_applied"] == 0  # never beyond emergencyDecel (the cap)


@pytest.mark.parametrize("end", [30, None], ids=["with-end", "no-end"])
def test_edge_data_without_an_end_of_its_own_loads_and_is_written(tmp_path, capsys, end):
    """An edgeData output without begin or end ends with the simulation, as in SUMO's own
    A10KW scenario. The load check that ran SUMO to `--end BEGIN` made SUMO reject it ("End
    before or at begin for meandata dump"); one with a later begin of its own, a warm-up
    left out, must load too."""
    cfg = scenario(tmp_path, end=30 if end else -1)
    if end is None:
        cfg.write_text(cfg.read_text().replace('<end value="-1"/>', ""))
    add = cfg.parent / "edges.add.xml"
    add.write_text('<additional><edgeData id="all" file="edges.xml"/>'
                   '<edgeData id="late" begin="10" file="late.xml"/></additional>')  # fmt: skip
    text = cfg.read_text().replace('<route-files value="r.rou.xml"/>',
                                   '<route-files value="r.rou.xml"/>'
                                   '<additional-files value="edges.add.xml"/>')  # fmt: skip
    cfg.write_text(text)
    code, err = run_cli(capsys, "-c", cfg, "--out", tmp_path / "out")
    assert code == 0, err
    assert json.loads((tmp_path / "out" / "summary.json").read_text())["complete"]
    for name in ("edges.xml", "late.xml"):
        intervals = list(ET.parse(cfg.parent / name).getroot().iter("interval"))
        assert intervals and all(float(i.get("end")) > float(i.get("begin")) for i in intervals)
