"""The two-process compile of a drop-weight model's kernels (pbxmat.dropweight.warm_up): its
parts compile the specialisations an evaluation calls, so that after it an evaluation compiles
no kernel; when it runs; what a failure or Ctrl-C leaves."""

from __future__ import annotations

import ast
import collections
import multiprocessing
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numba
import pytest

from pbxmat import kernel_cache
from pbxmat.dropweight import warm_up
from pbxmat.kernel_cache import CompileStep
from pbxmat.parameters import load_parameters
from pbxmat.processes import usable_cores

ROOT = Path(__file__).resolve().parents[1]

#: counts every kernel a block of code compiles or loads from the disk cache (numba looks in
#: the cache only for a specialisation this process does not hold)
COUNTER = """
import numba.core.caching
from numba.core import event

reached = []
load = numba.core.caching.Cache.load_overload
def counted(self, sig, target_context):
    reached.append(("load", self._py_func.__qualname__))
    return load(self, sig, target_context)
numba.core.caching.Cache.load_overload = counted

class Compiles(event.Listener):
    def on_start(self, ev):
        reached.append(("compile", ev.data["dispatcher"].py_func.__qualname__))
    def on_end(self, ev):
        pass
event.register("numba:compile", Compiles())
"""

#: a short evaluation of the critical-velocity search with the drop-weight model {model!r} (its
#: kernels' types do not depend on the velocity, the mesh or the duration)
EVALUATION = """
from criteria.dropweight import DropWeightEvaluator
from pbxmat.parameters import load_parameters
DropWeightEvaluator.from_parameters(load_parameters(None), model={model!r},
                                    duration_s=10e-6)(6.0)
"""

#: the two compiling processes' steps of the model {model!r}, here one after the other
PARTS = """
from pbxmat.dropweight.warm_up import compile_plan
from pbxmat.parameters import load_parameters
for steps in compile_plan({model!r}, load_parameters(None)):
    for step in steps:
        step.run()
"""

#: the first run's compile of the model {model!r} (the two processes)
COMPILE = """
from pbxmat.dropweight.warm_up import compile_kernels
from pbxmat.parameters import load_parameters
assert compile_kernels(load_parameters(None), model={model!r})
"""


#: appends each kernel this process and the processes forked after it compile, with the
#: compiling process's pid and the argument types, to the file $PBXMAT_TEST_COMPILE_LOG
COMPILE_LOG = """
import os
from numba.core import event

class Logged(event.Listener):
    def on_start(self, ev):
        f = ev.data["dispatcher"].py_func
        with open(os.environ["PBXMAT_TEST_COMPILE_LOG"], "a") as out:
            out.write(f"{os.getpid()}\\t{f.__module__}.{f.__qualname__}\\t"
                      f"{ev.data['args']}\\n")
    def on_end(self, ev):
        pass
event.register("numba:compile", Logged())
"""

#: the column's kernels its compile plan puts in one of the two processes, and the material
#: and control kernels under them (``pbxmat.dropweight.column.compile_plan``): each is
#: compiled by one process only, the other waiting for it and loading it from the cache
PLANNED = [f"pbxmat.{name}" for name in (
    "material.update.terms_of", "material.model.state_terms", "material.update.stress_rate_of",
    "material.update.rates_of", "material.model.rates_at",
    "material.update.implicit_plastic_step", "material.update.predict_points",
    "material.update._close_macro", "dropweight.column.advance_column",
    "dropweight.column._record", "dropweight.friction.face_friction_power",
    "dropweight.chain.forces", "dropweight.chain.accelerations",
    "dropweight.chain.wall_friction_step", "dropweight.chain.close_gaps",
    "dropweight.column.start_column", "dropweight.tablet.tablet_start",
    "material.update.open_macro", "material.model.tangent", "linalg.invert",
    "dropweight.tablet._branch_rate",
    "point.control.solve_point", "material.update.begin_update", "material.update.euler_point",
    "material.update.commit_update")]


