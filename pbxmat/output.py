"""Writing results: a run's directory appears complete or not at all, and never over the user's.

Every command that writes a directory claims the target with :func:`claim_output` before it
computes anything: the target is checked (:func:`prepare_output`), a lock file beside it names
the run (a second run onto the same target is refused), and the run's temporary directory
``.NAME.pbxmat-partial`` is created beside it, which proves the location writable.  The results
are written through :func:`atomic_directory` into ``.NAME.pbxmat-partial/out``, which is renamed
onto ``NAME`` only when every file is in place, so an interrupted or failed run never leaves a
half-written ``NAME``.  The temporary directory also holds the journal of the run's finished
evaluations (:mod:`pbxmat.journal`): it is kept when the run is interrupted, for ``--resume``,
and removed with the directory when the results are in place.

The policy:

- a target that does not exist, or an empty directory, is written;
- a directory pbxmat wrote (it holds the marker file :data:`MARKER`, which lists the files of the
  run) is replaced only when asked (``overwrite``, the commands' ``--overwrite``), and only while
  it holds nothing but the files that marker lists;
- anything else is refused: a non-empty directory pbxmat did not write, a file, a symbolic link,
  the current directory or one of its parents, the home directory and its parents, the
  filesystem root, an empty name, a location under a regular file, an unwritable parent, a
  read-only target, a location where the temporary directory cannot be made (under /proc, on a
  read-only mount, a name too long), a target another live run holds.  The refusal is one line
  (:class:`~pbxmat.errors.InputError`), and nothing is left behind.
"""

from __future__ import annotations

import errno
import fcntl
import hashlib
import json
import math
import os
import shutil
import tempfile
from collections.abc import Iterator, Mapping
from contextlib import contextmanager, suppress
from datetime import datetime, timezone
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from pbxmat.errors import InputError, RunInterrupted

if TYPE_CHECKING:
    from pbxmat.journal import Journal

#: name of the file that marks a directory as written by pbxmat (JSON: command, date, files)
MARKER = ".pbxmat-run"


def to_jsonable(obj: Any) -> Any:
    """Convert numpy scalars/arrays and non-finite floats (-> None) for strict JSON."""
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        x = float(obj)
        return x if math.isfinite(x) else None
    return obj


def dumps(summary: dict[str, Any]) -> str:
    """JSON text of a summary (strict JSON: NaN and inf become null)."""
    return json.dumps(to_jsonable(summary), indent=2, allow_nan=False)


def _files_under(directory: Path) -> list[str]:
    """Relative POSIX paths of the files (and links) below ``directory``, sorted."""
    return sorted(p.relative_to(directory).as_posix() for p in directory.rglob("*")
                  if not p.is_dir() or p.is_symlink())


def read_marker(directory: str | Path) -> dict[str, Any] | None:
    """The marker of a directory pbxmat wrote (command, date, files), or None."""
    try:
        marker = json.loads((Path(directory) / MARKER).read_text())
    except (OSError, ValueError):
        return None
    if not (isinstance(marker, dict) and isinstance(marker.get("files"), list)):
        return None
    return marker


def _forbidden(real: Path) -> str | None:
    """Why ``real`` (symlinks resolved) may never be a target, or None."""
    cwd = Path.cwd().resolve()
    what = None
    if real == Path(real.anchor):
        what = "the filesystem root"
    elif real == cwd:
        what = "the current directory"
    elif cwd.is_relative_to(real):
        what = "a parent of the current directory"
    else:
        try:
            home = Path.home().resolve()
        except (RuntimeError, KeyError):  # pragma: no cover - no home directory known
            return None
        if real == home:
            what = "the home directory"
        elif home.is_relative_to(real):
            what = "a parent of the home directory"
    return None if what is None else f"{what} is never an output directory; name a new one"


