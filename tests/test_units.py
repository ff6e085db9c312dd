"""SUMO's clock format for times, read as SUMO reads it (SUMO 1.28 itself rejects "1:30":
"not a valid time format (jj:HH:MM:SS.S)")."""

import pytest

from sumo_iidm.units import sumo_time_s


@pytest.mark.parametrize("text, seconds", [
    ("54000", 54000.0), ("90.5", 90.5), ("15:0:0", 54000.0),
    ("0:0:30", 30.0), ("1:0:0:0", 86400.0), ("2:01:02:03.5", 2 * 86400 + 3723.5),
], ids=["seconds", "fraction", "h:m:s", "small", "d:h:m:s", "all"])  # fmt: skip
def test_seconds_and_clock_times(text, seconds):
    assert sumo_time_s(text) == pytest.approx(seconds, abs=1e-12)


@pytest.mark.parametrize("text", ["", "a:b:c", "1:30", "1:2:3:4:5", "half past"])
def test_what_is_not_a_time_raises(text):
    with pytest.raises(ValueError):
        sumo_time_s(text)
