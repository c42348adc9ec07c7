"""The processes pbxmat runs: the CPU cores this one may use, and how a process it starts
(a worker of ``criteria.executor``'s pools, a compiling process of
``pbxmat.dropweight.warm_up``) handles signals."""

from __future__ import annotations

import ctypes
import os
import signal
import sys

#: prctl option that sends a signal to a process when its parent ends (linux/prctl.h)
_PR_SET_PDEATHSIG = 1


def usable_cores() -> int:
    """The number of CPU cores this process may run on (its affinity mask where the platform
    has one)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - macOS, Windows
        return os.cpu_count() or 1


def start_child(parent: int) -> None:
    """Set up a process started by ``parent`` (its pid) to compute for it: Ctrl-C is the
    parent's to handle (it ends the child), SIGTERM and SIGHUP end the child at once (not
    through the handlers a forked child inherits from the command line), and on Linux the child
    ends with its parent, however the parent ends (``kill -9`` included), instead of computing
    for nobody."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for name in ("SIGTERM", "SIGHUP"):
        if hasattr(signal, name):
            signal.signal(getattr(signal, name), signal.SIG_DFL)
    if sys.platform.startswith("linux"):
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL))
        if os.getppid() != parent:  # the parent ended before the request
            os._exit(1)
