"""A journal of finished evaluations, so that an interrupted study resumes instead of restarting.

A long command (a campaign, a sensitivity study, a calibration, a sweep, a critical-velocity
search) is a sequence of independent, deterministic evaluations.  The journal records each one
as it finishes, keyed by a hash of everything that determines it: the evaluating callable with
its settings (parameter values, velocity, cells, duration, model options), its argument, and the
code version (:func:`pbxmat.kernel_cache.source_hash`).  A run started again with ``--resume``
asks for the same evaluations in the same order; those found in the journal are read back (the
very objects the evaluation returned, pickled), the others are computed, and the outputs are
byte for byte those of an uninterrupted run.  Because a key names the evaluation's whole input,
the journal stays correct whatever algorithm places the evaluations: a search that asks for
other velocities only finds fewer of them.

The file holds a header (format, code version, the command and its inputs) and then one frame
per evaluation: a magic number, the payload's length and SHA-256, the pickled ``(key, value)``.
It is flushed after every record, so it survives the process being killed (``kill -9``, a lost
terminal); a frame cut short by such a kill fails its length or checksum and is dropped on the
next open, with everything after it.  A journal whose header names another code version or
other inputs is refused with one line, never mixed in (:meth:`Journal.open`).

The journal holds the pickles of one user's own runs, inside the run's temporary directory
(:mod:`pbxmat.output`); it is read only by ``--resume`` onto that directory.

Keys (:func:`canonical`) are built from a small set of types whose encoding is fixed: None,
bool, int, float (its exact hexadecimal form), str, bytes, sequences, mappings (sorted), numpy
arrays and scalars, paths, enums, :class:`pbxmat.parameters.Parameters` (its values by dotted
name), dataclasses (class and fields), ``functools.partial``, bound methods, and module-level
functions and classes.  Anything else is a TypeError, so that no evaluation is ever keyed on
something whose identity the key does not capture (an object may define
``__journal_key__()`` returning such a value).
"""

from __future__ import annotations

import dataclasses
import enum
import functools
import hashlib
import os
import pickle
import struct
import threading
import types
from collections.abc import Callable, Iterable, Iterator, Mapping
from pathlib import Path, PurePath
from typing import Any

import numpy as np

from pbxmat.errors import InputError

#: file name of the journal inside a run's temporary directory
JOURNAL_FILE = "journal.pbxmat"
#: version of the file layout (a journal of another layout is refused like another code version)
FORMAT = 1
_MAGIC = b"PBXJ"
_FRAME = struct.Struct("<4sI32s")  # magic, payload length, SHA-256 of the payload


def _encode(obj: Any, out: list[bytes]) -> None:
    """Append the canonical encoding of ``obj`` to ``out`` (module docstring)."""
    from pbxmat.parameters import Parameters

    def text(tag: bytes, s: str) -> None:
        data = s.encode("utf-8", "surrogatepass")
        out.append(tag + str(len(data)).encode() + b":" + data)

    if obj is None or isinstance(obj, bool):
        out.append({None: b"N", True: b"T", False: b"F"}[obj])
    elif isinstance(obj, enum.Enum):
        text(b"E", f"{type(obj).__module__}.{type(obj).__qualname__}")
        _encode(obj.value, out)
    elif isinstance(obj, int):
        text(b"i", str(obj))
    elif isinstance(obj, float):
        text(b"f", obj.hex())
    elif isinstance(obj, str):
        text(b"s", obj)
    elif isinstance(obj, bytes):
        out.append(b"b" + str(len(obj)).encode() + b":" + obj)
    elif isinstance(obj, np.ndarray):
        array = np.ascontiguousarray(obj)
        text(b"a", f"{array.dtype.str}{array.shape}")
        out.append(array.tobytes())
    elif isinstance(obj, np.generic):
        _encode(obj.item(), out)
    elif isinstance(obj, PurePath):
        text(b"p", str(obj))
    elif hasattr(obj, "__journal_key__") and not isinstance(obj, type):
        text(b"K", f"{type(obj).__module__}.{type(obj).__qualname__}")
        _encode(obj.__journal_key__(), out)
    elif isinstance(obj, Parameters):
        out.append(b"P")
        _encode({name: obj.get(name) for name in obj.names()}, out)
    elif dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        text(b"D", f"{type(obj).__module__}.{type(obj).__qualname__}")
        _encode({f.name: getattr(obj, f.name) for f in dataclasses.fields(obj)}, out)
    elif isinstance(obj, Mapping):
        items = []
        for key, value in obj.items():
            k: list[bytes] = []
            _encode(key, k)
            v: list[bytes] = []
            _encode(value, v)
            items.append((b"".join(k), b"".join(v)))
        out.append(b"{" + str(len(items)).encode() + b":")
        out.extend(k + v for k, v in sorted(items))
        out.append(b"}")
    elif isinstance(obj, (list, tuple)):
        out.append(b"(" + str(len(obj)).encode() + b":")
        for item in obj:
            _encode(item, out)
        out.append(b")")
    elif isinstance(obj, functools.partial):
        out.append(b"Q")
        _encode((obj.func, obj.args, obj.keywords), out)
    elif isinstance(obj, types.MethodType):
        out.append(b"M")
        _encode((obj.__self__, obj.__func__), out)
    elif isinstance(obj, (types.FunctionType, types.BuiltinFunctionType, type)):
        name = f"{obj.__module__}.{obj.__qualname__}"
        if "<" in name:  # a lambda or a local function: its name does not identify it
            raise TypeError(f"cannot key a journal on the local function {name}")
        text(b"C", name)
    else:
        raise TypeError(f"cannot key a journal on a {type(obj).__module__}."
                        f"{type(obj).__qualname__}")


