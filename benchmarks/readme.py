"""Run the README's examples and rewrite their printed blocks and stated run times (issue 17).

README.md marks what this script owns with HTML comments (invisible on the rendered page):

- ``<!-- readme-example: NAME cheap -->`` (or ``expensive``) before a fenced block of commands:
  one ``pbxmat ...`` command per line (``\\`` continues a line; in ``A && pbxmat ...`` only the
  pbxmat part runs), several commands named NAME, NAME.2, NAME.3 ...  A trailing comment
  ``# about 40 s`` on a command's line is rewritten with that command's measured wall time;
- ``<!-- readme-output: NAME -->`` (or ``NAME stderr``) before the fenced block that shows
  what the command NAME printed on stdout (or its error lines on stderr);
- ``<!-- readme-time: NAME -->about 2 s<!-- /readme-time -->`` in the prose: NAME's wall time.

The commands run in a scratch directory holding a link to the repository's ``data/``, so their
``runs/...`` outputs never touch the checkout; afterwards the calibration example's outputs are
copied into the shipped ``data/calibration/example/``.  The cheap examples take seconds (a test,
tests/test_readme.py, runs them and compares their blocks with the README); the expensive ones
(critical-velocity, sweep, dropweight at 40 cells, the calibration) take minutes:

    python benchmarks/readme.py            # every example: rewrites README.md
    python benchmarks/readme.py --cheap    # the cheap ones only
    python benchmarks/readme.py --check    # compare (not printed run times); exit 1 on a difference
"""

from __future__ import annotations

import argparse
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
#: outputs of an example copied into the checkout after a run: (example, file, destination)
SHIPPED = [("calibration", name, f"data/calibration/example/{name}")
           for name in ("fitted.toml", "fit.png", "residuals.csv", "summary.json")]

EXAMPLE = re.compile(r"<!-- readme-example: (\S+) (cheap|expensive) -->\n```[a-z]*\n(.*?)```",
                     re.S)
OUTPUT = re.compile(r"(<!-- readme-output: (\S+)(?: (stderr))? -->\n```[a-z]*\n)(.*?)(```)", re.S)
TIME = re.compile(r"(<!-- readme-time: (\S+) -->)(.*?)(<!-- /readme-time -->)", re.S)
ABOUT = re.compile(r"# about [0-9.]+ (?:s|min)\b")


@dataclass(frozen=True)
class Command:
    """One README command: its name, whether it is cheap, its argument list after ``pbxmat``
    and the README line it came from."""

    name: str
    cheap: bool
    args: tuple[str, ...]
    line: str


@dataclass(frozen=True)
class Outcome:
    """What a command printed and how long it took [s]."""

    stdout: str
    stderr: str
    status: int
    wall_s: float


def commands(text: str) -> list[Command]:
    """The README's marked commands, in order."""
    found = []
    for match in EXAMPLE.finditer(text):
        name, cost, body = match.groups()
        lines = body.replace("\\\n", " ").splitlines()
        runnable = [line for line in lines if "pbxmat " in line]
        for k, line in enumerate(runnable, start=1):
            command = line.split("&&")[-1].split("#")[0]
            args = shlex.split(command)
            if args[0] != "pbxmat":
                raise SystemExit(f"README example {name}: {line!r} is not a pbxmat command")
            found.append(Command(name if k == 1 else f"{name}.{k}", cost == "cheap",
                                 tuple(args[1:]), line))
    return found


def run(command: Command, scratch: Path) -> Outcome:
    """Run a command in ``scratch`` (which links the repository's data/)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT), COLUMNS="100")
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "cli", *command.args], cwd=scratch, env=env,
                          capture_output=True, text=True)
    return Outcome(proc.stdout, proc.stderr, proc.returncode, time.perf_counter() - start)


def scratch_directory() -> Path:
    """A new directory with ``data`` linked to the repository's data/ (removed by the caller)."""
    scratch = Path(tempfile.mkdtemp(prefix="pbxmat-readme-"))
    (scratch / "data").symlink_to(ROOT / "data", target_is_directory=True)
    return scratch


def about(seconds: float) -> str:
    """A stated run time: 'about 2 s', 'about 13 s', 'about 2.5 min'."""
    if seconds < 90.0:
        return f"about {max(round(seconds), 1)} s"
    return f"about {round(seconds / 30.0) / 2:g} min"


def rewrite(text: str, outcomes: dict[str, Outcome]) -> str:
    """The README text with the printed blocks and times of ``outcomes`` put in."""

    def output(match: re.Match) -> str:
        head, name, stream, old, tail = match.groups()
        if name not in outcomes:
            return match.group(0)
        got = outcomes[name]
        printed = got.stderr if stream else got.stdout
        return head + printed.rstrip("\n") + "\n" + tail

    def stated(match: re.Match) -> str:
        head, name, old, tail = match.groups()
        return head + about(outcomes[name].wall_s) + tail if name in outcomes else match.group(0)

    text = OUTPUT.sub(output, text)
    text = TIME.sub(stated, text)
    for command in commands(text):
        if command.name in outcomes and ABOUT.search(command.line):
            new = ABOUT.sub(f"# {about(outcomes[command.name].wall_s)}", command.line)
            text = text.replace(command.line, new, 1)
    return text


def printed_blocks(text: str) -> dict[str, str]:
    """The README's printed blocks by command name (without the final newline)."""
    return {m.group(2): m.group(4).rstrip("\n") for m in OUTPUT.finditer(text)}


#: a run time a command prints itself (the calibration's "..., 102 model runs, 2.3 s")
_PRINTED_TIME = re.compile(r"(model runs), [0-9.]+ s\b")


def comparable(block: str) -> str:
    """A printed block without the run time the command printed in it, which ``--check``
    does not compare."""
    return _PRINTED_TIME.sub(r"\1, - s", block)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cheap", action="store_true", help="run the cheap examples only")
    parser.add_argument("--check", action="store_true",
                        help="compare the printed blocks, write nothing (exit 1 on a difference)")
    args = parser.parse_args()
    text = README.read_text()
    todo = [c for c in commands(text) if c.cheap or not args.cheap]
    scratch = scratch_directory()
    outcomes: dict[str, Outcome] = {}
    by_args: dict[tuple[str, ...], Outcome] = {}
    try:
        for command in todo:
            if command.args in by_args:  # the same command twice on the page: run once
                outcomes[command.name] = by_args[command.args]
                continue
            print(f"running {command.name}: pbxmat {' '.join(command.args)}", flush=True)
            outcomes[command.name] = by_args[command.args] = got = run(command, scratch)
            print(f"  exit {got.status} after {got.wall_s:.1f} s", flush=True)
        new = rewrite(text, outcomes)
        if args.check:
            differ = [n for n, block in printed_blocks(new).items()
                      if n in outcomes and comparable(block) != comparable(printed_blocks(text)[n])]
            print("printed blocks differ: " + ", ".join(differ) if differ else "README up to date")
            return 1 if differ else 0
        README.write_text(new)
        for name, file, destination in SHIPPED:
            source = scratch / "runs" / name / file
            if name in outcomes and source.is_file():
                shutil.copyfile(source, ROOT / destination)
        print(f"rewrote {README.relative_to(ROOT)}")
        return 0
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
