"""The CPU cores this process may run on (the pools of ``criteria.executor``, the two-process
compile of ``pbxmat.dropweight.warm_up``)."""

from __future__ import annotations

import os


def usable_cores() -> int:
    """The number of CPU cores this process may run on (its affinity mask where the platform
    has one)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - macOS, Windows
        return os.cpu_count() or 1
