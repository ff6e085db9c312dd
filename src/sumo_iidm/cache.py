"""Where the package keeps what it can rebuild: SUMO networks, numba's compiled kernels and
the compiled libsumo calls (sumo/compiled.py).

`SUMO_IIDM_CACHE` if set, else `$XDG_CACHE_HOME/sumo-iidm`, else `~/.cache/sumo-iidm`.

numba writes its on-disk cache next to the source files by default, i.e. into
`site-packages/sumo_iidm/**/__pycache__` for a regular install. pip does not know those
files, so uninstalling leaves the folders behind, and a later editable install of the same
package is then shadowed by them (Python imports the empty leftover folder as a namespace
package). Keeping numba's cache here, outside the installed package, avoids that.
"""

import os
import sys
import tempfile
from pathlib import Path


def root() -> Path:
    if os.environ.get("SUMO_IIDM_CACHE"):
        return Path(os.environ["SUMO_IIDM_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "sumo-iidm"


def _writable(path: Path) -> bool:
    try:
        path.mkdir(parents=True, exist_ok=True)
        tempfile.TemporaryFile(dir=path).close()
    except OSError:
        return False
    return True


def directory(name: str) -> Path:
    """root()/name, made; the temporary directory's sumo-iidm-UID/name where root() is not
    writable."""
    path = root() / name
    if not _writable(path):
        path = Path(tempfile.gettempdir()) / f"sumo-iidm-{os.getuid()}" / name
    return path


def use_numba_cache_dir() -> None:
    """Point numba's cache at root()/numba, unless NUMBA_CACHE_DIR is set already.

    Must run before the first njit(cache=True) function is compiled; the package's
    __init__ calls it. Falls back to the temporary directory if the cache is not writable.
    """
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    path = directory("numba")
    os.environ["NUMBA_CACHE_DIR"] = str(path)
    if "numba" in sys.modules:  # imported before us: numba read its config already
        from numba.core import config

        config.CACHE_DIR = str(path)
