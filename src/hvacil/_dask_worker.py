"""Dask preload of hvacil's labelling workers (``LocalCluster(preload=...)``).

Ctrl-C at a terminal signals the whole process group; the hvacil process handles it
(one line, exit 130) and closes the cluster, so its worker processes ignore it instead
of each printing a ``KeyboardInterrupt`` traceback of its own.
"""

from __future__ import annotations

import signal
import threading


def dask_setup(*args, **kwargs) -> None:
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
