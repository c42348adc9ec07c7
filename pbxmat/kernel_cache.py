"""Where the compiled kernels are cached on disk, keyed by the source that compiled them, and
how a hot caller gets one specialisation without numba's type dispatch (:func:`specialised`).

The kernels are numba functions compiled on their first call and cached on disk (a few tens of
seconds the first time, a fraction of a second afterwards).  numba invalidates a cached function
when its own file changes, but not when a function it calls from another file does, so a cache
could outlive an edit or an upgrade of pbxmat and run stale code.  pbxmat therefore keeps its
cache in a directory named by a hash of every Python source file of the packages pbxmat and
criteria and of the numba version: any change of the source starts a new cache.  The directory
is under ``$NUMBA_CACHE_DIR`` when that is set, else ``$XDG_CACHE_HOME/pbxmat`` (default
``~/.cache/pbxmat``), else a temporary directory when neither is writable.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np


def source_hash() -> str:
    """A hash of the source of the compiled kernels and of the numba version (16 hex digits)."""
    import numba

    root = Path(__file__).resolve().parents[1]
    digest = hashlib.sha256(numba.__version__.encode())
    for package in ("pbxmat", "criteria"):
        for file in sorted((root / package).rglob("*.py")):
            digest.update(str(file.relative_to(root)).encode())
            digest.update(file.read_bytes())
    return digest.hexdigest()[:16]


def configure() -> Path:
    """Point numba's cache at the directory of this source (see the module docstring) and
    return it; must run before the first kernel is defined."""
    base = os.environ.get("NUMBA_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "pbxmat")
    for candidate in (Path(base), Path(tempfile.gettempdir()) / "pbxmat-numba"):
        target = candidate / f"kernels-{source_hash()}"
        try:
            target.mkdir(parents=True, exist_ok=True)
        except OSError:
            continue
        if os.access(target, os.W_OK):
            import numba

            numba.config.CACHE_DIR = str(target)
            return target
    return Path(base)  # pragma: no cover - no writable place: numba compiles without a cache


def cvode_state(size: int) -> np.ndarray:
    """An example of the state array CVODE passes to its callbacks (float64, read-only), for
    :func:`specialised`."""
    state = np.zeros(size)
    state.setflags(write=False)
    return state


_SPECIALISED: dict[tuple[Any, ...], Callable[..., Any]] = {}


def _type_key(value: Any) -> Any:
    """What numba's type of ``value`` depends on, for arrays, tuples (named or not) and
    Python or numpy scalars: dtype, ndim, layout, writeable and aligned flags for an array,
    the class and its elements' keys for a tuple, the class for a scalar (an int beyond int64
    keyed apart).  None for anything else (no shortcut)."""
    if isinstance(value, np.ndarray):
        f = value.flags
        return (value.dtype.str, value.ndim, f.c_contiguous, f.f_contiguous, f.writeable,
                f.aligned)
    if isinstance(value, tuple):
        keys = tuple(_type_key(v) for v in value)
        return None if None in keys else (type(value), keys)
    if isinstance(value, int) and not isinstance(value, bool):
        return (int, -(2**63) <= value < 2**63)
    if isinstance(value, (float, bool, np.generic)):
        return type(value)
    return None


def specialised(kernel: Any, *example_args: Any) -> Callable[..., Any]:
    """The compiled version of the numba function ``kernel`` for the argument types of
    ``example_args`` (compiled now, or loaded from the cache).  Calling it skips numba's type
    dispatch, a few microseconds per call that a right-hand side called 10^4 times per
    evaluation feels; it must only be called with arguments of those types (a read-only array
    where the example is read-only, as CVODE passes its state).  The lookup itself is memoised
    on a key of what the types depend on (``_type_key``), which is cheaper than numba's typeof
    of the large named tuples of the kernels (about 0.15 ms per lookup, a hundred lookups per
    drop-weight evaluation)."""
    import numba

    keys = tuple(_type_key(a) for a in example_args)
    key = (kernel, keys) if None not in keys else None
    if key is not None and (found := _SPECIALISED.get(key)) is not None:
        return found
    compiled = kernel.compile(tuple(numba.typeof(a) for a in example_args))
    if key is not None:
        _SPECIALISED[key] = compiled
    return compiled
