"""SUMO's own programs (sumo, sumo-gui, netconvert): found once, run as argument lists.

Never through a shell. A program that exits non-zero raises with its first `Error` lines:
`InputError` where what it refused came from the user (a network, a configuration), else
`RunError`.
"""

import subprocess
from pathlib import Path

from ..errors import InputError, RunError


def binary(name: str) -> str:
    """`name` (sumo, sumo-gui, netconvert) from the eclipse-sumo wheel, else from PATH."""
    try:
        import sumo  # the eclipse-sumo wheel

        candidate = Path(sumo.SUMO_HOME) / "bin" / name
        if candidate.exists():
            return str(candidate)
    except (ImportError, AttributeError):
        pass
    return name


def sumo_binary(gui: bool = False) -> str:
    return binary("sumo-gui" if gui else "sumo")


def errors(stderr: str) -> str:
    """What a SUMO program said went wrong: its first three `Error` lines, else its tail."""
    lines = [ln for ln in stderr.splitlines() if ln.startswith("Error")]
    return "; ".join(lines[:3]) or stderr.strip()[-300:]


def run(
    args: list[str], failure: str, *, user_input: bool = True, timeout: float = 600.0
) -> subprocess.CompletedProcess:
    """Run `args`; on a non-zero exit raise "`failure`: <its errors>" (see the module)."""
    try:
        result = subprocess.run(args, capture_output=True, text=True, timeout=timeout, check=False)
    except (OSError, subprocess.TimeoutExpired) as err:
        raise RunError(f"{Path(args[0]).name} failed to start: {err}") from None
    if result.returncode != 0:
        raise (InputError if user_input else RunError)(f"{failure}: {errors(result.stderr)}")
    return result