def _check_existing(path: Path, overwrite: bool) -> str | None:
    """Why the existing ``path`` may not be replaced, or None."""
    if path.is_symlink():
        return "exists and is a symbolic link; name a new directory"
    if not path.is_dir():
        return "exists and is not a directory"
    if not os.access(path, os.R_OK | os.W_OK | os.X_OK):
        return "exists and is read-only"
    present = _files_under(path)
    if not present:
        return None  # an empty directory: nothing of the user's is lost
    marker = read_marker(path)
    if marker is None:
        return ("exists and holds files pbxmat did not write; name a new directory "
                "(--overwrite replaces only directories pbxmat wrote)")
    extra = sorted(set(present) - set(marker["files"]) - {MARKER})
    if extra:
        more = f" and {len(extra) - 1} more" if len(extra) > 1 else ""
        return (f"exists and holds a pbxmat run with files pbxmat did not write "
                f"('{extra[0]}'{more}); move them or name a new directory")
    if not overwrite:
        what = f"'{marker.get('command', 'pbxmat')}' of {marker.get('date', '?')}"
        return f"exists and holds an earlier pbxmat run ({what}); add --overwrite to replace it"
    return None


def _check_parent(path: Path) -> str | None:
    """Why the directory ``path`` cannot be created (nearest existing ancestor), or None."""
    parent = path.parent
    while not parent.exists() and not parent.is_symlink():
        if parent == parent.parent:  # pragma: no cover - the root always exists
            break
        parent = parent.parent
    if not parent.is_dir():
        return f"'{parent}' is not a directory"
    if not os.access(parent, os.W_OK | os.X_OK):
        return f"cannot create it: '{parent}' is not writable"
    return None


def prepare_output(target: str | os.PathLike[str], overwrite: bool = False,
                   option: str = "--out") -> Path:
    """Check an output directory before any computation (the policy of the module docstring).

    Creates nothing.

    Parameters
    ----------
    target : path-like
        The directory a command is asked to write.
    overwrite : bool
        Replace a directory pbxmat wrote before (``--overwrite``).
    option : str
        The option's name in the error message.

    Returns
    -------
    Path
        The absolute target (symbolic links of its parents kept).

    Raises
    ------
    InputError
        One line naming the option, the target and why it is refused.
    """
    text = os.fspath(target)
    if not text.strip():
        raise InputError(f"{option} '{text}': give the name of a new directory, e.g. "
                         f"{option} runs/NAME")
    path = Path(os.path.abspath(text))
    try:
        why = _forbidden(Path(os.path.realpath(path)))
        if why is None and (path.exists() or path.is_symlink()):
            why = _check_existing(path, overwrite) or _check_parent(path)
        elif why is None:
            why = _check_parent(path)
    except OSError as exc:
        why = f"cannot be checked ({exc.strerror or exc})"
    if why is not None:
        raise InputError(f"{option} '{text}': {why}")
    return path


def _marker_text(command: str, files: list[str]) -> str:
    from pbxmat import __version__

    return json.dumps({"written_by": f"pbxmat {__version__}", "command": command,
                       "date": _now(), "files": files}, indent=1) + "\n"


def _now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


def _replace(tmp: Path, target: Path, overwrite: bool, option: str) -> None:
    """Rename ``tmp`` onto ``target``; an earlier run there goes only once the new one is in."""
    prepare_output(target, overwrite, option)  # the target may have changed during the run
    old = None
    if target.exists():
        old = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".old", dir=target.parent))
        os.replace(target, old)  # onto the empty placeholder
    try:
        os.replace(tmp, target)
    except OSError:
        if old is not None:
            os.replace(old, target)  # the earlier run back in its place
        raise
    if old is not None:
        shutil.rmtree(old)  # only pbxmat's files (checked by prepare_output) or nothing


def sibling(target: Path, suffix: str) -> Path:
    """The hidden sibling ``.NAME<suffix>`` of ``target`` (a name within the 255 bytes of a
    file name: a long NAME is replaced by its hash)."""
    name = f".{target.name}{suffix}"
    if len(os.fsencode(name)) > 255:
        digest = hashlib.sha256(os.fsencode(target.name)).hexdigest()[:24]
        name = f".pbxmat-{digest}{suffix}"
    return target.parent / name


