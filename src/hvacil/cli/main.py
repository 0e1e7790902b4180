"""``hvacil``'s entry: parse, run the subcommand, and keep the error contract (one line, a meaningful status)."""

from __future__ import annotations

import argparse
import logging
import os
import sys
from typing import Sequence

from .._lazy import require
from ..data.checks import DATA  # noqa: F401 - registers the level name the quiet mode uses
from ..errors import HvacilError
from pathlib import Path

from ..files import check_writable, refuse_overwriting_inputs
from .parser import _one_line, _path, build_parser

class _StderrHandler(logging.StreamHandler):
    """A handler on whatever ``sys.stderr`` is when a message is written (a notebook or a test may swap it)."""

    def __init__(self) -> None:
        super().__init__(sys.stderr)

    @property
    def stream(self):
        return sys.stderr

    @stream.setter
    def stream(self, value) -> None:
        pass


def _configure_logging(args: argparse.Namespace) -> None:
    # --quiet silences progress, not what the data say (hvacil.data.checks.DATA sits between info and warning).
    level = getattr(args, "log_level", None) or ("DATA" if getattr(args, "quiet", False) else "info")
    logger = logging.getLogger("hvacil")
    if not any(isinstance(h, _StderrHandler) for h in logger.handlers):
        handler = _StderrHandler()
        handler.setFormatter(logging.Formatter("%(message)s"))
        logger.addHandler(handler)
    logger.setLevel(level.upper())
    logger.propagate = False


def _command_actions(parser: argparse.ArgumentParser, args: argparse.Namespace) -> list:
    sub = next(a for a in parser._actions if a.dest == "command")
    return list(sub.choices[args.command]._actions)


def _inputs(parser: argparse.ArgumentParser, args: argparse.Namespace) -> list[tuple[str, Path]]:
    """The files a command reads: every path option but its outputs and working folders."""
    found = []
    for action in _command_actions(parser, args):
        if action.type is not _path or action.dest in ("out", "cache_dir", "state_dir") or not action.option_strings:
            continue
        value = getattr(args, action.dest, None)
        for path in value if isinstance(value, list) else [value]:
            if path is not None:
                found.append((action.option_strings[0], Path(path)))
    return found


def _written(args: argparse.Namespace) -> list[tuple[str, Path]]:
    """What a command writes: its --out file (and the files beside it), or the names it writes in its --out folder."""
    out = Path(args.out)
    label = f"--out {out}"
    if args.out_kind == "folder":
        return [(label, out / name) for name in getattr(args, "writes", ())]
    stem = out.with_suffix("")
    return [(label, out), *((label, Path(f"{stem}{suffix}")) for suffix in getattr(args, "writes_beside", ()))]


def _ignore_unraisable(unraisable) -> None:
    """After an interrupt: exceptions in clean-up at exit are not reported (see :func:`main`)."""


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``hvacil``; returns the exit status.

    0 ok; 1 the operating system refused (disk full, permission); 2 bad input or solver
    failure (a typed hvacil error); 3 an internal error; 130 interrupted (Ctrl-C).
    """
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version, or a bad argument (already reported in one line)
        return int(exc.code or 0)
    except KeyboardInterrupt:
        print("hvacil: interrupted; nothing was written", file=sys.stderr)
        return 130
    for action in _command_actions(parser, args):
        # argparse takes "--opt=--" as no value at all (an empty list) and skips the option's type
        if (isinstance(action, argparse._StoreAction) and action.type is not None and action.nargs is None
                and isinstance(getattr(args, action.dest, None), list)):
            print(f"hvacil: error: hvacil {args.command}: argument {action.option_strings[0]}: '--'; allowed: a value "
                  f"(see 'hvacil {args.command} --help')", file=sys.stderr)
            return 2
    _configure_logging(args)
    try:
        for module in getattr(args, "needs", ()):  # before any work: a missing extra is one line, not a late crash
            require(module, f"hvacil {args.command}")
        if getattr(args, "out_kind", None) and getattr(args, "out", None) is not None:
            check_writable(args.out, args.out_kind)  # before any work too: not a refusal after minutes of it
            refuse_overwriting_inputs(_written(args), _inputs(parser, args))
        return int(args.func(args))
    except HvacilError as exc:
        print(f"hvacil: error: {_one_line(str(exc))}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("hvacil: interrupted; files already written are complete, none is half-written", file=sys.stderr)
        # A library's own clean-up at exit can fail after an interrupt (Dask's, for a LocalCluster stopped while
        # its workers were starting) and would print a traceback after this line: the line is the report.
        sys.unraisablehook = _ignore_unraisable
        return 130
    except BrokenPipeError:  # the reader of the output went away (hvacil solve | head): stop quietly
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # so that the interpreter's final flush does not fail again
        return 1
    except OSError as exc:  # a full disk, a folder without write permission, ...
        where = f" ({exc.filename})" if getattr(exc, "filename", None) else ""
        print(f"hvacil: error: {_one_line(str(exc.strerror or exc) + where)}", file=sys.stderr)
        return 1
    except Exception as exc:  # a bug in hvacil: one line, not a traceback, and how to see more
        print(f"hvacil: internal error: {type(exc).__name__}: {_one_line(str(exc))} (please report it; run with "
              "HVACIL_TRACEBACK=1 for the traceback)", file=sys.stderr)
        if os.environ.get("HVACIL_TRACEBACK"):
            raise
        return 3