#: the kernels an evaluation calls with two kinds of argument (a row and a whole array, the
#: chain's two node kinds, the points' read-only and writable states, the r-z contacts' kinetic
#: energy of a node's r and z velocity, each a literal direction)
TWO_SIGNATURES = {"pbxmat.array_copy.copy_matrix", "pbxmat.array_copy.copy_vector",
                  "pbxmat.dropweight.chain.merge", "pbxmat.point.integrators.range_violation",
                  "pbxmat.dropweight.rz.contact._kinetic"}


def _reached(first: str, then: str, **env: str) -> list[tuple[str, str]]:
    """The kernels ``then`` compiles or loads in a fresh process after ``first`` ran (this
    session's kernel cache unless ``env`` sets NUMBA_CACHE_DIR)."""
    script = first + COUNTER + then + "\nprint(reached)\n"
    done = subprocess.run([sys.executable, "-c", textwrap.dedent(script)], cwd=ROOT,
                          capture_output=True, text=True, timeout=900, check=True,
                          env={**os.environ, **env})
    return ast.literal_eval(done.stdout.strip().splitlines()[-1])


@pytest.mark.skipif(usable_cores() < 2, reason="the two-process compile needs two cores")
@pytest.mark.parametrize("model", ["column", pytest.param("rz", marks=pytest.mark.slow)])
def test_on_a_cold_cache_the_two_processes_compile_everything_an_evaluation_calls(model,
                                                                                  tmp_path):
    # the whole first run on an empty cache (about 27-30 s on two cores for the column, 33 s for
    # the r-z model): afterwards the evaluation only loads from the cache what the compiling
    # processes compiled
    log = tmp_path / "compiles.log"
    reached = _reached(COMPILE_LOG + COMPILE.format(model=model), EVALUATION.format(model=model),
                       NUMBA_CACHE_DIR=str(tmp_path / "cache"), PBXMAT_TEST_COMPILE_LOG=str(log))
    assert [name for kind, name in reached if kind == "compile"] == []
    assert ("load", "advance_column" if model == "column" else "advance") in reached
    compiles = [line.split("\t") for line in log.read_text().splitlines()]
    assert len({pid for pid, _, _ in compiles}) == 2  # the command's process compiled nothing
    # the steps compile no specialisation an evaluation does not call: a step's example
    # arguments of other types than its callers' would add a second one
    signatures = collections.Counter(kernel for kernel, _ in
                                     {(kernel, args) for _, kernel, args in compiles}
                                     if kernel.startswith("pbxmat."))
    assert {kernel for kernel, count in signatures.items() if count > 1} <= TWO_SIGNATURES
    if model == "column":
        # the plan's waits: no kernel of it compiled twice (before the plan, both processes
        # compiled the mixed-control solve at once, and which kernels each compiled depended
        # on which was faster)
        assert {name: [kernel for _, kernel, _ in compiles].count(name) for name in PLANNED} \
            == dict.fromkeys(PLANNED, 1)


@pytest.mark.parametrize("model", ["column", "rz"])
def test_after_an_evaluation_the_plan_compiles_nothing(model):
    # its steps load what the evaluation compiled: the internal kernels the evaluation reaches
    # inside its top-level ones too (that their example arguments have the evaluation's types,
    # the cold-cache test above checks by the signatures); and, for the r-z model, the column's
    # face friction law, which the points' ramp uses (the r-z points take their histories from
    # the r-z fields)
    reached = _reached(EVALUATION.format(model=model), PARTS.format(model=model))
    assert [name for kind, name in reached if kind == "compile"] == []
    assert (("load", "tau_face") in reached) == (model == "rz")


def test_the_record_of_compiled_kernels_names_the_checkout(tmp_path, monkeypatch):
    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path))
    assert not kernel_cache.was_loaded("column")
    kernel_cache.record_loaded("column")
    assert kernel_cache.was_loaded("column") and not kernel_cache.was_loaded("rz")
    records = list(tmp_path.glob(f"{kernel_cache.LOADED}column-*"))
    assert len(records) == 1
    # another checkout of the same source has its own numba files there, and its own record
    monkeypatch.setattr(kernel_cache, "_ROOT", tmp_path / "another-checkout")
    assert not kernel_cache.was_loaded("column")


