import dataclasses
import xml.etree.ElementTree as ET
from contextlib import contextmanager
from pathlib import Path

import pytest

from sumo_iidm import io
from sumo_iidm.plugin import Plugin, compare, run, sumocfg
from sumo_iidm.plugin.assign import Choice
from sumo_iidm.sumo import citynets
from sumo_iidm.sumo.tools import sumo_binary

CITY_SEED = 1  # the seed of the city scenarios' runs
SUBLANE = ":sublane"  # a scenario name's suffix: its config with SUMO's sublane model
LATERAL_RESOLUTION = 0.8  # m, the sublane width of the ":sublane" variants


@contextmanager
def simulation(args, **plugin_options):
    """A libsumo simulation with a Plugin, the way a user's own loop would hold them."""
    import libsumo

    libsumo.start([sumo_binary(False), *args, "--no-warnings", "true"])
    plugin = None
    try:
        plugin = Plugin(libsumo, **plugin_options)
        yield libsumo, plugin
    finally:
        if plugin is not None:
            plugin.detach()
        libsumo.close()


@pytest.fixture
def sumo_simulation():
    return simulation


# ---- the city scenarios (sumo_iidm.sumo.citynets) and their runs, once per session -------------


def with_sublanes(city: citynets.CityScenario) -> citynets.CityScenario:
    """The scenario with its config's copy that turns on SUMO's sublane model, as a user's
    config would (`processing/lateral-resolution`)."""
    root = ET.parse(city.config).getroot()
    proc = root.find("processing")
    if proc is None:
        proc = ET.SubElement(root, "processing")
    ET.SubElement(proc, "lateral-resolution", value=repr(LATERAL_RESOLUTION))
    config = city.config.with_name(city.config.stem + "_sublane.sumocfg")
    io.atomic_write(config, ET.tostring(root, encoding="unicode"))
    return dataclasses.replace(city, config=config)


@pytest.fixture(scope="session")
def cities(tmp_path_factory):
    """name -> the scenario built at seed 1; "NAME:sublane" is NAME with the sublane model."""
    root = tmp_path_factory.mktemp("cities")
    built = {}

    def get(name):
        if name not in built:
            base = name.removesuffix(SUBLANE)
            city = citynets.build(base, root, seed=CITY_SEED)
            built[name] = with_sublanes(city) if name != base else city
        return built[name]

    return get


@pytest.fixture(scope="session")
def run_root(tmp_path_factory):
    return tmp_path_factory.mktemp("city_runs")


def city_run(city, kind: str, out: Path, seed: int = CITY_SEED) -> dict:
    """One run of `city` and its summary.json. kind: "plugin" (the distribution "private"
    driven by 2D-IIDM), "plugin_idm" (by the package's IDM at SUMO's mapped IDM's T) or
    "idm" (SUMO's IDM in the members' place, 2D-IIDM's parameters mapped as `compare
    --match-params` maps them)."""
    if kind == "plugin":
        req = sumocfg.Request(str(city.config), out, mapping={"private": Choice("2d-iidm")},
                              seed=seed, redirect=True)  # fmt: skip
    elif kind == "plugin_idm":
        T = float(compare.matched_attributes("IDM")["tau"])
        req = sumocfg.Request(str(city.config), out, mapping={"private": Choice("idm")},
                              settings={"private": {"T": T}}, seed=seed, redirect=True)  # fmt: skip
    else:
        return sumo_idm_run(city.config, ["private"], out, seed)
    return run.run(req)


def sumo_idm_run(config, vtypes, out: Path, seed: int, end: float | None = None,
                 override_step: bool = False) -> dict:  # fmt: skip
    """`config` run by SUMO with its `vtypes` (vTypes or distributions) on SUMO's IDM, 2D-IIDM's
    parameters mapped as `compare --match-params` maps them; the run's summary.json."""
    inputs = compare.read_inputs(config)
    members = compare.members(inputs, list(vtypes))
    cfg = compare.variant(inputs, out.with_name(out.name + "_files"), members, "IDM",
                          compare.matched_attributes("IDM"))  # fmt: skip
    return run.run(sumocfg.Request(str(cfg), out, seed=seed, end=end, redirect=True,
                                   require_model=False, override_step=override_step))  # fmt: skip


@pytest.fixture(scope="session")
def game_dir() -> Path:
    """The scenarios the eclipse-sumo wheel ships under tools/game (skip where absent)."""
    try:
        import sumo
    except ImportError:
        pytest.skip("no eclipse-sumo wheel: its tools/game scenarios are absent")
    d = Path(sumo.SUMO_HOME) / "tools" / "game"
    if not d.is_dir():
        pytest.skip("this eclipse-sumo wheel ships no tools/game scenarios")
    return d


@pytest.fixture(scope="session")
def run_sumo_idm():
    """`sumo_idm_run`, for tests of other scenarios than the city ones."""
    return sumo_idm_run


@pytest.fixture(scope="session")
def run_city():
    """`city_run`, for tests that run a scenario at other seeds."""
    return city_run


def _run_name(name: str, kind: str) -> str:
    return f"{name.replace(':', '_')}_{kind}"


@pytest.fixture(scope="session")
def runs(cities, run_root):
    """(scenario, "plugin" | "plugin_idm" | "idm") -> the run's summary.json, each run once."""
    done = {}

    def get(name, kind):
        key = (name, kind)
        if key not in done:
            done[key] = city_run(cities(name), kind, run_root / _run_name(name, kind))
        return done[key]

    return get


@pytest.fixture(scope="session")
def run_dirs(runs, run_root):
    """(scenario, kind) -> the directory of that run (run first if need be)."""

    def get(name, kind):
        runs(name, kind)
        return run_root / _run_name(name, kind)

    return get
