"""The plugin's options (plugin/options.py): one record, checked once, before SUMO is touched."""

import math

import pytest

from sumo_iidm.cli import main
from sumo_iidm.errors import InputError
from sumo_iidm.plugin import Options, Plugin


class Untouchable:
    """An api that fails any use: a refusal must come before the plugin talks to SUMO."""

    def __getattr__(self, name):
        raise AssertionError(f"the plugin used api.{name} before checking its options")


@pytest.mark.parametrize(
    ("name", "value"),
    [
        ("lookahead", 0.0),
        ("lookahead", -5.0),
        ("lookahead", math.inf),
        ("lookahead", math.nan),
        ("right_of_way", "sometimes"),
        ("plan_decel", "comfortable"),
        ("min_gap", "tight"),
        ("jm_advance", "1"),
    ],
)
def test_a_bad_option_is_refused_by_name_before_sumo_is_touched(name, value):
    with pytest.raises(InputError, match=name):
        Plugin(Untouchable(), seed=1, **{name: value})


def test_the_record_normalises_what_it_is_given_and_names_what_differs():
    """A list of zones becomes a tuple (the record is immutable and hashable, as Dask's
    task keys and the compare Plan need), and `differs` names exactly the options not at
    their defaults, which `compare` without -c refuses."""
    o = Options(rubberneck=[], lookahead=300, cooperate=0, min_gap="d0")
    assert o.rubberneck == () and isinstance(o.lookahead, float) and o.cooperate is False
    assert hash(o) == hash(Options(lookahead=300.0, cooperate=False, min_gap="d0"))
    assert o.differs() == ["lookahead", "cooperate", "min_gap"]
    assert Options().differs() == []
    assert set(o.keywords()) == {
        "rubberneck", "lookahead", "cooperate", "right_of_way", "plan_decel", "min_gap",
        "jm_advance",
    }  # fmt: skip


@pytest.mark.parametrize(
    "argv",
    [
        ["compare", "ring", "--min-gap", "d0"],
        ["compare", "ring", "--plan-decel", "b"],
        ["compare", "ring", "--jm-advance", "vtype"],
    ],
    ids=["min-gap", "plan-decel", "jm-advance"],
)
def test_the_plugins_settings_without_a_config_are_refused_in_one_line(argv, tmp_path, capsys):
    """`compare` of a TOML scenario runs no plugin: its SUMO settings go with -c only."""
    out = tmp_path / "out"
    code = main([*argv, "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and argv[2] in err[0], err
    assert not out.exists()


def test_a_lookahead_of_zero_is_refused_in_one_line(tmp_path, capsys):
    out = tmp_path / "out"
    code = main(["sumo", "-c", "motorway", "--lookahead", "0", "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "--lookahead" in err[0], err
    assert not out.exists()
