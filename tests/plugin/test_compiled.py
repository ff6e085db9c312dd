"""The compiled libsumo calls (sumo/compiled.py, sumo/_batch.cpp): the same readings and the
same driving as libsumo's Python getters, and a plain fallback where they cannot be built.

The tests that need the compiled module skip, saying so, on a machine without a C++
compiler; where there is one, the module must build and load.
"""

import hashlib
import shutil

import numpy as np
import pytest

from sumo_iidm.sumo import citynets, compiled

pytestmark = pytest.mark.filterwarnings("ignore:vType .* minGap:UserWarning")


def _module():
    """The compiled module, fresh; skips without a compiler, fails if one cannot build it."""
    compiled.load.cache_clear()
    if shutil.which("c++") is None:
        pytest.skip("no C++ compiler (c++) on this machine: the plugin reads from Python")
    module = compiled.load()
    assert module is not None, compiled.reason()
    return module


@pytest.fixture
def fresh_load():
    """load() with no memory of an earlier call, before and after the test."""
    compiled.load.cache_clear()
    yield compiled.load
    compiled.load.cache_clear()


def _city_args(city, end):
    return ["-c", str(city.config), "--step-length", "0.1", "--step-method.ballistic", "true",
            "--collision.check-junctions", "true", "--seed", "1", "--end", str(end)]  # fmt: skip


def test_the_compiled_calls_read_what_libsumos_getters_read(tmp_path, sumo_simulation):
    """Speeds, lane positions, lanes, allowed speeds, lengths and route ids of every vehicle
    on the road (buses of SUMO's own model too), the limits of the lanes they are on, the
    vehicles on the road that the plugin does not drive, and the states of the lights
    asked for (all, or every second one), bit for bit, through 300 s of the small city; an
    unchanged lane, route or state is the very object it was compared with, and the lane
    and light changes are the indices where they differ."""
    module = _module()
    city = citynets.build("city", tmp_path, seed=1)
    import libsumo._libsumo as raw

    checked = kept = changed = others = switched = 0
    with sumo_simulation(_city_args(city, 300), seed=1, vtypes={"private": "2d-iidm"}) as (
        api, plugin,
    ):  # fmt: skip
        before: list[str] = []
        routes: list[str] = []
        tls = list(api.trafficlight.getIDList())
        states = [""] * len(tls)
        while api.simulation.getTime() < 300.0:
            api.simulationStep()
            plugin.step()
            ids = list(api.vehicle.getIDList())
            n = len(ids)
            v, pos, allowed = np.empty(n), np.empty(n), np.empty(n)
            old = before if len(before) == n else []
            lanes, moved = module.read(ids, old, v, pos)
            module.allowed_speeds(ids, allowed)
            lengths = np.empty(n)
            module.lengths(ids, lengths)
            assert lengths.tolist() == [raw.vehicle_getLength(i) for i in ids]
            assert v.tobytes() == np.array([raw.vehicle_getSpeed(i) for i in ids]).tobytes()
            assert (
                pos.tobytes() == np.array([raw.vehicle_getLanePosition(i) for i in ids]).tobytes()
            )
            assert (
                allowed.tobytes()
                == np.array([raw.vehicle_getAllowedSpeed(i) for i in ids]).tobytes()
            )
            assert lanes == [raw.vehicle_getLaneID(i) for i in ids]
            assert moved == [k for k, lane in enumerate(old) if lane != lanes[k]]
            for k, lane in enumerate(old):
                if lane == lanes[k]:
                    assert lanes[k] is lane
                    kept += 1
                else:
                    changed += 1
            limits = np.empty(n)
            module.lane_max_speeds(lanes, limits)
            assert limits.tolist() == [raw.lane_getMaxSpeed(ln) for ln in lanes]
            old_routes = routes if len(routes) == n else []
            routes = module.route_ids(ids, old_routes)
            assert routes == [raw.vehicle_getRouteID(i) for i in ids]
            assert all(a is b for a, b in zip(routes, old_routes) if a == b)
            not_mine = module.others(plugin.V.slot)
            assert not_mine == [i for i in ids if i not in plugin.V.slot]
            was = list(states)
            which = list(range(0, len(tls), 2)) if n % 2 else list(range(len(tls)))
            switch = module.light_states(tls, states, which)
            assert [states[k] for k in which] == [
                raw.trafficlight_getRedYellowGreenState(tls[k]) for k in which
            ]
            assert switch == [k for k in which if was[k] != states[k]]
            assert all(a is b for a, b in zip(states, was) if a == b)
            assert all(states[k] is was[k] for k in range(len(tls)) if k not in which)
            checked += n
            others += len(not_mine)
            switched += len(switch)
            before = lanes
    assert checked > 50_000 and kept > 10_000 and changed > 100, (checked, kept, changed)
    assert 0 < others < checked, (others, checked)
    assert len(tls) < switched < 3000 * len(tls) / 10, (switched, len(tls))


