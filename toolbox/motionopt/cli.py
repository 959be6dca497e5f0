"""The `motionopt` command: parses arguments, then calls library functions.

Each area registers its subcommands from a light module (`<area>/commands.py`: argparse only, no
heavy imports), so `motionopt --help` is instant. User errors (`UserError`) print one line and exit 2;
solver failures (`SolverFailure`) and writes the disk refused (`StorageError`, a full disk) exit 1;
none prints a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from . import __version__
from .core.errors import SolverFailure, StorageError, UserError, storage_error

# Modules that define `register(subparsers)`; each subcommand sets `func` via set_defaults.
COMMAND_MODULES = (
    "motionopt.model.commands",
    "motionopt.runs.commands",
    "motionopt.optimize.commands",
    "motionopt.export.commands",
    "motionopt.dashboard.commands",
    "motionopt.simulate.commands",
    "motionopt.post.commands",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="motionopt",
        description="Optimal whole-body motions for robots: solve studies, check, export, compare.",
        epilog="Example: motionopt run studies/kick.yaml --out runs/kick",
    )
    parser.add_argument("--version", action="version", version=f"motionopt {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name == name:  # area not written yet
                continue
            raise
        module.register(sub)
    return parser


def _one_thread_blas() -> None:
    """Every command computes with the one-thread BLAS of the point processes
    (`study.executor.point_env`), unless the user set the variables: BLAS on more threads sums in
    another order, and `motionopt post` rerun in a shell moved the mini kick's worst transition
    CoP ratio by 1e-4 and two of its instants. Set before any stage imports numpy."""
    import os

    from .runs.executor import blas_env

    os.environ.update(blas_env())


def main(argv: list[str] | None = None) -> int:
    _one_thread_blas()
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        code = args.func(args)
    except StorageError as exc:
        print(f"motionopt {args.command}: error: {exc}", file=sys.stderr)
        return 1
    except UserError as exc:
        print(f"motionopt {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except SolverFailure as exc:
        print(f"motionopt {args.command}: solver: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"motionopt {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # stdout piped into a reader that stopped (| head): not our error
        _silence_stdout()
        return 141  # 128 + SIGPIPE, as the shell reports it
    except OSError as exc:
        error = storage_error(exc)  # a write the disk refused, wherever it happened
        if error is None:
            raise
        print(f"motionopt {args.command}: error: {error}", file=sys.stderr)
        return 1
    except MemoryError:
        print(f"motionopt {args.command}: error: out of memory (MemoryError); the limits that "
              "bound a study's sizes are listed in docs/studies.md, 'Limits'", file=sys.stderr)
        return 1
    try:
        sys.stdout.flush()
    except BrokenPipeError:
        _silence_stdout()
        return 141
    return int(code or 0)


def _silence_stdout() -> None:
    """Point stdout at /dev/null so the interpreter's final flush does not raise again."""
    import os

    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass


if __name__ == "__main__":
    sys.exit(main())
