"""The worker processes ricl starts (``ricl report --workers``): they end with the process that started them; a
Dask sweep's workers write nothing to the terminal (:func:`dask_setup`).

A worker left behind by a parent killed with SIGTERM or SIGKILL would finish into an abandoned temporary folder and
hold the parent's stdout and stderr open, so that a caller waiting for their end (a CI step, ``$(...)``) hangs.
:func:`die_with_parent`, a pool's initializer, asks Linux to send the worker SIGKILL when its parent ends
(``prctl(PR_SET_PDEATHSIG)``); elsewhere a daemon thread polls the parent's pid once a second and exits.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import signal
import sys
import threading
import time

_PR_SET_PDEATHSIG = 1


def die_with_parent(parent: int) -> None:
    """End this process when ``parent`` (the pid that started it) ends."""
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
            if libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) == 0:
                if os.getppid() != parent:   # the parent ended before the request took effect
                    os._exit(1)
                return
        except (OSError, AttributeError):
            pass

    def watch() -> None:
        while True:
            if os.getppid() != parent:
                os._exit(1)
            time.sleep(1.0)
    threading.Thread(target=watch, name="ricl-parent-watch", daemon=True).start()


def dask_setup(service) -> None:
    """Dask's preload hook (``LocalCluster(preload=...)``), run in each worker process of a local sweep: its stderr
    to the null device.  What a worker has to say reaches ricl through the task's result or
    exception; what it writes on its own while Ctrl-C closes the cluster (glibc's "FATAL: exception not rethrown"
    from a task thread still inside compiled code as the process ends) would only break the one line ricl prints."""
    if type(service).__name__ != "Worker":
        return   # a LocalCluster's scheduler and nannies run in ricl's own process, whose stderr stays
    null = os.open(os.devnull, os.O_WRONLY)
    os.dup2(null, 2)
    os.close(null)
