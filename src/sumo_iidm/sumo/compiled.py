"""The per-vehicle libsumo calls, compiled: built once per machine, then loaded.

A Python call of a libsumo getter costs about 0.3 us per vehicle, most of it the binding's
frame, argument tuple and float object; SUMO's own lookup is a third of it (measured on
the 5,000-vehicle motorway of tools/bench_plugin.py: three getters 4.4 ms a step, the
same calls from C++ 1.8 ms; setSpeed 4.0 ms against 1.1 ms). `_batch.cpp` makes those
calls for the whole fleet in one Python call each: the plugin's reads and speeds
(plugin/sense.py, plugin/controller.py), its once-a-second check and the lights' states
(plugin/ahead.py), and the speeds of the bundled scenarios' SUMO backend (controller.py).

It links against the `_libsumo.so` that Python's libsumo has loaded (the dynamic loader
maps a library once, so both call one simulation), and uses libsumo's headers from the
eclipse-sumo wheel. It is compiled with the machine's C++ compiler (`$CXX`, else `c++`)
on first use and kept in the package's cache, keyed by its source, the libsumo library,
the headers, the compiler and the Python; the build takes about 1.5 s.

Where it cannot be built or loaded (no compiler, no Python headers, libsumo and
eclipse-sumo of different versions, SUMO from elsewhere without the headers, a traci
connection instead of libsumo), the callers make libsumo's calls from Python, with the
same results: `reason()` says why. `SUMO_IIDM_COMPILED=0`
turns it off.
"""

import functools
import hashlib
import importlib.util
import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

from .. import cache
from ..io import atomic_path

SOURCE = Path(__file__).with_name("_batch.cpp")
ENV = "SUMO_IIDM_COMPILED"
BUILD_TIMEOUT_S = 300.0
_why: list[str] = []  # why the compiled calls are not in use (set by load)


class Unavailable(Exception):
    """The compiled calls cannot be built or loaded here; the message says why."""


def reason() -> str:
    """Why `load()` returned None ("" if it did not, or was not called)."""
    return _why[0] if _why else ""


@functools.cache
def load():
    """The compiled module (`_batch.cpp`), or None where it cannot be had (`reason()`)."""
    _why.clear()
    try:
        return _load()
    except Unavailable as err:
        _why.append(str(err))
        return None


def _load():
    if os.environ.get(ENV, "1").strip() == "0":
        raise Unavailable(f"{ENV}=0")
    try:
        import libsumo
        import libsumo._libsumo as raw
    except ImportError as err:
        raise Unavailable(f"libsumo cannot be imported: {err}") from None
    library = Path(raw.__file__).resolve()
    if not SOURCE.is_file():
        raise Unavailable(f"no {SOURCE.name} beside {Path(__file__).name} (an incomplete install)")
    headers = _headers()
    python = Path(sysconfig.get_paths()["include"])
    if not (python / "Python.h").is_file():
        raise Unavailable(f"no Python headers in {python}")
    compiler = shutil.which(os.environ.get("CXX") or "c++")
    if compiler is None:
        raise Unavailable("no C++ compiler ($CXX or c++)")
    suffix = sysconfig.get_config_var("EXT_SUFFIX") or ".so"
    key = _key(library, headers, compiler, suffix)
    target = cache.directory("compiled") / key / f"_batch{suffix}"
    if not target.is_file():
        _build(compiler, headers, python, library, target)
    spec = importlib.util.spec_from_file_location(f"{__package__}._batch", target)
    module = importlib.util.module_from_spec(spec)
    try:
        spec.loader.exec_module(module)
    except ImportError as err:
        raise Unavailable(f"the compiled module does not load: {err}") from None
    module.set_error(libsumo.TraCIException)
    return module


def _headers() -> Path:
    """libsumo's C++ headers, from the eclipse-sumo wheel of the same version as libsumo."""
    from importlib import metadata

    try:
        import sumo
    except ImportError:
        raise Unavailable("no eclipse-sumo wheel (libsumo's headers)") from None
    include = Path(sumo.__file__).parent / "include"
    if not (include / "libsumo" / "Vehicle.h").is_file():
        raise Unavailable(f"no libsumo headers in {include}")
    try:
        versions = {name: metadata.version(name) for name in ("libsumo", "eclipse-sumo")}
    except metadata.PackageNotFoundError as err:
        raise Unavailable(f"no version of {err.name} installed") from None
    if versions["libsumo"] != versions["eclipse-sumo"]:
        raise Unavailable(
            f"libsumo {versions['libsumo']} and eclipse-sumo {versions['eclipse-sumo']} differ"
        )
    return include


def _key(library: Path, headers: Path, compiler: str, suffix: str) -> str:
    h = hashlib.sha256()
    h.update(SOURCE.read_bytes())
    h.update((headers / "libsumo" / "Vehicle.h").read_bytes())
    stat = library.stat()
    for part in (str(library), stat.st_size, stat.st_mtime_ns, compiler, suffix, sys.version):
        h.update(repr(part).encode())
    return h.hexdigest()[:20]


def _build(compiler: str, headers: Path, python: Path, library: Path, target: Path) -> None:
    target.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(target) as tmp:
        args = [compiler, "-O2", "-std=c++17", "-shared", "-fPIC", "-fvisibility=hidden",
                "-I", str(headers), "-I", str(python), str(SOURCE), "-o", str(tmp),
                str(library), f"-Wl,-rpath,{library.parent}"]  # fmt: skip
        try:
            done = subprocess.run(
                args, capture_output=True, text=True, timeout=BUILD_TIMEOUT_S, check=False
            )
        except (OSError, subprocess.TimeoutExpired) as err:
            raise Unavailable(f"the C++ compiler failed to run: {err}") from None
        if done.returncode != 0:
            first = (done.stderr.strip().splitlines() or ["(no message)"])[0]
            raise Unavailable(f"the C++ build failed: {first}")
