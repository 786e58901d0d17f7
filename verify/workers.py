"""The worker processes ricl starts (``ricl report --workers``): they end with the process that started them.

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
