"""Two pbxmat environments side by side: the helpers the comparison benchmarks share.

An environment is a python interpreter with pbxmat installed (this checkout's venv, or the
baseline commit's venv, e.g. /work/baseline/.venv).  The benchmarks never import the baseline:
they run it in subprocesses from a neutral directory, either the timing worker
(``benchmarks/evaluation_worker.py``, started by path so both environments run the same code) or
the ``pbxmat`` console script installed beside the interpreter.  Used by
``benchmarks/dropweight.py``, ``benchmarks/critical_velocity.py`` and
``benchmarks/same_answers.py``.
"""

from __future__ import annotations

import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

HERE = Path(__file__).resolve().parent
WORKER = HERE / "evaluation_worker.py"
DEFAULT_BASELINE_PYTHON = Path("/work/baseline/.venv/bin/python")
#: a directory outside every checkout: run from there, no package is shadowed by the cwd
NEUTRAL_CWD = tempfile.gettempdir()


@dataclass(frozen=True)
class Environment:
    """A named python interpreter with pbxmat installed; ``env`` adds environment variables
    (e.g. ``NUMBA_CACHE_DIR``), ``params`` a parameter file its runs load instead of the
    shipped one."""

    name: str
    python: Path
    env: dict[str, str] = field(default_factory=dict)
    #: parameter file of its runs (None: the environment's shipped parameters)
    params: str | None = None

    @property
    def pbxmat(self) -> Path:
        """The ``pbxmat`` console script installed beside the interpreter."""
        script = self.python.parent / "pbxmat"
        if not script.exists():
            sys.exit(f"error: no pbxmat script beside {self.python}")
        return script

    def variables(self) -> dict[str, str]:
        return {**os.environ, **self.env}

    def with_env(self, **env: str) -> Environment:
        return Environment(self.name, self.python, {**self.env, **env}, self.params)

    def with_params(self, params: str | None) -> Environment:
        """The same interpreter running on the parameter file ``params`` (an absolute path)."""
        path = None if params is None else str(Path(params).resolve())
        return Environment(self.name, self.python, self.env, path)

    def source(self) -> str:
        """Where this environment's pbxmat comes from and its git commit (one line)."""
        code = "import os, pbxmat; print(os.path.dirname(os.path.dirname(pbxmat.__file__)))"
        root = subprocess.run([str(self.python), "-c", code], capture_output=True, text=True,
                              cwd=NEUTRAL_CWD, env=self.variables()).stdout.strip()
        commit = subprocess.run(["git", "-C", root, "log", "-1", "--format=%h %cs"],
                                capture_output=True, text=True).stdout.strip()
        where = f"{self.name}: {self.python} -> {root or '?'} ({commit or 'no git commit'})"
        return where + f", parameters {self.params or 'shipped'}"


def current_environment() -> Environment:
    """The interpreter running the benchmark (this checkout's venv)."""
    return Environment("new", Path(sys.executable))


def baseline_environment(python: str | None, root: str | None = None) -> Environment | None:
    """The baseline of ``--baseline-root`` (a checkout of the baseline commit, e.g. from ``git
    archive 1b2f049``, run by this interpreter with it first on PYTHONPATH and on its own
    shipped parameter file) or of ``--baseline-python`` (default
    /work/baseline/.venv/bin/python when it exists); None, with a printed note, when there is
    none."""
    if root is not None:
        checkout = Path(root).resolve()
        if not (checkout / "pbxmat" / "__init__.py").is_file():
            sys.exit(f"error: --baseline-root {root}: no pbxmat checkout there")
        return Environment("baseline", Path(sys.executable), {"PYTHONPATH": str(checkout)},
                           str(checkout / "data" / "pbx_hmx95.toml"))
    path = Path(python) if python else DEFAULT_BASELINE_PYTHON
    if not path.exists():
        print(f"note: no baseline python at {path}: the baseline columns are skipped")
        return None
    return Environment("baseline", path)


def add_baseline_option(parser: Any) -> None:
    parser.add_argument("--baseline-python", default=None, metavar="PATH",
                        help="python of the baseline environment "
                             f"[default: {DEFAULT_BASELINE_PYTHON} if it exists]")
    parser.add_argument("--baseline-root", default=None, metavar="DIR",
                        help="a checkout of the baseline commit, run by this python with DIR "
                             "on PYTHONPATH and its own data/pbx_hmx95.toml (instead of "
                             "--baseline-python)")