def canonical(obj: Any) -> bytes:
    """The canonical byte encoding of ``obj`` (module docstring): equal inputs give equal bytes
    in every process and session; a type without a fixed encoding is a TypeError."""
    out: list[bytes] = []
    _encode(obj, out)
    return b"".join(out)


def code_version() -> str:
    """The version of the code that evaluates: :func:`pbxmat.kernel_cache.source_hash`, a hash
    of every source file of pbxmat and criteria and of the numba version."""
    from pbxmat.kernel_cache import source_hash

    return source_hash()


def _inputs_difference(old: Mapping[str, Any], new: Mapping[str, Any]) -> str:
    """The first input that differs, as 'NAME OLD, now NEW'."""
    for name in sorted(set(old) | set(new)):
        if old.get(name) != new.get(name):
            return f"{name} {old.get(name)!r}, now {new.get(name)!r}"
    return "the same inputs"  # pragma: no cover - called only when they differ


class Journal:
    """The finished evaluations of one run (module docstring); use :meth:`Journal.open`.

    ``key in journal``, ``journal[key]``, ``len(journal)``; :meth:`key` builds a key,
    :meth:`record` adds an evaluation, :meth:`memoised` and :meth:`imap` memoise a callable.
    """

    def __init__(self, path: Path, code: str, inputs: dict[str, Any],
                 records: dict[str, Any], handle: Any) -> None:
        self.path = path
        self.code = code
        self.inputs = inputs
        self._records = records
        self._handle = handle
        self.recovered = len(records)
        # the local runs of a target calibration record from threads of their own
        self._lock = threading.Lock()

    @classmethod
    def open(cls, path: str | os.PathLike[str], inputs: Mapping[str, Any], *,
             code: str | None = None, what: str = "--resume") -> Journal:
        """The journal at ``path`` for a run of these ``inputs``: a new one when there is no
        file, else the one there after checking that it was written by this code version for
        the same inputs.

        Parameters
        ----------
        path : path-like
            The journal file (``JOURNAL_FILE`` inside the run's temporary directory).
        inputs : mapping
            What the run computes: the command and every option and input file (hashed) that
            decides its results; JSON-like values, compared whole.
        code : str, optional
            The code version; :func:`code_version` when None.
        what : str
            The option named in a refusal.

        Raises
        ------
        InputError
            The file holds a journal of another code version, other inputs or another layout,
            or is not a journal (one line; the file is left as it is).
        """
        path = Path(path)
        code = code_version() if code is None else code
        inputs = dict(inputs)
        if not path.exists():
            handle = open(path, "xb")  # noqa: SIM115 - kept open for the run's records
            header = {"format": FORMAT, "code": code, "inputs": inputs}
            handle.write(_frame(pickle.dumps(header, protocol=pickle.HIGHEST_PROTOCOL)))
            handle.flush()
            return cls(path, code, inputs, {}, handle)
        handle = open(path, "r+b")  # noqa: SIM115 - kept open for the run's records
        try:
            payloads, good_end = _read_frames(handle)
            header = pickle.loads(payloads[0]) if payloads else None
            if not (isinstance(header, dict) and header.get("format") == FORMAT):
                raise InputError(f"{what}: '{path}' is not a journal this version of pbxmat "
                                 "can read; add --overwrite to discard it and start again")
            if header["code"] != code:
                raise InputError(f"{what}: the journal in '{path.parent}' was written by "
                                 f"another version of the code ({header['code']}, this is "
                                 f"{code}); add --overwrite to discard it and start again")
            if header["inputs"] != inputs:
                differs = _inputs_difference(header["inputs"], inputs)
                raise InputError(f"{what}: the journal in '{path.parent}' belongs to a run "
                                 f"with other inputs ({differs}); give the same inputs, or "
                                 "add --overwrite to discard it")
            records = dict(pickle.loads(p) for p in payloads[1:])
        except BaseException:
            handle.close()
            raise
        handle.seek(good_end)
        handle.truncate()  # a frame cut short by a kill, and whatever followed it
        return cls(path, code, inputs, records, handle)

    def key(self, fn: Callable[..., Any], item: Any) -> str:
        """The key of the evaluation ``fn(item)``: SHA-256 of the code version and the
        canonical encoding of ``fn`` and ``item`` (64 hex digits)."""
        digest = hashlib.sha256(self.code.encode())
        digest.update(canonical((fn, item)))
        return digest.hexdigest()

    def __contains__(self, key: str) -> bool:
        return key in self._records

    def __getitem__(self, key: str) -> Any:
        return self._records[key]

    def __len__(self) -> int:
        return len(self._records)

    def record(self, key: str, value: Any) -> None:
        """Add one finished evaluation, written through to the file at once (thread-safe)."""
        with self._lock:
            if key in self._records:
                return
            self._handle.write(_frame(pickle.dumps((key, value),
                                                   protocol=pickle.HIGHEST_PROTOCOL)))
            self._handle.flush()
            self._records[key] = value

    def imap(self, fn: Callable[[Any], Any], items: Iterable[Any],
             compute: Callable[[Callable[[Any], Any], list[Any]], Iterator[Any]]) -> Iterator[Any]:
        """``fn(item)`` for each item in order: from the journal when recorded, else from
        ``compute(fn, missing_items)`` (which yields in the order of its items), each recorded
        as it arrives."""
        items = list(items)
        keys = [self.key(fn, item) for item in items]
        missing = [i for i, k in enumerate(keys) if k not in self._records]
        computed = compute(fn, [items[i] for i in missing]) if missing else iter(())
        todo = set(missing)
        for i, key in enumerate(keys):
            if i in todo:
                value = next(computed)
                self.record(key, value)
                yield value
            else:
                yield self._records[key]

    def memoised(self, fn: Callable[..., Any]) -> Callable[..., Any]:
        """``fn`` memoised in this process: a call with arguments already recorded returns
        the recorded value; any other call runs ``fn`` and records its value."""
        return _Memoised(fn, self)

    def close(self) -> None:
        """Close the file (the records stay on disk)."""
        if not self._handle.closed:
            self._handle.close()


