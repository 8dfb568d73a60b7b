"""The parallel layer shared by every study: run many independent tasks, resumably.

One function, :func:`run_tasks`, maps a picklable top-level function over a
sequence of tasks and returns the results in task order. The same call runs

* serially in this process (``n_workers=1``),
* on a local process pool (``n_workers=None``: all cores, the default), or
* on a Dask cluster (``client=distributed.Client(...)``),

and because every task is computed by the same compiled code from the same
inputs, the results are bit-identical between the three.

Tasks are sent to workers in *chunks* (``chunk_size`` tasks per message) so
that the per-task overhead of pickling and scheduling stays small compared
with a ~1 ms simulation. A chunk takes every ``n_chunks``-th pending task
(strided, not contiguous), so that a run of expensive neighbours (the low
frequencies of a map) is shared among the chunks and the workers finish
together.

Checkpoints
-----------
When ``checkpoint`` is a path, every finished chunk is appended to that file
at once (length-prefixed, CRC-checked JSON records, flushed and fsynced), so a
run stopped by Ctrl-C, ``kill`` or a crash loses nothing that had finished;
rerunning the same call reads the file back and computes only the missing
tasks. A record cut short by a kill is detected by its length/CRC and
discarded. The first record stores the study's ``key`` (by default
:func:`task_key`): a checkpoint written for another study is refused with
:class:`CheckpointMismatchError` rather than mixed in.

The records are JSON, decoded by :func:`decode_value`, which builds only
numbers, strings, lists, tuples, dicts, numeric NumPy arrays and the frozen
result dataclasses registered with :func:`checkpoint_type`: reading a
checkpoint cannot execute code (the first format, pickle, is refused unread).
The file is created only when the first chunk has finished, with its header
and that chunk in one atomic step, so a run rejected by validation or killed
before any result leaves no file behind, and a leftover file with no results
never blocks a corrected command.

Workers
-------
Pool workers die with their parent, even when it is killed with SIGKILL: on
Linux the kernel sends them SIGKILL (``prctl(PR_SET_PDEATHSIG)``), and on
every platform a watch thread ends a worker whose parent has gone.

A progress bar (tqdm, with rate and ETA) is shown when ``progress`` is true,
or by default when standard error is a terminal.

Examples
--------
>>> from vibrocapsule.executor import run_tasks
>>> run_tasks(abs, [-1, 2, -3], n_workers=1)
[1, 2, 3]

The studies reuse this module: a sweep is a list of grid points (tasks), a
basin of attraction a list of initial states, a bifurcation diagram a list of
parameter values, and ``func`` a top-level function simulating one of them.
"""

from __future__ import annotations

import base64
import contextlib
import dataclasses
import hashlib
import json
import math
import multiprocessing
import os
import pickle
import signal
import struct
import sys
import threading
import zlib
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ParameterError, VibrocapsuleError

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX
    fcntl = None

__all__ = [
    "CheckpointError",
    "CheckpointMismatchError",
    "available_cores",
    "checkpoint_type",
    "decode_value",
    "encode_value",
    "read_checkpoint",
    "run_tasks",
    "study_key",
    "task_key",
]

#: Magic bytes at the start of a checkpoint file (format 2: JSON records).
MAGIC = b"VCKPT002"
#: Magic bytes of the first format (pickle records): refused, never read.
PICKLE_MAGIC = b"VCKPT001"
_RECORD_HEADER = struct.Struct("<QI")  # payload length, CRC32 of the payload
#: NumPy dtype kinds a checkpoint may hold (booleans, integers, floats, complex).
ARRAY_KINDS = "biufc"
#: Target number of chunks per worker when ``chunk_size`` is not given: enough
#: for load balancing (also when other processes share the cores) and a smooth
#: progress bar; a chunk costs ~1 ms of scheduling, small against its points.
CHUNKS_PER_WORKER = 64
#: Upper bound on the default chunk size (tasks per message).
MAX_DEFAULT_CHUNK = 256
#: Seconds between two checks of a pool worker's watch thread for its parent.
PARENT_WATCH_INTERVAL = 0.5