class _Lock:
    """The claim of one output directory: a lock file beside it, ``.NAME.pbxmat-lock``, holding
    its holder's process id, command and start date.

    A POSIX record lock (``fcntl.lockf``) belongs to the process that took it: the workers it
    forks do not hold it, and the kernel drops it when the process ends, however it ends
    (``kill -9`` included).  A lock file left by a dead process is therefore unlocked, and the
    next run takes it over.  The holder removes the file while it still holds the lock; a run
    that opened the file just before checks after locking that the name still leads to it.
    """

    def __init__(self, path: Path, fd: int) -> None:
        self.path = path
        self._fd = fd

    @classmethod
    def acquire(cls, path: Path, command: str) -> _Lock | dict[str, Any]:
        """The lock, or (when a live process holds it) what its file says of the holder."""
        while True:
            fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
            try:
                fcntl.lockf(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as exc:
                if exc.errno not in (errno.EACCES, errno.EAGAIN):
                    os.close(fd)
                    raise
                holder = _read_holder(fd)
                os.close(fd)
                return holder
            try:
                current = os.stat(path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                current = False
            if current:
                os.ftruncate(fd, 0)
                os.write(fd, json.dumps({"pid": os.getpid(), "command": command,
                                         "started": _now()}).encode() + b"\n")
                return cls(path, fd)
            os.close(fd)  # its holder removed it meanwhile: lock the new file

    def release(self) -> None:
        """Remove the lock file and drop the lock."""
        with suppress(OSError):
            os.unlink(self.path)
        os.close(self._fd)


def _read_holder(fd: int) -> dict[str, Any]:
    try:
        holder = json.loads(os.pread(fd, 4096, 0) or b"{}")
    except (OSError, ValueError):
        holder = {}
    return holder if isinstance(holder, dict) else {}


def _make_parents(directory: Path) -> list[Path]:
    """Create ``directory`` and its missing parents; the ones created, outermost first."""
    missing = []
    while not directory.exists() and not directory.is_symlink():
        missing.append(directory)
        directory = directory.parent
    created: list[Path] = []
    try:
        for d in reversed(missing):
            os.mkdir(d)
            created.append(d)
    except OSError:
        _remove_empty(created)
        raise
    return created


def _remove_empty(directories: list[Path]) -> None:
    for d in reversed(directories):
        with suppress(OSError):
            os.rmdir(d)


#: inside a run's temporary directory: its marker (command, process, date), the journal of its
#: finished evaluations (pbxmat.journal.JOURNAL_FILE) and ``out``, the results being written
PARTIAL_SUFFIX, LOCK_SUFFIX, PARTIAL_MARKER = ".pbxmat-partial", ".pbxmat-lock", ".pbxmat-partial"
#: the output directories this process has claimed (:func:`claim_output`), by absolute target
_CLAIMED: dict[Path, RunDirectory] = {}


class RunDirectory:
    """An output directory claimed for one run (:func:`claim_output`).

    Attributes
    ----------
    path : Path
        The target (absolute).
    partial : Path
        The run's temporary directory ``.NAME.pbxmat-partial`` beside it.
    out : Path
        ``partial/out``, where the results are written; renamed onto ``path`` at the end.
    journal : pbxmat.journal.Journal or None
        The finished evaluations, once :meth:`open_journal` was called.
    """

    def __init__(self, text: str, path: Path, option: str, overwrite: bool,
                 command: str) -> None:
        self.text, self.path, self.option = text, path, option
        self.overwrite, self.command = overwrite, command
        self.partial = sibling(path, PARTIAL_SUFFIX)
        self.out = self.partial / "out"
        self.journal: Journal | None = None
        self.committed = False
        self._lock: _Lock | None = None
        self._created: list[Path] = []
        self._owns_partial = False
        self._journal_opened = False
        self._write_failed = False

    # -- claiming -------------------------------------------------------------------------
    def _refuse(self, why: str) -> InputError:
        return InputError(f"{self.option} '{self.text}': {why}")

    def _claim(self, resume: bool) -> None:
        self._created = _make_parents(self.path.parent)
        lock = _Lock.acquire(sibling(self.path, LOCK_SUFFIX), self.command)
        if not isinstance(lock, _Lock):
            since = f", since {lock['started']}" if lock.get("started") else ""
            raise self._refuse(f"another pbxmat run is writing there ('{lock.get('command', '?')}"
                               f"', process {lock.get('pid', '?')}{since}); wait for it to end "
                               "or name another directory")
        self._lock = lock
        prepare_output(self.text, self.overwrite, self.option)  # as it is now that it is ours
        if self.partial.exists() or self.partial.is_symlink():
            self._take_over(resume)
        else:
            os.mkdir(self.partial)
        self._owns_partial = True
        (self.partial / PARTIAL_MARKER).write_text(json.dumps(
            {"command": self.command, "pid": os.getpid(), "started": _now()}) + "\n")
        os.mkdir(self.out)

    def _take_over(self, resume: bool) -> None:
        """The temporary directory of an earlier run that is gone (its lock was free)."""
        from pbxmat.journal import JOURNAL_FILE, count_records

        partial = self.partial
        if partial.is_symlink() or not (partial / PARTIAL_MARKER).is_file():
            raise self._refuse(f"'{partial}' exists and pbxmat did not make it; move it away")
        kept = count_records(partial / JOURNAL_FILE)
        if kept and resume:
            for entry in partial.iterdir():  # the journal stays; half-written results go
                if entry.is_dir() and not entry.is_symlink():
                    shutil.rmtree(entry)
                elif entry.name != JOURNAL_FILE:
                    entry.unlink()
            return
        if kept and not self.overwrite:
            raise self._refuse(f"an interrupted run left {kept} finished evaluations in "
                               f"'{partial}'; add --resume to continue it, or --overwrite to "
                               "discard them")
        shutil.rmtree(partial)
        os.mkdir(partial)

    def open_journal(self, inputs: Mapping[str, Any]) -> Journal:
        """The journal of this run's finished evaluations, for a run of ``inputs`` (see
        :meth:`pbxmat.journal.Journal.open`: the journal an interrupted run left here, when it
        was written by this code for the same inputs, else a refusal)."""
        from pbxmat.journal import JOURNAL_FILE, Journal

        self.journal = Journal.open(self.partial / JOURNAL_FILE, inputs)
        self._journal_opened = True
        return self.journal

    # -- ending ---------------------------------------------------------------------------
    def commit(self, command: str) -> None:
        """Mark ``out`` (:data:`MARKER`) and rename it onto the target; the journal goes."""
        (self.out / MARKER).write_text(_marker_text(command, _files_under(self.out)))
        _replace(self.out, self.path, self.overwrite, self.option)
        self.committed = True
        if self.journal is not None:
            self.journal.close()
        shutil.rmtree(self.partial, ignore_errors=True)

    def _kept(self) -> int:
        """How many finished evaluations the journal keeps (0 without a journal)."""
        from pbxmat.journal import JOURNAL_FILE, count_records

        if self.journal is not None:
            self.journal.close()
            return len(self.journal)
        return count_records(self.partial / JOURNAL_FILE)

    def resume_hint(self) -> str:
        return (f"{self._kept()} finished evaluations are kept in '{self.partial}': run the "
                "same command again with --resume to continue")

    def _end(self, exc: BaseException | None) -> BaseException | None:
        """Release the claim after the run's block; the exception to raise instead, if any.

        The journal stays when the run was interrupted, when its results could not be
        written, or when it came from an earlier run and this one failed before opening it;
        otherwise the temporary directory goes, with the parents this claim created.
        """
        replace = None
        if not self.committed and self._owns_partial:
            interrupted = isinstance(exc, KeyboardInterrupt)
            keep = (interrupted or self._write_failed or not self._journal_opened) and \
                self._kept() > 0
            if keep:
                shutil.rmtree(self.out, ignore_errors=True)
                if interrupted:
                    why = str(exc) or "interrupted"
                    replace = RunInterrupted(f"{why}; {self.resume_hint()}")
            else:
                if self.journal is not None:
                    self.journal.close()
                shutil.rmtree(self.partial, ignore_errors=True)
        if self._lock is not None:
            self._lock.release()
        if not self.committed:
            _remove_empty(self._created)  # only those still empty
        return replace


@contextmanager
def claim_output(target: str | os.PathLike[str], *, overwrite: bool = False,
                 resume: bool = False, command: str = "pbxmat",
                 option: str = "--out") -> Iterator[RunDirectory]:
    """Claim the output directory ``target`` for the ``with`` block, before any work.

    The target is checked (:func:`prepare_output`), its missing parents are made, the lock
    beside it is taken (a second run onto the same target is refused, naming the first), and
    the run's temporary directory ``.NAME.pbxmat-partial`` is created there, which proves the
    location writable: a location under /proc, under a regular file, on a read-only mount or
    with a name too long fails here in one line.  Inside the block :func:`atomic_directory` of
    the same target writes into it; :meth:`RunDirectory.open_journal` keeps the finished
    evaluations there.

    An earlier run's temporary directory is taken over: with ``resume`` its journal is
    continued; with ``overwrite`` it is discarded; without either a journal there is a refusal
    (one line saying both ways); one without a journal is removed.

    When the block ends without having written its results, the temporary directory is removed
    (with the parents made here), unless finished evaluations are worth keeping: then an
    interrupt (Ctrl-C, SIGTERM, a lost worker) leaves as :class:`~pbxmat.errors.RunInterrupted`
    with the one line that says how to resume.

    Raises
    ------
    InputError
        The target is refused, another run holds it, an earlier run's journal is there
        without --resume or --overwrite, or the location is not writable.
    """
    path = prepare_output(target, overwrite, option)
    text = os.fspath(target)
    if path in _CLAIMED:
        raise InputError(f"{option} '{text}': this process is already writing there")
    run = RunDirectory(text, path, option, overwrite, command)
    try:
        run._claim(resume)
    except BaseException as exc:
        run._end(exc)
        if isinstance(exc, OSError):
            where = f"'{exc.filename}': " if exc.filename else ""
            raise InputError(f"{option} '{text}': cannot write there ({where}"
                             f"{exc.strerror or exc})") from None
        raise
    _CLAIMED[path] = run
    try:
        yield run
    except BaseException as exc:
        _CLAIMED.pop(path, None)
        replace = run._end(exc)
        if replace is not None:
            raise replace from None
        raise
    _CLAIMED.pop(path, None)
    run._end(None)


@contextmanager
def atomic_directory(target: str | os.PathLike[str], *, overwrite: bool = False,
                     command: str = "pbxmat", option: str = "--out") -> Iterator[Path]:
    """Yield a temporary directory that becomes ``target`` when the block ends without error.

    Inside :func:`claim_output` of the same target this is the claimed run's ``out``
    directory; otherwise the target is claimed for the block.  When the block ends, the marker
    :data:`MARKER` (``command``, the date and the files written) is added and the directory is
    renamed onto ``target`` (checked again with :func:`prepare_output` first); an earlier
    pbxmat run there (with ``overwrite``) is removed only after the new one is in place.  On
    any error, an interrupt included, the results are removed and ``target`` is left as it was.

    Raises
    ------
    InputError
        The target is refused, or the files or the rename fail (disk full, permissions changed
        during the run): one line; a journal of finished evaluations is kept for --resume.
    """
    run = _CLAIMED.get(Path(os.path.abspath(os.fspath(target)))) if os.fspath(target) else None
    if run is None:
        with claim_output(target, overwrite=overwrite, command=command, option=option), \
                atomic_directory(target, overwrite=overwrite, command=command,
                                 option=option) as out:
            yield out
        return
    run.overwrite = run.overwrite or overwrite
    try:
        yield run.out
        run.commit(command)
    except OSError as exc:
        run._write_failed = True
        hint = f"; {run.resume_hint()}" if run._kept() else ""
        raise InputError(f"{option} '{os.fspath(target)}': cannot write the results "
                         f"({exc.strerror or exc}){hint}") from None
