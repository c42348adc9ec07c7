"""The README tells the truth (issue 17 item 9): its cheap examples, run as printed, print
exactly the blocks the README shows (benchmarks/readme.py rewrites them; the expensive examples
are left to that script)."""

from __future__ import annotations

import importlib.util
import shutil
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("readme_blocks", ROOT / "benchmarks" / "readme.py")
readme = importlib.util.module_from_spec(_spec)
sys.modules["readme_blocks"] = readme  # dataclasses look their module up there
_spec.loader.exec_module(readme)

TEXT = readme.README.read_text()
CHEAP = [c for c in readme.commands(TEXT) if c.cheap]


def test_the_readme_marks_its_examples_and_every_block_has_a_command():
    names = [c.name for c in readme.commands(TEXT)]
    assert {"critical-velocity", "point", "bad-override", "calibration", "dropweight",
            "dropweight.2", "dropweight.3"} <= set(names)
    assert set(readme.printed_blocks(TEXT)) <= set(names)
    assert {c.name for c in CHEAP} == {"point", "bad-override"}
    # the calibration example writes below runs/, never into tracked files
    calibration = next(c for c in readme.commands(TEXT) if c.name == "calibration")
    out = calibration.args[calibration.args.index("--out") + 1]
    assert out.startswith("runs/")


@pytest.mark.parametrize("command", CHEAP, ids=[c.name for c in CHEAP])
def test_cheap_examples_print_what_the_readme_shows(command):
    scratch = readme.scratch_directory()
    try:
        got = readme.run(command, scratch)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    new = readme.rewrite(TEXT, {command.name: got})
    assert readme.printed_blocks(new)[command.name] == readme.printed_blocks(TEXT)[command.name]


def test_rewrite_puts_in_blocks_and_times():
    text = ("<!-- readme-example: x cheap -->\n```sh\npbxmat params   # about 9 s\n```\n"
            "<!-- readme-output: x -->\n```\nold\n```\n"
            "takes <!-- readme-time: x -->about 9 s<!-- /readme-time -->.\n")
    got = readme.Outcome(stdout="new\nlines\n", stderr="", status=0, wall_s=2.4)
    new = readme.rewrite(text, {"x": got})
    assert "```\nnew\nlines\n```" in new and "# about 2 s" in new
    assert "<!-- readme-time: x -->about 2 s<!-- /readme-time -->" in new
    assert readme.about(151.6) == "about 2.5 min" and readme.about(0.2) == "about 1 s"


def test_check_ignores_the_run_time_a_command_prints_but_not_its_results():
    line = "cost 0.01905 -> 8.9431e-05; 31 evaluations, 102 model runs, {} s"
    assert readme.comparable(line.format("4.8")) == readme.comparable(line.format("2.3"))
    assert readme.comparable(line.format("4.8")) != readme.comparable(
        line.replace("31 evaluations", "32 evaluations").format("4.8"))
