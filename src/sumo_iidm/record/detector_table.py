"""Read E1 detector XML (either backend's) into a table, with sumolib."""

from pathlib import Path

import pandas as pd

from ..errors import InputError

COLUMNS = (
    "begin",
    "end",
    "id",
    "nVehContrib",
    "flow",
    "occupancy",
    "speed",
    "harmonicMeanSpeed",
    "length",
    "nVehEntered",
)


def read_e1(path: Path) -> pd.DataFrame:
    import sumolib

    rows = []
    try:
        for iv in sumolib.xml.parse_fast(str(path), "interval", list(COLUMNS)):
            rows.append([getattr(iv, c) for c in COLUMNS])
    except (OSError, ValueError, SyntaxError) as exc:  # what a broken file raises
        raise InputError(f"cannot read detector file {path}: {exc}") from None
    table = pd.DataFrame(rows, columns=list(COLUMNS))
    for c in COLUMNS:
        if c != "id":
            table[c] = pd.to_numeric(table[c])
    table.insert(0, "source", path.name)
    return table


def detector_files(run_dir: Path) -> list[Path]:
    """The run's virtual loops (detectors.xml) and SUMO's own E1 files (detectors/*.xml)."""
    run_dir = Path(run_dir)
    files = []
    if (run_dir / "detectors.xml").is_file():
        files.append(run_dir / "detectors.xml")
    files += sorted((run_dir / "detectors").glob("*.xml"))
    return files


def read_run_detectors(run_dir: Path) -> pd.DataFrame:
    files = detector_files(run_dir)
    if not files:
        raise InputError(f"no detector XML in {run_dir}")
    return pd.concat([read_e1(f) for f in files], ignore_index=True)
