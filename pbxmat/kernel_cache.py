"""Where the compiled kernels are cached on disk, keyed by the source that compiled them, how the
cache is checked, pruned and cleared, and how a hot caller gets one specialisation without
numba's type dispatch (:func:`specialised`).

The kernels are numba functions compiled on their first call and cached on disk (a few tens of
seconds the first time, a fraction of a second afterwards).  numba invalidates a cached function
when its own file changes, but not when a function or a constant it uses from another file does,
so a cache could outlive an edit or an upgrade of pbxmat and run stale code.  pbxmat therefore
keeps its cache in a directory named by a hash of the numba version and of every source file the
kernels can depend on (:func:`kernel_sources`: the modules that import numba and, transitively,
every pbxmat module they import): any change of that source starts a new cache, while an edit of
a module no kernel reaches (the commands, the campaign and sensitivity studies, the criteria)
keeps it.

The cache root is ``$NUMBA_CACHE_DIR`` when that is set, else ``$XDG_CACHE_HOME/pbxmat``
(default ``~/.cache/pbxmat``); it holds one ``kernels-<hash>`` directory per source version.
:func:`configure` (run when pbxmat is imported) checks that the directory can be written; when
it cannot, the kernels compile into a temporary directory instead, with one notice on stderr,
never a traceback.  A cached file that numba cannot read back (truncated, damaged) counts as
missing: that kernel compiles again and its files are rewritten, with one notice.  configure also
prunes the directories of other source versions that have not been used for a day
(:func:`prune`), keeping the few most recently used ones (other checkouts on the same machine).
``pbxmat cache --info`` and ``--clear`` show and remove the cache (:func:`cache_info`,
:func:`clear`).  A ``loaded-<name>-<checkout>`` file in a directory records that a set of
kernels (a drop-weight model's: ``pbxmat.dropweight.warm_up``) of one checkout was compiled into
it (:func:`record_loaded`, :func:`was_loaded`).

What a cold start compiles (:func:`internal`).  numba compiles every kernel a kernel calls as a
library of its own, with that callee's whole call tree linked in, optimised and turned into
machine code again: a deep chain of kernels (the column's time step, the tablet update, the
material update, the mixed-control solve) repeats the LLVM work of its lower levels once per
level.  Two declarations keep that down without touching the kernels' arithmetic:

- a kernel only ever called from other kernels is declared :func:`internal`: no Python entry
  (numba's CPython and C wrappers, which unbox the large named tuples argument by argument) is
  compiled for it;
- a thin or single-caller level of such a chain is inlined into its caller at numba's IR level
  (``internal(inline=True)`` or ``njit(inline="always")``), so that it is no library of its own.
  Inlining a kernel that has many callers instead grows the type inference and the LLVM passes
  of every caller (both superlinear in a function's size), so only a few chain levels are.
"""

from __future__ import annotations

import atexit
import functools
import hashlib
import os
import re
import shutil
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

PREFIX = "kernels-"
#: touched by every process that uses a cache directory: its last use
STAMP = "last-used"
#: prefix of the files that record that a set of kernels of a checkout is in a cache directory
#: (:func:`record_loaded`)
LOADED = "loaded-"
#: cache directories of other source versions kept beside the current one, however old
KEEP_OTHER = 3
#: a directory used within this time is never pruned: another process may be loading it [s]
PRUNE_AFTER_S = 24 * 3600.0
#: the packages whose modules can hold kernels or what they use
PACKAGES = ("pbxmat", "criteria")
#: set in the environment once a process fell back to a temporary cache, so that the processes
#: it starts (Dask workers, spawned pools) use the same one without a second notice
FALLBACK_VARIABLE = "NUMBA_CACHE_DIR"

_ROOT = Path(__file__).resolve().parents[1]


