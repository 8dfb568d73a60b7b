"""The parallel layer of the studies: run many independent tasks, resumably.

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
together. When ``checkpoint`` is a path, every finished chunk is
appended to that file at once (length-prefixed, CRC-checked pickle records,
flushed and fsynced), so a run stopped by Ctrl-C, ``kill`` or a crash loses
nothing that had finished; rerunning the same call reads the file back and
computes only the missing tasks. A record cut short by a kill is detected by
its length/CRC and discarded. The file's header stores a ``key`` (by default a
hash of the function's name and the tasks): a checkpoint written for another
study is refused with :class:`CheckpointMismatchError` rather than mixed in.

A progress bar (tqdm, with rate and ETA) is shown when ``progress`` is true,
or by default when standard error is a terminal.

Examples
--------
>>> from vibrocapsule.studies.executor import run_tasks
>>> run_tasks(abs, [-1, 2, -3], n_workers=1)
[1, 2, 3]

The nonlinear-dynamics studies reuse this module: a basin of attraction is a
list of initial states (tasks), a bifurcation diagram a list of parameter
values, and ``func`` a top-level function simulating one of them.
"""

from __future__ import annotations

import hashlib
import math
import multiprocessing
import os
import pickle
import struct
import sys
import zlib
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from pathlib import Path
from typing import Any

from ..errors import VibrocapsuleError

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX
    fcntl = None

__all__ = [
    "CheckpointError",
    "CheckpointMismatchError",
    "available_cores",
    "read_checkpoint",
    "run_tasks",
    "task_key",
]

#: Magic bytes at the start of a checkpoint file (format version 1).
_MAGIC = b"VCKPT001"
_RECORD_HEADER = struct.Struct("<QI")  # payload length, CRC32 of the payload
#: Target number of chunks per worker when ``chunk_size`` is not given: enough
#: for load balancing (also when other processes share the cores) and a smooth
#: progress bar; a chunk costs ~1 ms of scheduling, small against its points.
CHUNKS_PER_WORKER = 64
#: Upper bound on the default chunk size (tasks per message).
MAX_DEFAULT_CHUNK = 256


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


def task_key(func: Callable, tasks: Sequence) -> str:
    """Default study key: SHA-256 of the function's qualified name and the pickled tasks."""
    h = hashlib.sha256()
    h.update(f"{getattr(func, '__module__', '')}.{getattr(func, '__qualname__', repr(func))}"
             .encode())
    h.update(pickle.dumps(list(tasks), protocol=4))
    return h.hexdigest()


# --------------------------------------------------------------------------- checkpoint file
def _pack(obj: Any) -> bytes:
    payload = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    return _RECORD_HEADER.pack(len(payload), zlib.crc32(payload)) + payload


def _read_records(path: Path) -> tuple[list[Any], int]:
    """All complete records of ``path`` and the byte offset after the last good one."""
    records: list[Any] = []
    with open(path, "rb") as fh:
        if fh.read(len(_MAGIC)) != _MAGIC:
            raise CheckpointError(f"{path}: not a vibrocapsule checkpoint file")
        good = fh.tell()
        while True:
            head = fh.read(_RECORD_HEADER.size)
            if len(head) < _RECORD_HEADER.size:
                break
            length, crc = _RECORD_HEADER.unpack(head)
            payload = fh.read(length)
            if len(payload) < length or zlib.crc32(payload) != crc:
                break  # a record cut short by a kill: ignore it and what follows
            try:
                records.append(pickle.loads(payload))
            except Exception:  # noqa: BLE001 - a damaged record ends the readable part
                break
            good = fh.tell()
    return records, good


