"""Helpers of the fault battery: the command line in a subprocess, and what a run left."""

import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ENV = {**os.environ, "PYTHONWARNINGS": "ignore"}
CLI = [sys.executable, "-m", "sumo_iidm"]


def cli(*args, timeout=300, **kw) -> subprocess.CompletedProcess:
    return subprocess.run(
        [*CLI, *map(str, args)],
        capture_output=True,
        text=True,
        env=ENV,
        timeout=timeout,
        check=False,
        **kw,
    )


def start(*args) -> subprocess.Popen:
    # A job a shell script starts in the background ignores SIGINT, and its children
    # inherit that (measured: a suite run as `bash .ci/run &` saw the runs ignore Ctrl-C and
    # run to their end). The tests play a user's Ctrl-C in the foreground: while the child
    # starts, the parent has a handler, which exec resets to the default in the child.
    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        return subprocess.Popen(
            [*CLI, *map(str, args)],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=ENV,
        )
    finally:
        signal.signal(signal.SIGINT, before)


def wait_for(predicate, timeout=120.0, proc=None) -> None:
    deadline = time.monotonic() + timeout
    while not predicate():
        if proc is not None and proc.poll() is not None:
            _, err = proc.communicate()
            pytest.fail(f"the run ended early ({proc.returncode}): {err[-2000:]}")
        if time.monotonic() > deadline:
            pytest.fail("timed out waiting for the run")
        time.sleep(0.05)


def one_line(stderr: str) -> str:
    """The CLI's contract for a refused or failed run: one line, no traceback."""
    assert "Traceback" not in stderr, stderr
    lines = stderr.strip().splitlines()
    assert len(lines) == 1, stderr
    assert lines[0].startswith("sumo-iidm: "), stderr
    return lines[0]


def summary(run_dir: Path) -> dict:
    return json.loads((Path(run_dir) / "summary.json").read_text())


def fingerprint(directory: Path) -> dict:
    """Every file under `directory` (but the lock) and the hash of its bytes."""
    return {
        str(p.relative_to(directory)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(Path(directory).rglob("*"))
        if p.is_file() and p.name != ".lock"
    }
