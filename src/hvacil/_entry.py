"""The ``hvacil`` command's entry point: the command line, or one line saying what the install lacks."""

from __future__ import annotations

import sys


def main(argv=None) -> int:
    try:
        from .cli import main as cli_main
    except KeyboardInterrupt:  # Ctrl-C while the command line loads (its imports take a second or two)
        print("hvacil: interrupted; nothing was written", file=sys.stderr)
        return 130
    except ImportError as exc:  # e.g. a numpy-only install (pip install --no-deps hvacil) for the runtime
        missing = getattr(exc, "name", None) or str(exc)
        print(f"hvacil: error: the command line needs {missing}, which is not installed (a numpy-only install runs "
              "hvacil.runtime alone); pip install hvacil with its dependencies", file=sys.stderr)
        return 2
    return cli_main(argv)