def test_compile_kernels_runs_only_on_a_cold_cache_with_two_cores(monkeypatch):
    recorded = []
    monkeypatch.setattr(warm_up, "record_loaded", recorded.append)
    params = load_parameters(None)
    monkeypatch.setattr(warm_up, "was_loaded", lambda name: True)
    assert not warm_up.compile_kernels(params)
    monkeypatch.setattr(warm_up, "was_loaded", lambda name: False)
    monkeypatch.setattr(warm_up, "usable_cores", lambda: 1)
    assert not warm_up.compile_kernels(params)
    assert recorded == []
    monkeypatch.setattr(warm_up, "usable_cores", lambda: 2)
    assert warm_up.compile_kernels(params)  # the compiling processes load from the cache
    assert recorded == ["column"]


def test_a_failed_compiling_process_leaves_no_record_and_the_other_does_not_wait(monkeypatch,
                                                                                 tmp_path):
    recorded = []
    monkeypatch.setattr(warm_up, "record_loaded", recorded.append)
    monkeypatch.setattr(warm_up, "was_loaded", lambda name: False)
    monkeypatch.setattr(warm_up, "usable_cores", lambda: 2)

    def broken():
        raise RuntimeError("no compiler")

    # the first process fails at its first step, which the second's waits name; the second
    # then compiles (here: loads) its kernels itself and ends, rather than waiting for ever
    first, second = warm_up.compile_plan("column", load_parameters(None))
    witness = tmp_path / "second-process-done"
    plan = ((first[0]._replace(run=broken),) + first[1:],
            second + (CompileStep("witness", witness.touch),))
    assert any(first[0].name in step.after for step in second)
    monkeypatch.setattr(warm_up, "compile_plan", lambda model, params: plan)
    if "fork" not in multiprocessing.get_all_start_methods():
        pytest.skip("the patched compiling process needs fork")
    assert not warm_up.compile_kernels(load_parameters(None))
    assert recorded == []
    assert witness.exists()


def test_a_plan_whose_step_waits_for_its_own_process_is_refused(monkeypatch):
    from pbxmat.dropweight import column

    def nothing():
        pass

    own = ((CompileStep("a", nothing), CompileStep("b", nothing, after=("a",))),
           (CompileStep("c", nothing),))
    monkeypatch.setattr(column, "compile_plan", lambda params: own)
    with pytest.raises(ValueError, match="compile step 'b' waits for \\['a'\\]"):
        warm_up.compile_plan("column", load_parameters(None))


def _processes_naming(text: str) -> list[int]:
    """The pids of the processes whose command line holds ``text`` (Linux /proc)."""
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                if text in (entry / "cmdline").read_bytes().decode(errors="replace"):
                    found.append(int(entry.name))
            except OSError:
                continue
    return found


@pytest.mark.skipif(usable_cores() < 2 or not Path("/proc/self").exists(),
                    reason="the two-process compile needs two cores; the check reads /proc")
def test_ctrl_c_during_the_first_compile_stops_at_once_and_ends_both_processes(tmp_path):
    out = tmp_path / "cv-interrupted"
    command = subprocess.Popen(
        [sys.executable, str(ROOT / "cli.py"), "critical-velocity", "--out", str(out)],
        env={**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}, cwd=ROOT,
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    first = command.stderr.readline()
    assert first.startswith("compiling the model's kernels in two processes")
    time.sleep(3.0)  # inside the compile (about 30 s)
    os.killpg(command.pid, signal.SIGINT)  # a terminal's Ctrl-C reaches the whole group
    stdout, stderr = command.communicate(timeout=60)
    assert command.returncode == 130
    assert stderr.strip().splitlines() == ["error: interrupted"]
    assert "Traceback" not in stderr and stdout == ""
    time.sleep(0.5)
    assert _processes_naming(str(out)) == []  # the compiling processes ended with it
    assert not out.exists()
