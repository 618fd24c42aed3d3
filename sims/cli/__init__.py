"""The ``tractor-sim`` command line.

Each command lives in its own module that exposes ``register(subparsers)``: it adds its
subparser(s) and sets ``func`` (``args -> int | None``, the exit code) with
``parser.set_defaults(func=...)``. To add a command, append its module to
:data:`COMMAND_MODULES`; keep module imports light (import MuJoCo etc. inside ``func``).

Errors: :class:`hohenheim.ParameterError`, :class:`sims.errors.UserError` and :class:`OSError`
(output directories, input files) print ``tractor-sim: error: <message>`` to stderr and exit 2
without a traceback; Ctrl-C exits 130.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from hohenheim import ParameterError
from sims.errors import UserError

PROG = "tractor-sim"

#: Command modules, in the order their commands appear in ``--help``.
COMMAND_MODULES: list[str] = [
    "sims.cli.rig",
    "sims.cli.run",
    "sims.cli.modes",
    "sims.cli.sweep",
    "sims.cli.render",
    "sims.cli.fit",
]


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser with every command of :data:`COMMAND_MODULES` registered."""
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="Tractor dynamics on the Hohenheim Tyre Model (MuJoCo). SI units inside; "
        "speeds on the command line in km/h.",
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(subparsers)
    return parser


def _error(message: str) -> int:
    print(f"{PROG}: error: {message}", file=sys.stderr)
    return 2


def _os_error_message(err: OSError) -> str:
    if err.filename is not None and err.strerror:
        return f"{err.filename}: {err.strerror}"
    return str(err)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line with ``argv`` (default ``sys.argv[1:]``); returns the exit code."""
    try:
        parser = build_parser()
        try:
            args = parser.parse_args(argv)
        except SystemExit as exit_:  # argparse: --help (0) or a usage error (2)
            code = exit_.code
            return code if isinstance(code, int) else (0 if code is None else 2)
        result = args.func(args)
        return int(result or 0)
    except (ParameterError, UserError) as err:
        return _error(str(err))
    except OSError as err:
        return _error(_os_error_message(err))
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
