"""The OpenACC reader: layout, the gap rule, and one-line errors for bad input."""

from pathlib import Path

import numpy as np
import pytest

from sumo_iidm.cli import main
from sumo_iidm.data.openacc import (
    MAX_INTERP_GAP_S,
    fill_short_gaps,
    pair_segments,
    read_run,
)

DATA = Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "openacc"
REAL = sorted(DATA.glob("*.csv")) if DATA.is_dir() else []
needs_data = pytest.mark.skipif(not REAL, reason=f"OpenACC data not found at {DATA}")


def write_platoon_csv(path, t, speeds, spacings, extra=False, time0=5370.0):
    """An OpenACC-style file; NaN becomes an empty cell. `extra` adds JRC-original columns."""
    cols = [f"Speed{n}" for n in speeds] + [f"IVS{n}" for n in spacings]
    data = [*speeds.values(), *spacings.values()]
    if extra:
        cols = ["Lat1", *cols, "Driver2", "E3"]
        data = [np.full(t.size, 47.1), *data, np.ones(t.size), np.full(t.size, 300.5)]
    lines = [
        "Date,9,10,2019",
        "Vehicle_order,SKODA_TARGET,TESLA_MODELX,TESLA_MODEL3,",
        f"Number_of_vehicles,{max(speeds)}",
        "ACC,0",
        "Distance_setting,",
        ",".join(["Time", *cols]),
    ]
    for i, ti in enumerate(t):
        cells = ["" if np.isnan(c[i]) else f"{c[i]:.10f}" for c in data]
        lines.append(",".join([f"{time0 + ti:.5f}", *cells]))
    Path(path).write_text("\n".join(lines) + "\n")
    return Path(path)


def _simple(n=300):
    t = np.arange(n) * 0.1
    v2 = 10.0 + np.sin(t / 3.0)
    v3 = 10.0 + np.sin(t / 3.0 - 0.5)
    gap = 20.0 + np.cos(t / 4.0)
    return t, v2, v3, gap


def test_reads_layout_rezeroes_time_and_ignores_extra_columns(tmp_path):
    t, v2, v3, gap = _simple()
    path = write_platoon_csv(tmp_path / "a.csv", t, {2: v2, 3: v3}, {2: gap}, extra=True)
    run = read_run(path)
    assert run.dt == pytest.approx(0.1)
    assert run.t[0] == 0.0 and run.duration == pytest.approx(29.9)
    assert sorted(run.speed) == [2, 3] and sorted(run.spacing) == [2]
    assert run.cars == ("SKODA_TARGET", "TESLA_MODELX", "TESLA_MODEL3")
    assert run.pairs() == [2]
    np.testing.assert_allclose(run.speed[3], v3, atol=1e-9)


def test_short_gaps_are_interpolated_long_gaps_split_never_zero(tmp_path):
    t, v2, v3, gap = _simple(400)
    v3 = v3.copy()
    short = slice(100, 105)  # 0.5 s: interpolated
    long = slice(200, 230)  # 3 s: splits the pair
    v3[short] = np.nan
    v3[long] = np.nan
    path = write_platoon_csv(tmp_path / "g.csv", t, {2: v2, 3: v3}, {2: gap})
    run = read_run(path)
    assert np.isnan(run.speed[3][short]).all()  # the reader keeps empty cells as NaN
    segs = pair_segments(run, 2)
    assert [len(s.t) for s in segs] == [200, 170]
    first = segs[0]
    expected = np.interp(t[short], [t[99], t[105]], [v3[99], v3[105]])
    np.testing.assert_allclose(first.v_follower[short], expected, atol=1e-9)
    assert (first.v_follower > 5.0).all()  # no zeros slipped in
    assert not first.speed_recorded[short].any() and first.speed_recorded[:100].all()
    assert segs[1].t[0] == pytest.approx(t[230])


def test_fill_short_gaps_leaves_edges_and_long_runs_missing():
    x = np.array([np.nan, 1.0, np.nan, 3.0, np.nan, np.nan, np.nan, 7.0, np.nan])
    filled, recorded = fill_short_gaps(x, 2)
    assert np.isnan(filled[[0, 4, 5, 6, 8]]).all()
    assert filled[2] == pytest.approx(2.0)
    assert recorded.tolist() == [False, True, False, True, False, False, False, True, False]
    assert round(MAX_INTERP_GAP_S / 0.1) == 10  # the documented limit, in samples


def test_nonpositive_spacing_is_a_gap_and_short_stretches_are_dropped(tmp_path):
    t, v2, v3, gap = _simple(400)
    gap = gap.copy()
    gap[50] = -0.4
    gap[80:200] = np.nan  # leaves 8 s before it: too short to keep
    path = write_platoon_csv(tmp_path / "s.csv", t, {2: v2, 3: v3}, {2: gap})
    segs = pair_segments(read_run(path), 2)
    assert len(segs) == 1 and segs[0].t[0] == pytest.approx(20.0)


def test_missing_time_rows_become_gaps(tmp_path):
    t, v2, v3, gap = _simple(300)
    keep = np.ones(t.size, dtype=bool)
    keep[150:153] = False
    path = tmp_path / "rows.csv"
    write_platoon_csv(path, t[keep], {2: v2[keep], 3: v3[keep]}, {2: gap[keep]})
    run = read_run(path)
    assert run.t.size == 300 and np.isnan(run.speed[2][150:153]).all()


def _cli_error(args, capsys) -> str:
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


def test_bad_inputs_are_one_line_and_exit_2(tmp_path, capsys):
    out = tmp_path / "out"
    junk = tmp_path / "junk.csv"
    junk.write_text("a,b\n1,2\n")
    assert "not an OpenACC platoon CSV" in _cli_error(
        ["validate", str(junk), "--out", str(out)], capsys
    )

    t, v2, v3, gap = _simple()
    ok = write_platoon_csv(tmp_path / "ok.csv", t, {2: v2, 3: v3}, {2: gap})
    assert "pair 5 needs column(s) Speed5, Speed6, IVS5" in _cli_error(
        ["validate", str(ok), "--pair", "5", "--out", str(out)], capsys
    )

    empty = write_platoon_csv(
        tmp_path / "empty.csv", t, {2: v2, 3: np.full(t.size, np.nan)}, {2: gap}
    )
    assert "column Speed3" in _cli_error(["validate", str(empty), "--out", str(out)], capsys)

    short = write_platoon_csv(
        tmp_path / "short.csv", t[:80], {2: v2[:80], 3: v3[:80]}, {2: gap[:80]}
    )
    assert "shorter than 10 s" in _cli_error(["validate", str(short), "--out", str(out)], capsys)

    assert "--set" in _cli_error(
        ["validate", str(ok), "--set", "T1=0.5", "--out", str(out)], capsys
    )
    assert "unknown parameter" in _cli_error(
        ["validate", str(ok), "--set", "model.T9=0.5", "--out", str(out)], capsys
    )
    assert not (out / "validation.json").exists()


@needs_data
def test_real_files_read_with_documented_pairs():
    runs = {p.stem.rsplit("_", 1)[-1]: read_run(p) for p in REAL}
    assert runs["part22"].pairs() == [2, 3, 4, 5, 6, 7, 10]
    assert runs["part40"].pairs() == [2, 3, 4, 5]
    for run in runs.values():
        assert run.dt == pytest.approx(0.1) and run.duration > 250
        for n in run.pairs():
            for seg in pair_segments(run, n):
                assert np.isfinite(seg.gap).all() and (seg.gap > 0).all()
                assert seg.duration >= 10.0