@dataclasses.dataclass(frozen=True)
class _Memoised:
    fn: Callable[..., Any]
    journal: Journal

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        key = self.journal.key(self.fn, (args, kwargs))
        if key in self.journal:
            return self.journal[key]
        value = self.fn(*args, **kwargs)
        self.journal.record(key, value)
        return value


def count_records(path: str | os.PathLike[str]) -> int:
    """How many finished evaluations the journal file at ``path`` holds (0 when there is no
    readable journal)."""
    try:
        with open(path, "rb") as handle:
            payloads, _ = _read_frames(handle)
    except OSError:
        return 0
    return max(len(payloads) - 1, 0)


def _frame(payload: bytes) -> bytes:
    return _FRAME.pack(_MAGIC, len(payload), hashlib.sha256(payload).digest()) + payload


def _read_frames(handle: Any) -> tuple[list[bytes], int]:
    """The payloads of the complete, intact frames from the start of ``handle``, and the offset
    where they end."""
    payloads = []
    end = 0
    while True:
        head = handle.read(_FRAME.size)
        if len(head) < _FRAME.size:
            break
        magic, size, digest = _FRAME.unpack(head)
        payload = handle.read(size)
        if magic != _MAGIC or len(payload) < size or hashlib.sha256(payload).digest() != digest:
            break
        payloads.append(payload)
        end += _FRAME.size + size
    return payloads, end