class CheckpointError(VibrocapsuleError):
    """A checkpoint file is unreadable (not a checkpoint, or a corrupt header)."""


class CheckpointMismatchError(CheckpointError):
    """A checkpoint file belongs to a different study (its key differs)."""


def available_cores() -> int:
    """The number of cores this process may run on (``sched_getaffinity``)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not on Linux
        return max(1, os.cpu_count() or 1)


def study_key(definition: Any) -> str:
    """The identity of a study: SHA-256 of its definition as canonical JSON.

    Every study (sweep, basins, bifurcation, multistability) describes itself
    by a JSON-able definition of everything that changes its results, and this
    one function turns it into the key stored in its checkpoint and its file.

    Examples
    --------
    >>> study_key({"a": 1, "b": [2.0]}) == study_key({"b": [2.0], "a": 1})
    True
    """
    text = json.dumps(definition, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def task_key(func: Callable, tasks: Sequence) -> str:
    """Default study key: SHA-256 of the function's qualified name and the tasks.

    The tasks are serialised with ``pickle.dumps`` only to be hashed; nothing
    is ever unpickled from a file.
    """
    h = hashlib.sha256()
    h.update(f"{getattr(func, '__module__', '')}.{getattr(func, '__qualname__', repr(func))}"
             .encode())
    h.update(pickle.dumps(list(tasks), protocol=4))
    return h.hexdigest()


# --------------------------------------------------------------------------- record codec
#: Result dataclasses a checkpoint may rebuild, by ``module.qualname``.
_CHECKPOINT_TYPES: dict[str, type] = {}


def checkpoint_type(cls: type) -> type:
    """Class decorator: allow instances of the dataclass ``cls`` in checkpoints.

    Only registered classes are rebuilt when a checkpoint is read (from their
    fields, by calling the class), so a file naming any other class is refused.

    Examples
    --------
    >>> from dataclasses import dataclass
    >>> @checkpoint_type
    ... @dataclass(frozen=True)
    ... class Point:
    ...     x: float
    >>> decode_value(encode_value(Point(1.5)))
    Point(x=1.5)
    """
    if not dataclasses.is_dataclass(cls):
        raise TypeError(f"checkpoint_type needs a dataclass; got {cls!r}")
    _CHECKPOINT_TYPES[f"{cls.__module__}.{cls.__qualname__}"] = cls
    return cls


def encode_value(obj: Any) -> Any:
    """A JSON-able tagged form of ``obj`` (see :func:`decode_value`).

    Plain JSON scalars (None, bool, int, float, str) and lists stay as they
    are; every other value becomes a one-key object: ``{"t": [...]}`` a tuple,
    ``{"d": [[key, value], ...]}`` a dict, ``{"nd": [dtype, shape, base64]}`` a
    numeric array, ``{"dc": [name, {field: value}]}`` a registered dataclass.

    Raises
    ------
    CheckpointError
        For a value of any other type.
    """
    if obj is None or isinstance(obj, (bool, str)):
        return obj
    if isinstance(obj, int):
        return int(obj)
    if isinstance(obj, float):
        return float(obj)
    if isinstance(obj, np.generic):
        if obj.dtype.kind == "b":
            return bool(obj)
        if obj.dtype.kind in "iu":
            return int(obj)
        if obj.dtype.kind == "f":
            return float(obj)
        return encode_value(np.asarray(obj))
    if isinstance(obj, list):
        return [encode_value(v) for v in obj]
    if isinstance(obj, tuple):
        return {"t": [encode_value(v) for v in obj]}
    if isinstance(obj, dict):
        return {"d": [[encode_value(k), encode_value(v)] for k, v in obj.items()]}
    if isinstance(obj, np.ndarray):
        if obj.dtype.kind not in ARRAY_KINDS:
            raise CheckpointError(f"an array of dtype {obj.dtype} cannot be checkpointed")
        arr = np.ascontiguousarray(obj)
        return {"nd": [arr.dtype.str, list(arr.shape),
                       base64.b64encode(arr.tobytes()).decode("ascii")]}
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        name = f"{type(obj).__module__}.{type(obj).__qualname__}"
        if _CHECKPOINT_TYPES.get(name) is not type(obj):
            raise CheckpointError(
                f"a result of type {name} cannot be checkpointed; register it with "
                "vibrocapsule.executor.checkpoint_type"
            )
        fields = {f.name: encode_value(getattr(obj, f.name))
                  for f in dataclasses.fields(obj) if f.init}
        return {"dc": [name, fields]}
    raise CheckpointError(f"a result of type {type(obj).__name__} cannot be checkpointed")


def decode_value(obj: Any) -> Any:
    """Rebuild a value from :func:`encode_value`'s form; anything else is refused.

    Raises
    ------
    CheckpointError
        On an unknown tag, a non-numeric array dtype, an array whose size does
        not match its shape, or an unregistered dataclass name.
    """
    if obj is None or isinstance(obj, (bool, int, float, str)):
        return obj
    if isinstance(obj, list):
        return [decode_value(v) for v in obj]
    if not isinstance(obj, dict) or len(obj) != 1:
        raise CheckpointError("malformed checkpoint value")
    (tag, body), = obj.items()
    if tag == "t" and isinstance(body, list):
        return tuple(decode_value(v) for v in body)
    if tag == "d" and isinstance(body, list):
        out = {}
        for pair in body:
            if not isinstance(pair, list) or len(pair) != 2:
                raise CheckpointError("malformed checkpoint dict")
            out[decode_value(pair[0])] = decode_value(pair[1])
        return out
    if tag == "nd" and isinstance(body, list) and len(body) == 3:
        return _decode_array(*body)
    if tag == "dc" and isinstance(body, list) and len(body) == 2 and isinstance(body[1], dict):
        cls = _CHECKPOINT_TYPES.get(body[0]) if isinstance(body[0], str) else None
        if cls is None:
            raise CheckpointError(f"checkpoint names an unknown result type {body[0]!r}")
        return cls(**{str(k): decode_value(v) for k, v in body[1].items()})
    raise CheckpointError(f"malformed checkpoint value (tag {tag!r})")


def _decode_array(dtype, shape, data) -> np.ndarray:
    try:
        dt = np.dtype(str(dtype))
    except TypeError:
        raise CheckpointError(f"checkpoint array has an unknown dtype {dtype!r}") from None
    if dt.kind not in ARRAY_KINDS or dt.hasobject or dt.fields is not None:
        raise CheckpointError(f"checkpoint array dtype {dtype!r} is not numeric")
    if not (isinstance(shape, list) and all(isinstance(n, int) and n >= 0 for n in shape)):
        raise CheckpointError(f"checkpoint array has a bad shape {shape!r}")
    raw = base64.b64decode(str(data), validate=True)
    if len(raw) != dt.itemsize * math.prod(shape):
        raise CheckpointError("checkpoint array size does not match its shape")
    return np.frombuffer(raw, dtype=dt).reshape(shape).copy()


# --------------------------------------------------------------------------- checkpoint file
def _pack(record: dict) -> bytes:
    payload = json.dumps(record, allow_nan=True, separators=(",", ":")).encode()
    return _RECORD_HEADER.pack(len(payload), zlib.crc32(payload)) + payload


def _header(key: str, n_tasks: int) -> dict:
    return {"format": 2, "key": key, "n_tasks": int(n_tasks)}


def _check_magic(path: Path, head: bytes) -> None:
    if head == PICKLE_MAGIC:
        raise CheckpointError(
            f"{path}: a checkpoint of an older vibrocapsule (pickle format), not read "
            "because loading it could run code; remove it to start afresh"
        )
    if head != MAGIC:
        raise CheckpointError(f"{path}: not a vibrocapsule checkpoint file")


def _read_records(fh, path: Path) -> tuple[dict | None, dict[int, Any], int]:
    """Header, results by task index, and the byte offset after the last good record."""
    _check_magic(path, fh.read(len(MAGIC)))
    size = os.fstat(fh.fileno()).st_size
    header: dict | None = None
    results: dict[int, Any] = {}
    good = fh.tell()
    while True:
        head = fh.read(_RECORD_HEADER.size)
        if len(head) < _RECORD_HEADER.size:
            break
        length, crc = _RECORD_HEADER.unpack(head)
        if length > size - fh.tell():
            break  # cut short by a kill (or a length no file of this size can hold)
        payload = fh.read(length)
        if len(payload) < length or zlib.crc32(payload) != crc:
            break  # a record cut short by a kill: ignore it and what follows
        try:
            record = json.loads(payload.decode("utf-8"))
        except (UnicodeDecodeError, ValueError, RecursionError):
            raise CheckpointError(f"{path}: damaged checkpoint record (not JSON)") from None
        if header is None:
            if not (isinstance(record, dict) and record.get("format") == 2
                    and isinstance(record.get("key"), str)
                    and isinstance(record.get("n_tasks"), int)):
                raise CheckpointError(f"{path}: checkpoint header is missing or damaged")
            header = record
        else:
            results.update(_decode_chunk(record, header["n_tasks"], path))
        good = fh.tell()
    return header, results, good


def _decode_chunk(record, n_tasks: int, path: Path) -> dict[int, Any]:
    if not (isinstance(record, dict) and set(record) == {"indices", "values"}
            and isinstance(record["indices"], list) and isinstance(record["values"], list)
            and len(record["indices"]) == len(record["values"])
            and all(isinstance(i, int) and 0 <= i < n_tasks for i in record["indices"])):
        raise CheckpointError(f"{path}: damaged checkpoint record")
    try:
        values = [decode_value(v) for v in record["values"]]
    except CheckpointError as exc:
        raise CheckpointError(f"{path}: {exc}") from None
    except (TypeError, ValueError, RecursionError) as exc:
        # e.g. a registered dataclass refusing the fields it was given
        raise CheckpointError(f"{path}: damaged checkpoint record ({exc})") from None
    return dict(zip(record["indices"], values, strict=True))


def read_checkpoint(path: str | os.PathLike) -> tuple[dict, dict[int, Any]]:
    """Read a checkpoint: its header and the finished results by task index.

    Parameters
    ----------
    path : path-like
        A file written by :func:`run_tasks` (``checkpoint=path``).

    Returns
    -------
    header : dict
        ``{"format": 2, "key": str, "n_tasks": int}``.
    results : dict
        ``{task index: result}`` for every task whose chunk was fully written.

    Raises
    ------
    CheckpointError
        If the file is not a checkpoint, is of the refused pickle format, or its
        header or a record is damaged. Nothing in the file is executed.
    """
    path = Path(path)
    with open(path, "rb") as fh:
        header, results, _ = _read_records(fh, path)
    if header is None:
        raise CheckpointError(f"{path}: checkpoint header is missing or damaged")
    return header, results


class _Checkpoint:
    """Append-only results log for one :func:`run_tasks` call, locked while open.

    An existing file is opened and locked with ``flock`` before it is read, so
    two runs of one study cannot write the same log. A file holding no results
    (none finished, or a kill during creation) is started afresh whatever its
    key; a file that is not a checkpoint is never overwritten. A missing file
    is created only by the first :meth:`append`, header and chunk together.
    """

    def __init__(self, path: Path, key: str, n_tasks: int):
        self.path = path
        self.key = key
        self.n_tasks = n_tasks
        self.done: dict[int, Any] = {}
        self.fh = None
        self.fresh = True  # the file holds no results of ours yet
        if path.exists():
            self._open_existing()

    def _open_existing(self) -> None:
        path = self.path
        try:
            self.fh = open(path, "r+b")  # noqa: SIM115 - kept open (and locked) until close
        except IsADirectoryError:
            raise CheckpointError(f"{path}: is a directory, not a checkpoint file") from None
        except OSError as exc:
            raise CheckpointError(f"{path}: cannot open the checkpoint ({exc.strerror})") from None
        try:
            self._lock()
            size = os.fstat(self.fh.fileno()).st_size
            head = self.fh.read(len(MAGIC))
            self.fh.seek(0)
            if size <= len(MAGIC) and MAGIC.startswith(head):
                return  # empty, or killed while writing the magic bytes: start afresh
            header, results, good = _read_records(self.fh, path)
            if header is None or not results:
                return  # no results: start afresh, whatever study it named
            if header["key"] != self.key or header["n_tasks"] != self.n_tasks:
                raise CheckpointMismatchError(
                    f"{path} holds a checkpoint of a different study (other arguments); "
                    "rerun with the original arguments to resume, or remove it or choose "
                    "another output to start afresh"
                )
            self.done = results
            self.fresh = False
            self.fh.truncate(good)  # drop a record cut short by a kill
            self.fh.seek(good)
        except BaseException:
            self.fh.close()
            raise

    def _lock(self) -> None:
        if fcntl is None:  # pragma: no cover - not POSIX
            return
        try:
            fcntl.flock(self.fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            raise CheckpointError(
                f"{self.path} is in use by another running study; wait for it to finish"
            ) from None

    def append(self, indices: list[int], values: list[Any]) -> None:
        """Write one finished chunk (and, the first time, the header) durably."""
        record = _pack({"indices": [int(i) for i in indices],
                        "values": [encode_value(v) for v in values]})
        try:
            if self.fresh:
                data = MAGIC + _pack(_header(self.key, self.n_tasks)) + record
                if self.fh is None:
                    self._create(data)
                else:
                    self.fh.seek(0)
                    self.fh.truncate(0)
                    self.fh.write(data)
                self.fresh = False
            else:
                self.fh.write(record)
            self.fh.flush()
            os.fsync(self.fh.fileno())
        except OSError as exc:  # disk full, permissions: finished chunks stay readable
            raise CheckpointError(
                f"{self.path}: cannot write the checkpoint ({exc.strerror})"
            ) from None

    def _create(self, data: bytes) -> None:
        # written under a temporary name, then linked into place: the checkpoint
        # appears complete (header and first chunk) or not at all
        path = self.path
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
        fh = open(tmp, "w+b")  # noqa: SIM115 - becomes the open log
        try:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
            try:
                os.link(tmp, path)
            except FileExistsError:
                raise CheckpointError(
                    f"{path} was created by another running study; wait for it to finish"
                ) from None
            except OSError:  # a file system without hard links: rename (not race-free)
                if path.exists():
                    raise CheckpointError(
                        f"{path} was created by another running study; wait for it to finish"
                    ) from None
                os.replace(tmp, path)
        except BaseException:
            fh.close()
            raise
        finally:
            with contextlib.suppress(FileNotFoundError):
                tmp.unlink()
        self.fh = fh
        self._lock()

    def close(self) -> None:
        """Release the log; a leftover file that never got a result is removed."""
        if self.fh is None:
            return
        if self.fresh:
            with contextlib.suppress(FileNotFoundError):
                self.path.unlink()
        self.fh.close()
        self.fh = None


# --------------------------------------------------------------------------- execution
def _run_chunk(func: Callable, indices: list[int], tasks: list[Any]) -> tuple[list[int], list]:
    """Worker side: apply ``func`` to each task of one chunk."""
    return indices, [func(t) for t in tasks]


def _pool_context():
    # fork starts workers in milliseconds and inherits the compiled kernels;
    # elsewhere (macOS, Windows) spawn is the safe default.
    methods = multiprocessing.get_all_start_methods()
    return multiprocessing.get_context("fork" if "fork" in methods else "spawn")


def _make_progress(progress, total: int, initial: int, desc: str | None):
    show = sys.stderr.isatty() if progress is None else bool(progress)
    if not show:
        return None
    from tqdm import tqdm

    try:  # a terminal that reports no width (some ptys) gets a fixed 80 columns
        width = os.get_terminal_size(sys.stderr.fileno()).columns
    except (OSError, ValueError):
        width = 0
    return tqdm(total=total, initial=initial, desc=desc, unit="task", file=sys.stderr,
                dynamic_ncols=width > 0, ncols=None if width > 0 else 80, smoothing=0.1)


def run_tasks(
    func: Callable[[Any], Any],
    tasks: Sequence[Any],
    *,
    n_workers: int | None = None,
    client=None,
    checkpoint: str | os.PathLike | None = None,
    progress: bool | None = None,
    chunk_size: int | None = None,
    key: str | None = None,
    desc: str | None = None,
) -> list:
    """Apply ``func`` to every task, in parallel and resumably; results in task order.

    Parameters
    ----------
    func : callable
        A picklable *top-level* function of one task (a module-level ``def``, or
        a ``functools.partial`` of one) returning a picklable result. It must be
        deterministic for the resumed and parallel results to equal the serial.
    tasks : sequence
        The inputs, each picklable.
    n_workers : int, optional
        Local worker processes; default all available cores. ``1`` runs in this
        process, with no pool. Ignored when ``client`` is given.
    client : distributed.Client, optional
        Run the chunks on this Dask cluster instead of a local pool.
    checkpoint : path-like, optional
        Append-only results file. Finished chunks are written as they complete;
        if the file exists (same ``key``), its results are reused and only the
        missing tasks run. The caller removes it when done.
    progress : bool, optional
        Show a tqdm progress bar; default only when stderr is a terminal.
    chunk_size : int, optional
        Tasks per message to a worker; default ``ceil(pending / (64 workers))``,
        at most 256.
    key : str, optional
        Identity of the study stored in the checkpoint; default
        :func:`task_key` ``(func, tasks)``. Give your own (e.g. a hash of the
        study definition) when tasks are large.
    desc : str, optional
        Label of the progress bar.

    Returns
    -------
    list
        ``[func(task) for task in tasks]``.

    Raises
    ------
    CheckpointMismatchError
        If ``checkpoint`` holds results of a different study.
    CheckpointError
        If ``checkpoint`` is not a checkpoint, or a result cannot be stored in one.
    Exception
        The first exception raised by ``func`` (finished chunks stay checkpointed).
    """
    tasks = list(tasks)
    n = len(tasks)
    # every argument is checked before a checkpoint file is touched
    if client is not None:
        workers = max(1, len(client.scheduler_info().get("workers", {})) or 1)
    else:
        workers = available_cores() if n_workers is None else _positive("n_workers", n_workers)
    if chunk_size is not None:
        chunk_size = _positive("chunk_size", chunk_size)
    results: list[Any] = [None] * n
    have = [False] * n
    ckpt = None
    if checkpoint is not None:
        ckpt = _Checkpoint(Path(checkpoint), key or task_key(func, tasks), n)
        for i, value in ckpt.done.items():
            results[i], have[i] = value, True
    try:
        pending = [i for i in range(n) if not have[i]]
        if not pending:
            return results
        if chunk_size is None:
            size = max(1, min(MAX_DEFAULT_CHUNK,
                              math.ceil(len(pending) / (workers * CHUNKS_PER_WORKER))))
        else:
            size = chunk_size
        n_chunks = math.ceil(len(pending) / size)
        # strided chunks: neighbouring tasks (often of similar cost, e.g. the low
        # frequencies of a grid) go to different chunks, so chunks cost alike
        chunks = [pending[j::n_chunks] for j in range(n_chunks)]
        bar = _make_progress(progress, n, n - len(pending), desc)

        def finish(indices, values):
            for i, v in zip(indices, values, strict=True):
                results[i], have[i] = v, True
            if ckpt is not None:
                ckpt.append(indices, values)
            if bar is not None:
                bar.update(len(indices))

        try:
            if client is not None:
                _run_dask(client, func, tasks, chunks, finish)
            elif workers == 1 or len(chunks) == 1:
                for idx in chunks:
                    finish(*_run_chunk(func, idx, [tasks[i] for i in idx]))
            else:
                _run_pool(min(workers, len(chunks)), func, tasks, chunks, finish)
        finally:
            if bar is not None:
                bar.close()
        return results
    finally:
        if ckpt is not None:
            ckpt.close()


def _positive(name: str, value) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ParameterError(f"`{name}` must be an integer >= 1; got {value!r}")
    return int(value)


def _parent_gone(parent_pid: int) -> bool:
    return os.getppid() != parent_pid


def _watch_parent(parent_pid: int) -> None:
    while True:
        if _parent_gone(parent_pid):
            os._exit(1)
        threading.Event().wait(PARENT_WATCH_INTERVAL)


def _worker_init(parent_pid: int) -> None:
    """Pool-worker initializer: die with the parent, even on SIGKILL.

    On Linux, ``prctl(PR_SET_PDEATHSIG, SIGKILL)`` has the kernel kill this
    worker when the thread that started it exits; a daemon thread checking the
    parent process id covers the other platforms (and the instant between the
    fork and the ``prctl`` call). SIGTERM gets its default action back (a
    handler inherited from the parent must not keep the worker alive).
    """
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if sys.platform.startswith("linux"):
        import ctypes

        with contextlib.suppress(OSError, AttributeError):
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, int(signal.SIGKILL), 0, 0, 0)  # PR_SET_PDEATHSIG = 1
    if _parent_gone(parent_pid):
        os._exit(1)
    threading.Thread(target=_watch_parent, args=(parent_pid,), daemon=True,
                     name="vibrocapsule-parent-watch").start()


def _run_pool(workers, func, tasks, chunks, finish) -> None:
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=_pool_context(),
                               initializer=_worker_init, initargs=(os.getpid(),))
    try:
        # keep a bounded number of chunks in flight so that results stream back
        # (and get checkpointed) while the rest is still queued here
        queue = iter(chunks)
        in_flight = set()
        for idx in queue:
            in_flight.add(pool.submit(_run_chunk, func, idx, [tasks[i] for i in idx]))
            if len(in_flight) >= 2 * workers:
                break
        while in_flight:
            done, in_flight = wait(in_flight, return_when=FIRST_COMPLETED)
            for fut in done:
                finish(*fut.result())
                nxt = next(queue, None)
                if nxt is not None:
                    in_flight.add(pool.submit(_run_chunk, func, nxt, [tasks[i] for i in nxt]))
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def dask_windowed(client, items, submit, on_result, max_in_flight=None) -> None:
    """Run ``submit(item)`` for every item on Dask, a bounded number in flight.

    At most ``max_in_flight`` futures (default twice the cluster's threads) are
    pending at once, so the coordinator never serializes or holds the whole study:
    the next item is submitted only when a result has been handed to
    ``on_result(item, result)`` and its future released. Pending futures are
    cancelled if ``on_result`` (or a task) raises.
    """
    from distributed import as_completed

    if max_in_flight is None:
        max_in_flight = 2 * max(1, sum(client.nthreads().values()))
    queue = iter(items)
    in_flight = {}
    for item in queue:
        in_flight[submit(item)] = item
        if len(in_flight) >= max_in_flight:
            break
    running = as_completed(list(in_flight))
    try:
        for fut in running:
            on_result(in_flight.pop(fut), fut.result())
            fut.release()
            nxt = next(queue, None)
            if nxt is not None:
                new = submit(nxt)
                in_flight[new] = nxt
                running.add(new)
    finally:
        client.cancel([f for f in in_flight if not f.done()])


def _run_dask(client, func, tasks, chunks, finish) -> None:
    """Run the chunks as Dask tasks through :func:`dask_windowed` (as the pool, a
    bounded window: a chunk's tasks are serialized only when a slot frees)."""
    dask_windowed(
        client, chunks,
        lambda idx: client.submit(_run_chunk, func, idx, [tasks[i] for i in idx], pure=False),
        lambda _idx, result: finish(*result))