def _modules() -> dict[str, Path]:
    """Module name -> source file of every module of PACKAGES in this checkout."""
    found = {}
    for package in PACKAGES:
        for file in (_ROOT / package).rglob("*.py"):
            parts = file.relative_to(_ROOT).with_suffix("").parts
            found[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = file
    return found


#: an import statement: ``import a.b, c`` or ``from a.b import c, d`` (parenthesised or not)
_IMPORT = re.compile(r"^[ \t]*(?:import[ \t]+([\w., \t]+)|from[ \t]+([\w.]+)[ \t]+import"
                     r"[ \t]+(\([^)]*\)|[^\n#]*))", re.M)


def _imported_names(text: str) -> set[str]:
    """Every absolute module name a source imports (``from a.b import c`` gives a.b and a.b.c;
    a regular expression rather than the parser: this runs at every import of pbxmat)."""
    names: set[str] = set()
    for plain, module, items in _IMPORT.findall(text):
        if plain:
            names.update(n.split()[0] for n in plain.split(",") if n.strip())
        elif not module.startswith("."):
            names.add(module)
            for item in items.strip("() \t").split(","):
                if item.split():
                    names.add(f"{module}.{item.split()[0]}")
    return names


def kernel_sources() -> list[Path]:
    """The source files the compiled kernels can depend on, sorted: every module of pbxmat and
    criteria that imports numba, and every module of theirs those import, transitively, with
    the packages above each (a kernel reads only its own module's globals, which come from its
    code or its imports)."""
    modules = _modules()
    texts = {name: file.read_text() for name, file in modules.items()}
    todo = [name for name, text in texts.items()
            if "numba" in text and "numba" in {n.split(".")[0] for n in _imported_names(text)}]
    seen = set(todo)
    while todo:
        for imported in _imported_names(texts[todo.pop()]):
            parts = imported.split(".")
            for i in range(1, len(parts) + 1):
                name = ".".join(parts[:i])
                if name in modules and name not in seen:
                    seen.add(name)
                    todo.append(name)
    return sorted(modules[name] for name in seen)


@functools.lru_cache(maxsize=1)
def source_hash() -> str:
    """A hash of the kernels' source (:func:`kernel_sources`) and of the numba version (16 hex
    digits)."""
    import numba

    digest = hashlib.sha256(numba.__version__.encode())
    for file in kernel_sources():
        digest.update(str(file.relative_to(_ROOT)).encode())
        digest.update(file.read_bytes())
    return digest.hexdigest()[:16]


def cache_root() -> Path:
    """The directory that holds the ``kernels-<hash>`` directories (see the module docstring)."""
    return Path(os.environ.get("NUMBA_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "pbxmat"))


def _writable(directory: Path) -> str | None:
    """Why files cannot be written into ``directory`` (created if missing), or None."""
    try:
        directory.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=directory):
            pass
    except OSError as exc:
        return f"{type(exc).__name__}: {exc.strerror or exc}"
    return None


def _touch(directory: Path) -> None:
    try:
        (directory / STAMP).touch()
    except OSError:
        pass


def last_used(directory: Path) -> float:
    """When a process last used a cache directory (its stamp, else the directory itself) [s
    since the epoch]."""
    for path in (directory / STAMP, directory):
        try:
            return path.stat().st_mtime
        except OSError:
            continue
    return 0.0


def _versions(root: Path) -> list[Path]:
    """The ``kernels-<hash>`` directories under ``root``, most recently used first."""
    try:
        found = [p for p in root.iterdir() if p.name.startswith(PREFIX) and p.is_dir()]
    except OSError:
        return []
    return sorted(found, key=last_used, reverse=True)


def prune(root: Path, current: Path, *, keep_other: int = KEEP_OTHER,
          older_than_s: float = PRUNE_AFTER_S, now: float | None = None) -> list[Path]:
    """Remove the cache directories of other source versions under ``root``: all but the
    ``keep_other`` most recently used, and of those only the ones not used for ``older_than_s``
    [s].  Returns the directories removed (a directory that cannot be removed is left)."""
    now = time.time() if now is None else now
    others = [p for p in _versions(root) if p != current]
    removed = []
    for directory in others[keep_other:]:
        if now - last_used(directory) >= older_than_s:
            shutil.rmtree(directory, ignore_errors=True)
            if not directory.exists():
                removed.append(directory)
    return removed


_NOTICES: set[str] = set()


def _notice(text: str) -> None:
    """One line on stderr (the commands' notices start the same way), once per process."""
    if text not in _NOTICES:
        _NOTICES.add(text)
        print(f"notice: {text}", file=sys.stderr, flush=True)


def _guard_loads() -> None:
    """Make numba treat a cached index or data file that it cannot read back (truncated,
    overwritten with junk) as missing instead of raising: the kernel is compiled again and
    numba's save rewrites the file (atomically, by rename), which repairs the cache.  One
    notice per process names the first such file.  numba itself only tolerates a missing
    file, so its two loaders are wrapped (``numba.core.caching.IndexDataCacheFile``)."""
    from numba.core import caching

    cls = caching.IndexDataCacheFile
    if getattr(cls, "_pbxmat_guarded", False):
        return
    load_index, load_data = cls._load_index, cls._load_data

    def damaged(path: str) -> None:
        _notice(f"kernel cache: damaged file {path}; compiling its kernels again (a few "
                "seconds each) and rewriting it")

    def guarded_index(self: Any) -> dict:
        try:
            return load_index(self)
        except Exception:  # noqa: BLE001 - any unreadable index is a damaged one
            damaged(self._index_path)
            return {}

    def guarded_data(self: Any, name: str) -> Any:
        try:
            return load_data(self, name)
        except OSError:
            raise  # numba's own case: a file removed under its index, a miss
        except Exception:  # noqa: BLE001 - any unreadable data file is a damaged one
            damaged(self._data_path(name))
            raise OSError(f"damaged cache file {name}") from None  # numba: a miss

    cls._load_index, cls._load_data = guarded_index, guarded_data
    cls._pbxmat_guarded = True


def _use(directory: Path) -> Path:
    import numba

    _guard_loads()
    numba.config.CACHE_DIR = str(directory)
    return directory


def configure() -> Path:
    """Point numba's cache at the directory of this source (the module docstring) and return
    it; must run before the first kernel is defined.

    When that directory cannot be written, the kernels compile into a new temporary directory
    instead (one notice on stderr; removed when this process exits), which the processes this
    one starts use too (``$NUMBA_CACHE_DIR``).  A damaged cached file is compiled again and
    rewritten (:func:`_guard_loads`)."""
    root = cache_root()
    target = root / f"{PREFIX}{source_hash()}"
    problem = _writable(target)
    if problem is None:
        _touch(target)
        prune(root, target)
        return _use(target)
    fallback = Path(tempfile.mkdtemp(prefix="pbxmat-kernels-"))
    atexit.register(shutil.rmtree, fallback, ignore_errors=True)
    _notice(f"kernel cache {target} cannot be written ({problem}); compiling the kernels into "
            f"{fallback} for this run (about a minute)")
    os.environ[FALLBACK_VARIABLE] = str(fallback)
    return _use(fallback / f"{PREFIX}{source_hash()}")


def _loaded_record(name: str) -> Path:
    """The record of the kernels ``name`` of this checkout in this source's cache directory:
    numba keys its cached files by the absolute path of their source, so two checkouts of the
    same source share the directory but not the kernels, and the record names the checkout."""
    import numba

    checkout = hashlib.sha256(str(_ROOT).encode()).hexdigest()[:8]
    return Path(numba.config.CACHE_DIR) / f"{LOADED}{name}-{checkout}"


def was_loaded(name: str) -> bool:
    """Whether a process recorded (:func:`record_loaded`) that the kernels ``name`` (e.g.
    "column") of this checkout are in this source's cache directory: False on a new or cleared
    cache."""
    return _loaded_record(name).exists()


def record_loaded(name: str) -> None:
    """Record in this source's cache directory that the kernels ``name`` of this checkout are
    in it; a directory that cannot be written keeps no record."""
    try:
        _loaded_record(name).touch()
    except OSError:
        pass


@dataclass(frozen=True)
class CacheVersion:
    """One ``kernels-<hash>`` directory: its path, size [bytes], cached files (index and data)
    and last use [s since the epoch]; ``current`` for this source's."""

    path: Path
    size_bytes: int
    files: int
    last_used_s: float
    current: bool


def _size(directory: Path) -> tuple[int, int]:
    total = count = 0
    for file in directory.rglob("*"):
        try:
            if file.is_file():
                total += file.stat().st_size
                count += file.suffix in (".nbi", ".nbc")
        except OSError:
            continue
    return total, count


def cache_info(root: Path | None = None) -> list[CacheVersion]:
    """The cache directories under ``root`` (default :func:`cache_root`), most recently used
    first."""
    root = cache_root() if root is None else root
    current = f"{PREFIX}{source_hash()}"
    out = []
    for directory in _versions(root):
        size, files = _size(directory)
        out.append(CacheVersion(directory, size, files, last_used(directory),
                                directory.name == current))
    return out


def clear(root: Path | None = None) -> list[CacheVersion]:
    """Remove every ``kernels-<hash>`` directory under ``root`` (default :func:`cache_root`),
    nothing else there; returns what was removed.  The next run compiles afresh."""
    removed = []
    for version in cache_info(root):
        shutil.rmtree(version.path, ignore_errors=True)
        if not version.path.exists():
            removed.append(version)
    return removed


def _megabytes(size: int) -> str:
    return f"{size / 1e6:.1f} MB"


def info_text(versions: list[CacheVersion], root: Path | None = None) -> str:
    """The readable block of ``pbxmat cache --info``: the root, then one line per directory
    (current or not, size, cached files, last use)."""
    root = cache_root() if root is None else root
    lines = [f"kernel cache {root}: {len(versions)} source version(s), "
             f"{_megabytes(sum(v.size_bytes for v in versions))}"]
    for v in versions:
        used = time.strftime("%Y-%m-%d %H:%M", time.localtime(v.last_used_s))
        mark = "this source" if v.current else "other source"
        lines.append(f"  {v.path.name}  {mark:<12}  {_megabytes(v.size_bytes):>9}  "
                     f"{v.files:5d} files  last used {used}")
    if not any(v.current for v in versions):
        lines.append(f"  {PREFIX}{source_hash()}  this source: not compiled yet")
    return "\n".join(lines)


def _internal_class() -> type:
    """The dispatcher class of :func:`internal` kernels: numba's CPU dispatcher whose call from
    Python raises a TypeError (it has no Python entry to call; numba would jump to a missing
    wrapper)."""
    from numba.core.registry import CPUDispatcher

    class InternalKernel(CPUDispatcher):
        def __call__(self, *args: Any, **kwargs: Any) -> Any:
            raise TypeError(f"{self.py_func.__module__}.{self.py_func.__qualname__} is an "
                            "internal kernel: it can only be called from a compiled kernel")

    return InternalKernel


_INTERNAL_CLASS: list[type] = []


def internal(function: Callable[..., Any] | None = None, *,
             inline: bool = False) -> Any:
    """Decorate a kernel that is only called from other kernels (``@internal`` or
    ``@internal(inline=True)``): compiled and cached as ``njit(cache=True)`` is, but without the
    Python entry numba would build for it, and with ``inline`` inlined into each caller at
    numba's IR level (a thin or single-caller level of a call chain; module docstring).
    Calling it from Python raises a TypeError."""
    from numba import njit

    options: dict[str, Any] = {"cache": True, "no_cpython_wrapper": True,
                               "no_cfunc_wrapper": True}
    if inline:
        options["inline"] = "always"

    def decorate(fn: Callable[..., Any]) -> Any:
        if not _INTERNAL_CLASS:
            _INTERNAL_CLASS.append(_internal_class())
        kernel = njit(**options)(fn)
        kernel.__class__ = _INTERNAL_CLASS[0]
        return kernel

    return decorate if function is None else decorate(function)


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


class CompileStep(NamedTuple):
    """One step of a planned cold compile in two processes (``pbxmat.dropweight.warm_up``):
    ``run()`` compiles some kernels (or loads them from the cache) for the argument types the
    model calls them with, without running them; ``after`` names the steps of the other
    process whose kernels they call, so that the step starts once those are in the cache and
    loads them instead of compiling them a second time."""

    name: str
    run: Callable[[], None]
    after: tuple[str, ...] = ()


def compile_step(name: str, *calls: tuple[Any, tuple[Any, ...]],
                 after: tuple[str, ...] = ()) -> CompileStep:
    """The :class:`CompileStep` ``name`` that compiles each ``(kernel, example_args)`` of
    ``calls`` in turn by :func:`specialised`."""

    def run() -> None:
        for kernel, example_args in calls:
            specialised(kernel, *example_args)

    return CompileStep(name, run, after)
