"""The `sumo-iidm` command: parse, call the library, report.

Each subcommand lives in the module that owns its work and exposes `register(subparsers)`,
which adds its parser and sets `handler`. A handler returns the exit code.
Bad input (`InputError`, or a file that cannot be read or written) is one line on stderr and
exit code 2; a failed or interrupted run (`RunError`, Ctrl-C, SIGTERM) is one line and exit
code 1. Neither prints a traceback.
"""

import argparse
import importlib
import signal
import sys
import threading

from .errors import InputError, RunError

# Modules that contribute subcommands, in the order `--help` lists them.
COMMANDS = (
    "sumo_iidm.commands",
    "sumo_iidm.validation.commands",
    "sumo_iidm.reproduce.commands",
    "sumo_iidm.reproduce.patterns",
    "sumo_iidm.reproduce.onramp",
    "sumo_iidm.plugin.command",
)


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # argparse's usage errors are bad input too
        print(f"sumo-iidm: {message}", file=sys.stderr)
        raise SystemExit(2)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="sumo-iidm", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name in COMMANDS:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name != name:
                raise
            continue  # a command module that is not part of this build
        module.register(sub)
    return parser


def _terminate(signum, frame):
    # SIGTERM (e.g. a batch system's time limit) ends a run like Ctrl-C: outputs are closed
    # and the summary says incomplete.
    raise KeyboardInterrupt


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _terminate)
    try:
        return int(args.handler(args) or 0)
    except InputError as exc:
        print(f"sumo-iidm: {exc}", file=sys.stderr)
        return 2
    except RunError as exc:
        print(f"sumo-iidm: run failed: {exc}", file=sys.stderr)
        return 1
    except OSError as exc:  # a file the command was asked to read or write
        print(f"sumo-iidm: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(
            "sumo-iidm: interrupted: the outputs so far are kept, marked incomplete",
            file=sys.stderr,
        )
        return 1


if __name__ == "__main__":
    sys.exit(main())
