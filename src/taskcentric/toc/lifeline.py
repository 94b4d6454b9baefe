"""Local worker processes die with the process that started them, however it dies.

A ``kill -9`` of the parent runs none of its clean-up, and the workers of a
``ProcessPoolExecutor`` would go on computing (and holding their memory, about
180 MB each) until their queue breaks, minutes later. :func:`die_with_parent` is
the pools' initializer:

* on Linux it asks the kernel to send the worker SIGKILL when its parent dies
  (``prctl(PR_SET_PDEATHSIG)``; strictly, when the parent *thread* that spawned it
  ends: the pool spawns its workers from the thread that submits, which lives as
  long as the pool);
* everywhere, a daemon thread exits the worker once its parent pid changes (it was
  re-parented), within :data:`PARENT_POLL_S`;
* a parent that died before either took effect is noticed at once.

This module imports nothing heavy, so a new worker reaches it a fraction of a
second after it starts, before the models and MuJoCo are imported.
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys
import threading
import time

PR_SET_PDEATHSIG = 1  # prctl(2) option
PARENT_POLL_S = 0.5


def die_with_parent(parent_pid: int) -> None:
    """Make this process exit when ``parent_pid`` (its parent) dies; see the module doc."""
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):
            pass  # the watchdog below still covers it
    if os.getppid() != parent_pid:  # the parent died before prctl took effect
        os._exit(1)
    threading.Thread(target=_watch_parent, args=(parent_pid,), daemon=True,
                     name="taskcentric-parent-watch").start()


def _watch_parent(parent_pid: int) -> None:
    while True:
        time.sleep(PARENT_POLL_S)
        if os.getppid() != parent_pid:
            os._exit(1)
