"""Writing results: every file appears whole or not at all, and never through a symlink.

- `atomic_write(path, data)` and `atomic_path(path)`: write to a temporary file in the same
  directory, flush it to disk, then rename it onto `path`. A crash, a full disk or a kill
  leaves the previous file (or none), never a partial one. The rename replaces a symlink at
  `path` instead of writing through it. Temporary names are unique, so writers in
  different processes never share one.
- `write_xml(root, path)`: an element tree as an XML file, by `atomic_write`.
- `open_new(path)`: a file that is written as it grows (an XML log): an existing file or
  symlink at `path` is removed first, and the new one is created exclusively, refusing to
  follow a symlink that appears in between.
- `directory_lock(dir)`: one writer per run or sweep directory. The lock is the kernel's
  (flock), so it is released when its process dies, even by SIGKILL.
"""

import contextlib
import errno
import fcntl
import os
import shutil
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

from .errors import InputError

LOCK_NAME = ".lock"
_TMP_MARK = ".tmp-"


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_MODE = 0o666 & ~_umask()  # what open() would give a new file (mkstemp gives 0600)


def _temp_in(path: Path) -> Path:
    # Hidden, unique, and ending in the destination's suffix (matplotlib and pandas choose
    # the format from it).
    fd, tmp = tempfile.mkstemp(
        dir=path.parent, prefix=f".{path.name}{_TMP_MARK}", suffix=path.suffix
    )
    try:
        os.fchmod(fd, _MODE)
    finally:
        os.close(fd)
    return Path(tmp)


@contextlib.contextmanager
def atomic_path(path):
    """Yield a temporary path to write; on success it is synced and renamed onto `path`."""
    path = Path(path)
    tmp = _temp_in(path)
    try:
        yield tmp
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()


def atomic_write(path, data: str | bytes) -> None:
    """Write `data` (text as UTF-8) to `path` atomically."""
    raw = data.encode("utf-8") if isinstance(data, str) else data
    with atomic_path(path) as tmp:
        tmp.write_bytes(raw)


def xml_text(root, declaration: bool = False) -> str:
    """An ElementTree element as indented XML text with a final newline (`root` is indented
    in place), with an XML declaration if asked."""
    ET.indent(root)
    head = '<?xml version="1.0" encoding="UTF-8"?>\n' if declaration else ""
    return head + ET.tostring(root, encoding="unicode") + "\n"


def write_xml(root, path) -> Path:
    """An ElementTree element as an XML file at `path` (its directory made), atomically."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, ET.tostring(root, encoding="unicode", xml_declaration=True))
    return path


def atomic_copy(src, dst) -> None:
    with atomic_path(dst) as tmp:
        shutil.copyfile(src, tmp)


def remove(path) -> None:
    """Remove a file, a symlink (not its target) or a directory tree at `path`, if any."""
    path = Path(path)
    if path.is_symlink() or path.is_file():
        path.unlink()
    elif path.is_dir():
        shutil.rmtree(path)


def remove_temporaries(directory) -> None:
    """Remove temporary files left in `directory` by writers that were killed."""
    for p in Path(directory).glob(f".*{_TMP_MARK}*"):
        with contextlib.suppress(FileNotFoundError):
            p.unlink()


def open_new(path, encoding: str = "utf-8"):
    """A new text file at `path` for writing; whatever was at `path` is removed first."""
    path = Path(path)
    remove(path)
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW | getattr(os, "O_CLOEXEC", 0)
    return open(os.open(path, flags, 0o666), "w", encoding=encoding)


@contextlib.contextmanager
def directory_lock(directory):
    """Hold the directory's lock, or refuse (InputError) if another process holds it."""
    directory = Path(directory)
    path = directory / LOCK_NAME
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_CLOEXEC, 0o666)
    except OSError as exc:
        raise InputError(f"cannot write to output directory {directory}: {exc.strerror}") from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            if exc.errno not in (errno.EWOULDBLOCK, errno.EAGAIN):
                raise
            holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "?"
            raise InputError(
                f"{directory} is in use by another run (pid {holder}); wait for it to end "
                "or choose another output directory"
            ) from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        yield
    finally:
        os.close(fd)  # releases the lock


def save_figure(fig, path, **savefig_kwargs) -> None:
    """`fig.savefig(path)`, atomically."""
    with atomic_path(path) as tmp:
        fig.savefig(tmp, **savefig_kwargs)
