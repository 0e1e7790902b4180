"""Progress bars for long steps, silenced by ``--quiet``."""

from __future__ import annotations

import contextlib
import sys

from tqdm import tqdm


@contextlib.contextmanager
def progress_bar(*, total: int, desc: str, unit: str, enabled: bool = True):
    """A tqdm bar on standard error; off when ``enabled`` is false or standard error is not a terminal.

    A bar redrawn with carriage returns only clutters a log file, so CI logs and
    redirected runs keep just the phase messages.
    """
    interactive = hasattr(sys.stderr, "isatty") and sys.stderr.isatty()
    bar = tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, disable=not (enabled and interactive),
               leave=False, dynamic_ncols=True)
    try:
        yield bar
    finally:
        bar.close()
