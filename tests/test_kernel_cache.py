"""pbxmat.kernel_cache: the memoised specialisation lookup must return exactly what numba's own
type dispatch would pick, for every kind of argument the kernels take; the cache directory is
keyed by the kernels' import closure, pruned, cleared, and survives damaged or unwritable
caches without a traceback."""

from __future__ import annotations

import ast
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import NamedTuple

import numba
import numpy as np
import pytest
from numba.core.caching import NullCache

from pbxmat import kernel_cache
from pbxmat.kernel_cache import internal, specialised


@numba.njit
def _first(a, b):
    return a[0]


@internal
def _scaled(x, k):
    return k * x


@internal(inline=True)
def _offset(x):
    return x + 0.25


@numba.njit
def _through_internal_kernels(x, k):
    return _offset(_scaled(x, k))


class _Pair(NamedTuple):
    x: np.ndarray
    n: int


def _read_only(a: np.ndarray) -> np.ndarray:
    a = a.copy()
    a.setflags(write=False)
    return a


CASES = [
    (np.zeros(3), 1.0),
    (np.ones(7), 2.5),  # same types as the first: the same function
    (_read_only(np.zeros(3)), 1.0),
    (np.zeros(3, dtype=np.float32), 1.0),
    (np.zeros((4, 3))[:, 0], 1.0),  # strided: layout 'A'
    (np.asfortranarray(np.zeros((3, 2))), 1.0),
    (np.zeros(3), 1),
    (np.zeros(3), True),
    (np.zeros(3), np.float32(1.0)),
    (np.zeros(3), (1.0, 2.0)),
    (np.zeros(3), (1.0, 2)),
    (np.zeros(3), _Pair(np.zeros(2), 3)),
    (np.zeros(3), _Pair(_read_only(np.zeros(2)), 3)),
]


@pytest.mark.parametrize("args", CASES)
def test_specialised_is_numbas_own_choice(args):
    """Memoised or not, the function returned is the one numba compiles for typeof(args)."""
    expected = _first.compile(tuple(numba.typeof(a) for a in args))
    assert specialised(_first, *args) is expected
    assert specialised(_first, *args) is expected  # second call: from the memo


def test_specialised_tells_apart_what_numba_tells_apart():
    """Distinct numba signatures never share a memo entry."""
    found = {}
    for args in CASES:
        sig = tuple(numba.typeof(a) for a in args)
        found.setdefault(sig, set()).add(id(specialised(_first, *args)))
    assert all(len(ids) == 1 for ids in found.values())
    assert len({next(iter(ids)) for ids in found.values()}) == len(found)


# -- the cache directory: its key, pruning, clearing and damaged or unwritable caches ----------

ROOT = Path(__file__).resolve().parents[1]