class Worker:
    """One running timing worker (``evaluation_worker.py``) in an environment."""

    def __init__(self, environment: Environment) -> None:
        self.environment = environment
        self.log = tempfile.TemporaryFile(mode="w+")  # the worker's stderr, shown if it fails
        command = [str(environment.python), str(WORKER)]
        if environment.params:
            command.append(environment.params)
        start = time.perf_counter()
        self.process = subprocess.Popen(
            command, stdin=subprocess.PIPE,
            stdout=subprocess.PIPE, stderr=self.log, text=True, cwd=NEUTRAL_CWD,
            env=environment.variables())
        hello = self._answer()
        #: wall time from the start of the process to its first answer [s] (interpreter
        #: start and imports)
        self.startup_s = time.perf_counter() - start
        self.import_s: float = hello["import_s"]
        self.root: str = hello["root"]

    def _answer(self) -> dict[str, Any]:
        line = self.process.stdout.readline()
        if not line:
            code = self.process.wait()
            self.log.seek(0)
            tail = "\n".join(self.log.read().splitlines()[-15:])
            sys.exit(f"{tail}\nerror: the {self.environment.name} timing worker "
                     f"({self.environment.python} {WORKER}) stopped with exit status {code}")
        return json.loads(line)

    def evaluate(self, velocity: float, cells: int, duration_s: float) -> dict[str, Any]:
        """Wall times [s] of one evaluation by part (see evaluation_worker.py)."""
        request = {"velocity": velocity, "cells": cells, "duration_s": duration_s}
        self.process.stdin.write(json.dumps(request) + "\n")
        self.process.stdin.flush()
        return self._answer()

    def load_kernels(self) -> dict[str, Any]:
        """Wall and CPU time [s] of ``pbxmat.dropweight.run.load_kernels`` (the commands' load
        of the kernels before their pools fork; see evaluation_worker.py)."""
        self.process.stdin.write(json.dumps({"load_kernels": True}) + "\n")
        self.process.stdin.flush()
        return self._answer()

    def close(self) -> None:
        self.process.stdin.close()
        self.process.wait()
        self.log.close()

    def __enter__(self) -> Worker:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def run_pbxmat(environment: Environment, args: Sequence[str]) -> tuple[float, str, str, int]:
    """Run ``pbxmat ARGS`` of an environment from a neutral directory: (wall [s], stdout,
    stderr, exit status)."""
    start = time.perf_counter()
    done = subprocess.run([str(environment.pbxmat), *args], capture_output=True, text=True,
                          cwd=NEUTRAL_CWD, env=environment.variables())
    return time.perf_counter() - start, done.stdout, done.stderr, done.returncode


def run_python(environment: Environment, args: Sequence[str]) -> tuple[float, str, str, int]:
    """Run ``python -c ARGS...`` of an environment from a neutral directory (as run_pbxmat)."""
    start = time.perf_counter()
    done = subprocess.run([str(environment.python), "-c", *args], capture_output=True,
                          text=True, cwd=NEUTRAL_CWD, env=environment.variables())
    return time.perf_counter() - start, done.stdout, done.stderr, done.returncode


def median(values: Sequence[float]) -> float:
    return statistics.median(values) if values else math.nan


def ratio(baseline: float, new: float) -> float:
    """baseline / new (nan when either is missing)."""
    if math.isnan(baseline) or math.isnan(new) or new == 0.0:
        return math.nan
    return baseline / new


def print_table(table: pd.DataFrame, title: str) -> None:
    """A table on stdout, missing values as '-'."""
    print(f"\n{title}")
    print(table.to_string(index=False, na_rep="-", float_format=lambda x: f"{x:.3f}"))


def write_csv(tables: dict[str, pd.DataFrame], path: str | None) -> None:
    """All tables into one CSV, with a ``table`` column naming each."""
    if path:
        frames = [t.assign(table=name) for name, t in tables.items()]
        pd.concat(frames, ignore_index=True).to_csv(path, index=False)
        print(f"\nwrote {path}")
