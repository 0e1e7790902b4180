"""``python -m hvacil``: the command line."""

import atexit
import os
import sys

from ._entry import main

_status: int | None = None


def _keep_the_interrupt_status() -> None:
    """End an interrupted run with status 130, after every other clean-up at exit (this hook is registered first).

    After a Ctrl-C that reached Python inside code run by ``exec`` (a dataclass's generated methods while torch is
    imported, say), CPython ends a ``python -m`` run by SIGINT whatever status the program returned; the console
    script is not affected. hvacil reports 130 either way."""
    if _status == 130:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(130)


if __name__ == "__main__":
    atexit.register(_keep_the_interrupt_status)
    _status = main()
    raise SystemExit(_status)