def test_set_speeds_commands_exactly_the_vehicles_whose_speed_changed(tmp_path,
                                                                      sumo_simulation):  # fmt: skip
    module = _module()
    city = citynets.build("grid_priority", tmp_path, seed=1)
    with sumo_simulation(_city_args(city, 100), seed=1) as (api, _):
        while api.vehicle.getIDCount() < 20:
            api.simulationStep()
        ids = list(api.vehicle.getIDList())
        n = len(ids)
        for vid in ids:
            api.vehicle.setSpeedMode(vid, 32)  # SUMO applies a commanded speed as it is
        v = np.array([api.vehicle.getSpeed(i) for i in ids])
        v_next = np.maximum(v - 0.05, 0.0)
        sent = v_next.copy()
        changed = np.arange(n) % 3 == 0
        sent[changed] += 1.0
        sent[1] = np.nan  # never commanded: always sent
        assert module.set_speeds(ids, v_next, sent) == int(changed.sum()) + 1
        api.simulationStep()
        got = np.array([api.vehicle.getSpeed(i) for i in ids])
        commanded = changed.copy()
        commanded[1] = True
        assert np.allclose(got[commanded], v_next[commanded], atol=1e-9)
        # the others drove on SUMO's own model: not at the speed they were not sent
        assert not np.allclose(got[~commanded], v_next[~commanded], atol=1e-9)


def test_sumos_errors_are_raised_as_libsumos_exception_and_bad_arrays_are_refused(
    tmp_path, sumo_simulation
):
    module = _module()
    city = citynets.build("grid_priority", tmp_path, seed=1)
    with sumo_simulation(_city_args(city, 100), seed=1) as (api, _):
        api.simulationStep()
        with pytest.raises(api.TraCIException, match="'nope' is not known"):
            module.read(["nope"], [], np.empty(1), np.empty(1))
        with pytest.raises(api.TraCIException, match="'nope' is not known"):
            module.set_speeds(["nope"], np.ones(1), np.zeros(1))
        with pytest.raises(api.TraCIException, match="'nope' is not known"):
            module.light_states(["nope"], [""], [0])
    with pytest.raises(IndexError, match="out of range"):
        module.light_states(["a"], [""], [1])
    with pytest.raises(ValueError, match="one state for each light"):
        module.light_states(["a"], [], [0])
    with pytest.raises(TypeError, match="float64"):
        module.read(["a", "b"], [], np.empty(1), np.empty(2))
    with pytest.raises(TypeError, match="dict"):
        module.others(["a"])
    with pytest.raises(TypeError, match="float64"):
        module.set_speeds(["a"], np.zeros(1, dtype=np.float32), np.zeros(1))


def _drive(api, plugin, end):
    """A digest of every step's commanded speeds, slot ids and leaders, and the counts."""
    h = hashlib.sha256()
    while api.simulation.getTime() < end:
        api.simulationStep()
        plugin.step()
        f = plugin.last
        h.update(f.v_next.tobytes())
        h.update(f.d.tobytes())
        h.update("|".join(f.ids).encode())
        h.update("|".join(f.leaders).encode())
    return h.hexdigest(), plugin.counts.summary()


def test_a_city_drives_the_same_bits_with_the_compiled_calls_and_without(
    tmp_path, sumo_simulation, monkeypatch, fresh_load
):
    _module()
    city = citynets.build("city", tmp_path, seed=1)
    runs = {}
    for setting in ("1", "0"):
        monkeypatch.setenv(compiled.ENV, setting)
        fresh_load.cache_clear()
        with sumo_simulation(_city_args(city, 400), seed=1, vtypes={"private": "2d-iidm"}) as (
            api, plugin,
        ):  # fmt: skip
            assert plugin.calls == ("compiled" if setting == "1" else f"python: {compiled.ENV}=0")
            runs[setting] = _drive(api, plugin, 400.0)
    assert runs["1"][1]["controlled_vehicle_steps"] > 20_000
    assert runs["1"] == runs["0"]


def test_without_a_compiler_nothing_is_built_and_the_reason_is_told(tmp_path, monkeypatch,
                                                                     fresh_load):  # fmt: skip
    monkeypatch.setenv("SUMO_IIDM_CACHE", str(tmp_path / "cache"))
    monkeypatch.setenv("CXX", str(tmp_path / "no-such-compiler"))
    assert fresh_load() is None
    assert compiled.reason().startswith("no C++ compiler")
    # a compiler that fails: the reason, and no module left behind in the cache
    monkeypatch.setenv("CXX", shutil.which("false"))
    fresh_load.cache_clear()
    assert fresh_load() is None
    assert compiled.reason().startswith("the C++ build failed")
    assert not [p for p in (tmp_path / "cache").rglob("*") if p.is_file()]
    # an install without the source (a packaging error): said, not raised
    monkeypatch.setattr(compiled, "SOURCE", tmp_path / "missing" / "_batch.cpp")
    fresh_load.cache_clear()
    assert fresh_load() is None
    assert compiled.reason().startswith("no _batch.cpp")


def test_a_built_module_is_loaded_again_without_building(tmp_path, monkeypatch, fresh_load):
    if shutil.which("c++") is None:
        pytest.skip("no C++ compiler (c++) on this machine")
    monkeypatch.setenv("SUMO_IIDM_CACHE", str(tmp_path / "cache"))
    assert fresh_load() is not None, compiled.reason()
    built = [p for p in (tmp_path / "cache").rglob("_batch*") if p.is_file()]
    assert len(built) == 1

    builds = []
    build = compiled._build
    monkeypatch.setattr(compiled, "_build", lambda *a: builds.append(a) or build(*a))
    fresh_load.cache_clear()
    assert fresh_load() is not None, compiled.reason()
    assert builds == []
    # another source, compiler or libsumo is another key: built anew
    monkeypatch.setattr(compiled, "_key", lambda *a: "another")
    fresh_load.cache_clear()
    assert fresh_load() is not None, compiled.reason()
    assert len(builds) == 1
    assert (tmp_path / "cache" / "compiled" / "another").is_dir()