def _parsed_closure() -> set[Path]:
    """The modules importing numba and everything of pbxmat/criteria they import, found with
    the Python parser (what kernel_sources finds with a regular expression)."""
    files = {f for p in kernel_cache.PACKAGES for f in (ROOT / p).rglob("*.py")}

    def module_file(name: str) -> Path | None:
        path = ROOT.joinpath(*name.split("."))
        for candidate in (path / "__init__.py", path.with_suffix(".py")):
            if candidate in files:
                return candidate
        return None

    def imports(file: Path) -> set[str]:
        names = set()
        for node in ast.walk(ast.parse(file.read_text())):
            if isinstance(node, ast.Import):
                names |= {a.name for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                names |= {node.module} | {f"{node.module}.{a.name}" for a in node.names}
        return names

    todo = [f for f in files if "numba" in {n.split(".")[0] for n in imports(f)}]
    seen = set(todo)
    while todo:
        for name in imports(todo.pop()):
            parts = name.split(".")
            for i in range(1, len(parts) + 1):
                found = module_file(".".join(parts[:i]))
                if found is not None and found not in seen:
                    seen.add(found)
                    todo.append(found)
    return seen


def test_the_cache_key_covers_every_module_a_kernel_can_reach_and_no_other():
    """The key's files are the parser's import closure of the numba modules: every kernel
    module and what it imports is in; the commands and the studies, which no kernel imports,
    are out (editing them keeps the compiled kernels)."""
    found = set(kernel_cache.kernel_sources())
    assert found == _parsed_closure()
    assert ROOT / "pbxmat/material/model.py" in found
    assert ROOT / "pbxmat/material/state.py" in found  # constants the kernels read
    assert ROOT / "pbxmat/parameters.py" in found
    for out in ("criteria/campaign/run.py", "criteria/critical_velocity.py",
                "criteria/sensitivity/run.py", "pbxmat/calibration/fit.py"):
        assert ROOT / out not in found


def _version(root: Path, name: str, used: float) -> Path:
    d = root / f"{kernel_cache.PREFIX}{name}"
    d.mkdir()
    (d / "x.nbc").write_bytes(b"0" * 10)
    (d / kernel_cache.STAMP).touch()
    os.utime(d / kernel_cache.STAMP, (used, used))
    return d


def test_prune_removes_old_versions_beyond_the_most_recent_few(tmp_path):
    now = time.time()
    day = 24 * 3600.0
    current = _version(tmp_path, "current", now - 10 * day)  # never pruned, however old
    recent = [_version(tmp_path, f"r{i}", now - i * 60.0) for i in range(3)]
    old = [_version(tmp_path, f"old{i}", now - (2 + i) * day) for i in range(2)]
    busy = _version(tmp_path, "busy", now - 3600.0)  # fourth most recent but used today
    (tmp_path / "user-file.txt").write_text("not pbxmat's")
    removed = kernel_cache.prune(tmp_path, current, keep_other=3, now=now)
    assert sorted(removed) == sorted(old)
    for kept in (current, *recent, busy):
        assert kept.is_dir()
    assert (tmp_path / "user-file.txt").read_text() == "not pbxmat's"


def test_clear_removes_the_kernel_directories_and_nothing_else(tmp_path):
    now = time.time()
    made = [_version(tmp_path, name, now) for name in ("a", "b")]
    (tmp_path / "kernels.txt").write_text("a user's file")
    (tmp_path / "other").mkdir()
    removed = kernel_cache.clear(tmp_path)
    assert sorted(v.path for v in removed) == sorted(made)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["kernels.txt", "other"]


SCRIPT = ("import pbxmat\n"
          "from pbxmat.hotspot.conduction import adiabatic_log_time_bound as f\n"
          "print(repr(f(500.0, 900.0, 1000.0, 5e6, 1e19, 26500.0)), pbxmat.KERNEL_CACHE)\n")


def _run(cache: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "NUMBA_CACHE_DIR": cache, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True,
                          env=env, cwd=ROOT, timeout=300)


def _notices(stderr: str) -> list[str]:
    assert "Traceback" not in stderr
    return [line for line in stderr.splitlines() if line.startswith("notice:")]


@pytest.mark.parametrize("suffix", [".nbi", ".nbc"])
def test_a_truncated_cache_file_is_compiled_again_with_one_notice(tmp_path, suffix):
    """A cached index or data file cut in half: the kernel runs (same value), one notice
    names the file, no traceback, and the rewritten file loads silently next time."""
    first = _run(str(tmp_path))
    assert first.returncode == 0 and _notices(first.stderr) == []
    value = first.stdout.split()[0]
    files = sorted(tmp_path.rglob(f"conduction.adiabatic_log_time_bound-*{suffix}"))
    assert len(files) == 1
    data = files[0].read_bytes()
    files[0].write_bytes(data[:len(data) // 2])
    second = _run(str(tmp_path))
    assert second.returncode == 0
    assert second.stdout.split()[0] == value
    notices = _notices(second.stderr)
    assert len(notices) == 1 and files[0].name in notices[0]
    third = _run(str(tmp_path))
    assert third.returncode == 0 and _notices(third.stderr) == []
    assert third.stdout.split()[0] == value


def test_an_unwritable_cache_compiles_into_a_temporary_directory(tmp_path):
    """A cache root that cannot be a directory (under a file): one notice, the kernel runs
    from a temporary cache, which is removed when the process ends."""
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    done = _run(str(blocker / "cache"))
    assert done.returncode == 0
    notices = _notices(done.stderr)
    assert len(notices) == 1 and "cannot be written" in notices[0]
    fallback = Path(done.stdout.split()[1])
    assert not str(fallback).startswith(str(blocker))
    assert not fallback.exists()  # the temporary cache went with its process
    assert float(done.stdout.split()[0]) == float(_run(str(tmp_path / "ok")).stdout.split()[0])


def test_the_cache_command_shows_and_clears_only_kernel_directories(tmp_path):
    now = time.time()
    _version(tmp_path, "old", now - 3600.0)
    (tmp_path / "notes.txt").write_text("a user's file")
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path), "PYTHONPATH": str(ROOT)}

    def cache(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "-m", "cli", "cache", *args], capture_output=True,
                              text=True, env=env, cwd=ROOT, timeout=300)

    info = cache("--info")
    assert info.returncode == 0 and info.stderr == ""
    lines = info.stdout.splitlines()
    assert lines[0].startswith(f"kernel cache {tmp_path}: 2 source version(s)")
    assert any("kernels-old" in line and "other source" in line for line in lines)
    assert any("this source" in line for line in lines)
    cleared = cache("--clear")
    assert cleared.returncode == 0
    assert cleared.stdout.startswith("removed 2 kernel cache directories")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]


def test_an_internal_kernel_runs_in_kernels_and_refuses_a_python_call():
    """An internal kernel (called or inlined) computes in its caller what its Python source
    does; called from Python it raises one TypeError naming it (numba would jump to the Python
    entry it does not compile)."""
    assert _through_internal_kernels(1.5, 3) == 1.5 * 3 + 0.25
    assert _through_internal_kernels(-2.0, 7) == _offset.py_func(_scaled.py_func(-2.0, 7))
    for kernel in (_scaled, _offset):
        assert kernel.targetoptions["no_cpython_wrapper"]
        assert not isinstance(kernel._cache, NullCache)  # cached on disk like every kernel
    assert _offset.targetoptions["inline"] == "always"
    assert "inline" not in _scaled.targetoptions
    with pytest.raises(TypeError, match="_scaled is an internal kernel"):
        _scaled(1.0, 2)
    with pytest.raises(TypeError, match="_offset is an internal kernel"):
        _offset(1.0)