def read_checkpoint(path: str | os.PathLike) -> tuple[dict, dict[int, Any]]:
    """Read a checkpoint: its header and the finished results by task index.

    Parameters
    ----------
    path : path-like
        A file written by :func:`run_tasks` (``checkpoint=path``).

    Returns
    -------
    header : dict
        ``{"key": str, "n_tasks": int}``.
    results : dict
        ``{task index: result}`` for every task whose chunk was fully written.

    Raises
    ------
    CheckpointError
        If the file is not a checkpoint or its header is damaged.
    """
    path = Path(path)
    records, _ = _read_records(path)
    if not records or not isinstance(records[0], dict) or "key" not in records[0]:
        raise CheckpointError(f"{path}: checkpoint header is missing or damaged")
    results: dict[int, Any] = {}
    for indices, values in records[1:]:
        results.update(zip(indices, values, strict=True))
    return records[0], results


class _Checkpoint:
    """Append-only results log for one :func:`run_tasks` call, locked while open.

    The file is opened (or created) and locked with ``flock`` before it is
    read, so two runs of one study cannot write the same log. A file holding
    no complete header (a kill during creation) holds no results and is
    started afresh; a file that is not a checkpoint is never overwritten.
    """

    def __init__(self, path: Path, key: str, n_tasks: int):
        self.path = path
        self.done: dict[int, Any] = {}
        path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        self.fh = os.fdopen(fd, "r+b")
        try:
            self._lock()
            self._open(key, n_tasks)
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

    def _open(self, key: str, n_tasks: int) -> None:
        path, fh = self.path, self.fh
        size = os.fstat(fh.fileno()).st_size
        head = fh.read(len(_MAGIC))
        if size < len(_MAGIC) and _MAGIC.startswith(head):
            records, good = [], 0  # empty, or killed while writing the magic bytes
        else:
            records, good = _read_records(path)
        if not records or not isinstance(records[0], dict) or "key" not in records[0]:
            # a kill while the header was written: no results yet, start afresh
            fh.seek(0)
            fh.truncate(0)
            fh.write(_MAGIC + _pack({"key": key, "n_tasks": n_tasks}))
            fh.flush()
            os.fsync(fh.fileno())
            return
        header = records[0]
        if header["key"] != key or header.get("n_tasks") != n_tasks:
            raise CheckpointMismatchError(
                f"{path} holds a checkpoint of a different study (other arguments); "
                "rerun with the original arguments to resume, or remove it or choose "
                "another output to start afresh"
            )
        for indices, values in records[1:]:
            self.done.update(zip(indices, values, strict=True))
        fh.truncate(good)  # drop a record cut short by a kill
        fh.seek(good)

    def append(self, indices: list[int], values: list[Any]) -> None:
        self.fh.write(_pack((indices, values)))
        self.fh.flush()
        os.fsync(self.fh.fileno())

    def close(self) -> None:
        self.fh.close()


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
    Exception
        The first exception raised by ``func`` (finished chunks stay checkpointed).
    """
    tasks = list(tasks)
    n = len(tasks)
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
        if client is not None:
            workers = max(1, len(client.scheduler_info().get("workers", {})) or 1)
        else:
            workers = available_cores() if n_workers is None else int(n_workers)
            if workers < 1:
                raise VibrocapsuleError(f"`n_workers` must be >= 1; got {n_workers!r}")
        if chunk_size is None:
            size = max(1, min(MAX_DEFAULT_CHUNK,
                              math.ceil(len(pending) / (workers * CHUNKS_PER_WORKER))))
        else:
            size = int(chunk_size)
            if size < 1:
                raise VibrocapsuleError(f"`chunk_size` must be >= 1; got {chunk_size!r}")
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


def _run_pool(workers, func, tasks, chunks, finish) -> None:
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=_pool_context())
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


def _run_dask(client, func, tasks, chunks, finish) -> None:
    from distributed import as_completed

    futures = [client.submit(_run_chunk, func, idx, [tasks[i] for i in idx], pure=False)
               for idx in chunks]
    try:
        for fut in as_completed(futures):
            finish(*fut.result())
    finally:
        client.cancel([f for f in futures if not f.done()])
