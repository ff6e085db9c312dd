"""Where the bundled scenarios and SUMO networks are.

In a checkout (and an editable install) they are the repository's top-level `scenarios/`
and `sumo_nets/`; a wheel ships them as the packages `sumo_iidm.bundled.scenarios` and
`sumo_iidm.bundled.nets` (see pyproject.toml).
"""

from pathlib import Path

_REPO = Path(__file__).resolve().parents[3]
_IN_REPO = {"scenarios": _REPO / "scenarios", "nets": _REPO / "sumo_nets"}


def path(kind: str) -> Path:
    """`kind` is "scenarios" or "nets"."""
    here = Path(__file__).resolve().parent / kind
    if here.is_dir():
        return here
    return _IN_REPO[kind]
