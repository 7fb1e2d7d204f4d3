"""Run one function over many disorder samples, in parallel, with crash-safe resume.

Sample ``i`` of a run with root seed ``seed`` always gets
:func:`polycone.seeds.sample_seed` ``(seed, i)``, the child with spawn key ``(i,)``
(the same as ``numpy.random.SeedSequence(seed).spawn(n)[i]`` whatever ``n``); a task
builds its network from :func:`polycone.seeds.network_seed` of it (the package's one
seed rule, :mod:`polycone.seeds`). So a table depends only on ``fn``, ``params`` and
``seed``: not on the number of workers, the order in which samples finish, or how often
the run was interrupted.

Results can be streamed to a JSON-lines file, one line per finished sample, each
line written with one ``write`` and an ``fsync``. The file looks like::

    {"kind": "header", "params": {...}, "root_seed": 7, "n_samples": 100, "versions": {...}}
    {"kind": "sample", "sample": 3, "values": {"threshold": 0.41, "seconds": 1.2}}
    {"kind": "extend", "n_samples": 200}

Running again with the same file skips the samples already on disk, so a killed run
loses at most the samples that were in flight. ``extend`` lines record a later run
that asked for more samples (the header is never rewritten).

Worker processes are started with the ``forkserver`` method (``spawn`` where that is
unavailable), not with Linux's default ``fork``: forking a parent that already runs
threads (numba's threading layer, OpenMP/BLAS pools, the HiGHS task executor) can
deadlock the children, and Python 3.12+ warns about it (3.14 makes ``forkserver``
the default). The price is that ``fn`` must be importable by module name, i.e. a
top-level function of a module, which pickling requires anyway, and a script that
calls `run_ensemble` with ``workers > 1`` needs an ``if __name__ == "__main__":`` guard
(workers re-import the main script; code piped in with ``python -`` cannot be).

With ``scheduler="tcp://host:8786"`` (or ``DASK_SCHEDULER_ADDRESS`` in the environment)
the samples run on a ``dask.distributed`` cluster instead: one task per chunk, results
stored by this process through the same file, so the table is the same sample by
sample. The cluster's workers must be able to import ``ensembles`` and ``fn``'s module.
Dask is imported only then: ``import ensembles`` does not load it.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import pickle
import platform
import sys
import time
import traceback
import warnings
from collections.abc import Callable, Iterable, Mapping
from concurrent.futures import Future, ProcessPoolExecutor, as_completed, wait
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from polycone._version import code_version
from polycone._version import version as polycone_version
from polycone.seeds import sample_seed

from .._progress import tqdm

try:  # POSIX only: keeps two runs from appending to the same file at once
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None  # type: ignore[assignment]

__all__ = ["read_results", "run_ensemble"]

Scalar = str | int | float | bool | None

_RESERVED = ("sample", "seed", "seconds")  # table columns added by the runner


# --------------------------------------------------------------------------- values


def _to_scalar(value: Any) -> Scalar:
    """Plain Python scalar for ``value`` (numpy scalars unwrapped), or TypeError."""
    if isinstance(value, np.generic):
        value = value.item()
    if value is None or isinstance(value, bool):
        return value
    if isinstance(value, int):
        return int(value)
    if isinstance(value, float):
        return float(value)
    if isinstance(value, str):
        return str(value)
    raise TypeError(f"{type(value).__name__} is not a JSON scalar (str, int, float, bool, None)")


def _check_params(params: Mapping[str, Any]) -> dict[str, Scalar]:
    """Copy of ``params`` with plain scalar values; ValueError naming a bad key."""
    if not isinstance(params, Mapping):
        raise ValueError(f"params must be a dict, not {type(params).__name__}")
    out: dict[str, Scalar] = {}
    for key, value in params.items():
        if not isinstance(key, str):
            raise ValueError(f"params key {key!r} is not a string")
        if key in _RESERVED:
            raise ValueError(f"params key {key!r} is reserved for a column added by the runner")
        try:
            out[key] = _to_scalar(value)
        except TypeError as exc:
            raise ValueError(f"params[{key!r}] = {value!r}: {exc}") from None
    return out


def _json(obj: Any) -> str:
    """JSON text of ``obj``, keeping NaN and infinities (Python's json reads them back)."""
    return json.dumps(obj, allow_nan=True, separators=(", ", ": "))


def _versions() -> dict[str, str]:
    """Versions for headers and tables: ``code`` is the commit of a checkout (with
    ``-dirty``) or the package version (:func:`polycone._version.code_version`)."""
    return {"python": platform.python_version(), "numpy": np.__version__,
            "polycone": polycone_version, "code": code_version()}


# --------------------------------------------------------------------------- workers


def _call(
    fn: Callable[[dict, np.random.SeedSequence], Mapping[str, Any]],
    params: dict[str, Scalar],
    seed: np.random.SeedSequence,
) -> dict[str, Scalar]:
    """One sample: call ``fn``, time it, check its result."""
    start = time.perf_counter()
    result = fn(dict(params), seed)
    seconds = time.perf_counter() - start
    if not isinstance(result, Mapping):
        raise TypeError(f"fn returned {type(result).__name__}, expected a dict")
    values: dict[str, Scalar] = {}
    for key, value in result.items():
        if not isinstance(key, str):
            raise TypeError(f"fn returned a non-string key {key!r}")
        if key in params or key in ("sample", "seed"):
            raise ValueError(f"fn returned key {key!r}, which is already a params/runner column")
        try:
            values[key] = _to_scalar(value)
        except TypeError as exc:
            raise TypeError(f"fn returned {key!r} = {value!r}: {exc}") from None
    values.setdefault("seconds", seconds)
    values["seconds"] = values.pop("seconds")  # timing goes last
    return values


def _portable(exc: BaseException) -> BaseException:
    """``exc`` if it survives pickling, else a RuntimeError carrying its text."""
    try:
        pickle.loads(pickle.dumps(exc))
    except Exception:
        return RuntimeError(f"{type(exc).__name__}: {exc}")
    return exc


def _run_chunk(
    fn: Callable[[dict, np.random.SeedSequence], Mapping[str, Any]],
    params: dict[str, Scalar],
    tasks: list[tuple[int, np.random.SeedSequence]],
    remote: bool,
) -> list[tuple[int, dict[str, Scalar] | None, BaseException | None, str | None]]:
    """Run consecutive samples; stop at the first failure, returning what finished."""
    out = []
    for i, seed in tasks:
        try:
            values = _call(fn, params, seed)
        except Exception as exc:
            if remote:
                out.append((i, None, _portable(exc), traceback.format_exc()))
            else:
                out.append((i, None, exc, None))
            break
        out.append((i, values, None, None))
    return out


class _ChunkFailed(Exception):
    """Raised by a Dask task whose chunk failed, so that Dask's ``retries`` apply.

    ``args[0]`` holds the chunk's outcomes (finished samples, then the failure).
    """


def _run_chunk_dask(
    fn: Callable[[dict, np.random.SeedSequence], Mapping[str, Any]],
    params: dict[str, Scalar],
    tasks: list[tuple[int, np.random.SeedSequence]],
) -> list[tuple[int, dict[str, Scalar] | None, BaseException | None, str | None]]:
    """`_run_chunk` on a Dask worker: a failure raises, so that Dask retries the task."""
    outcomes = _run_chunk(fn, params, tasks, remote=True)
    if outcomes and outcomes[-1][2] is not None:
        raise _ChunkFailed(outcomes)
    return outcomes


class _RemoteTraceback(Exception):
    """Traceback text of an exception raised in a worker process."""

    def __str__(self) -> str:
        return "\n" + str(self.args[0])


# --------------------------------------------------------------------------- file


def _parse(data: bytes, path: Path) -> tuple[dict | None, dict[int, dict], int, int]:
    """Header, samples (first copy of each), latest ``n_samples`` and end of the good part.

    A trailing line that lacks its newline or does not parse is left out (its start
    is the returned end); a corrupt line followed by further lines is an error.
    """
    records: list[dict] = []
    pos = good_end = 0
    lineno = 0
    while pos < len(data):
        nl = data.find(b"\n", pos)
        if nl < 0:  # unterminated: a write cut short
            break
        lineno += 1
        line = data[pos:nl]
        if line.strip():
            try:
                rec = json.loads(line)
            except ValueError:
                rec = None
            if not isinstance(rec, dict) or "kind" not in rec:
                if data.find(b"\n", nl + 1) < 0:  # the last complete line: drop it
                    break
                raise ValueError(f"{path}: line {lineno} is corrupt: {line[:80]!r}")
            records.append(rec)
        pos = good_end = nl + 1

    if not records:
        return None, {}, 0, good_end
    header = records[0]
    if header.get("kind") != "header":
        raise ValueError(f"{path}: first line is not a run_ensemble header")
    for key in ("params", "root_seed", "n_samples"):
        if key not in header:
            raise ValueError(f"{path}: header lacks {key!r}")
    n_samples = int(header["n_samples"])
    samples: dict[int, dict] = {}
    for k, rec in enumerate(records[1:], start=2):
        kind = rec["kind"]
        if kind == "sample":
            i, values = rec.get("sample"), rec.get("values")
            if not isinstance(i, int) or not isinstance(values, dict):
                raise ValueError(f"{path}: malformed sample record #{k}")
            samples.setdefault(i, values)  # duplicates: keep the first
        elif kind == "extend":
            n_samples = max(n_samples, int(rec["n_samples"]))
        else:
            raise ValueError(f"{path}: record #{k} has unknown kind {kind!r}")
    return header, samples, n_samples, good_end


class _Store:
    """Append-only results file, locked for the lifetime of one run."""

    def __init__(self, path: Path) -> None:
        self.path = path
        path.parent.mkdir(parents=True, exist_ok=True)
        created = not path.exists()
        self.fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_APPEND, 0o644)
        try:
            if fcntl is not None:
                try:
                    fcntl.flock(self.fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                except BlockingIOError:
                    raise RuntimeError(f"{path} is in use by another running ensemble") from None
            if created:
                _fsync_dir(path.parent)
        except BaseException:
            os.close(self.fd)
            raise

    def read(self) -> bytes:
        chunks, offset = [], 0
        while chunk := os.pread(self.fd, 1 << 20, offset):
            chunks.append(chunk)
            offset += len(chunk)
        return b"".join(chunks)

    def truncate(self, size: int) -> None:
        os.ftruncate(self.fd, size)
        os.fsync(self.fd)

    def append(self, record: dict) -> None:
        data = (_json(record) + "\n").encode()
        while data:  # os.write on a regular file writes everything in one call in practice
            data = data[os.write(self.fd, data) :]
        os.fsync(self.fd)

    def close(self) -> None:
        os.close(self.fd)  # also releases the lock


def _fsync_dir(directory: Path) -> None:
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:  # pragma: no cover - platforms without directory fds
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover
        pass
    finally:
        os.close(fd)


def _check_header(header: dict, params: dict, seed: int, path: Path) -> None:
    """ValueError naming the first key where the file and this run disagree."""
    old = header["params"]
    for key in sorted(set(old) | set(params)):
        a, b = params.get(key, "<absent>"), old.get(key, "<absent>")
        if key not in params or key not in old or _json(a) != _json(b):
            raise ValueError(
                f"{path}: params[{key!r}] is {a!r} in this run but {b!r} in the file; "
                "refusing to mix results (use another path)"
            )
    if _json(header["root_seed"]) != _json(seed):
        raise ValueError(
            f"{path}: root_seed is {seed!r} in this run but {header['root_seed']!r} in the "
            "file; refusing to mix results (use another path)"
        )
    recorded = header.get("versions", {})
    for name, now in _versions().items():
        then = recorded.get(name)
        if then is not None and then != now:
            warnings.warn(
                f"{path}: resuming a run recorded with {name} {then}, now {now}",
                RuntimeWarning,
                stacklevel=3,
            )


# --------------------------------------------------------------------------- table


def _table(params: dict, seed: int, samples: Mapping[int, dict], indices: Iterable[int]):
    """Tidy table: params, sample, seed (the root seed), fn's values, seconds; sorted by
    sample."""
    rows = [{**params, "sample": i, "seed": seed, **samples[i]} for i in sorted(indices)]
    columns = [*params, "sample", "seed"]
    for row in rows:
        columns.extend(k for k in row if k not in columns and k != "seconds")
    if any("seconds" in row for row in rows):
        columns.append("seconds")
    table = pd.DataFrame(rows, columns=columns)
    # provenance travels with the table (pandas keeps attrs in parquet metadata)
    table.attrs.update({"root_seed": seed, "versions": _versions()})
    return table


def read_results(path: str | Path) -> tuple[dict, pd.DataFrame]:
    """Read a results file written by `run_ensemble`.

    Parameters
    ----------
    path : str or Path
        JSON-lines file.

    Returns
    -------
    header : dict
        The header line; ``n_samples`` is the largest count any run asked for.
    table : pandas.DataFrame
        One row per sample on disk, sorted by ``sample`` (duplicates dropped, a
        half-written last line ignored), with the same columns as `run_ensemble`.

    Examples
    --------
    More in :doc:`/tutorials/04_ensembles`.

    >>> import tempfile
    >>> from pathlib import Path
    >>> from ensembles import read_results, run_ensemble
    >>> from polycone import self_coupled_fiber, threshold
    >>> def task(params, seed):
    ...     net = self_coupled_fiber(params["N"], seed=seed)
    ...     return {"Lambda_c": params["N"] * threshold(net).lam / 2}
    >>> path = Path(tempfile.mkdtemp()) / "sc200.jsonl"
    >>> _ = run_ensemble(task, {"N": 200}, 4, seed=2018, path=path, workers=1,
    ...                  progress=False)
    >>> header, table = read_results(path)
    >>> header["n_samples"], header["root_seed"], len(table)
    (4, 2018, 4)
    """
    path = Path(path)
    header, samples, n_samples, _ = _parse(path.read_bytes(), path)
    if header is None:
        raise ValueError(f"{path}: no header (empty or unfinished file)")
    header = {**header, "n_samples": n_samples}
    return header, _table(header["params"], header["root_seed"], samples, samples)


# --------------------------------------------------------------------------- runner


def _default_workers() -> int:
    if hasattr(os, "sched_getaffinity"):  # honours taskset / batch-system CPU masks
        return max(1, len(os.sched_getaffinity(0)))
    return os.cpu_count() or 1


def run_ensemble(
    fn: Callable[[dict, np.random.SeedSequence], Mapping[str, Any]],
    params: dict,
    n_samples: int,
    seed: int,
    *, path: str | Path | None = None,
    workers: int | None = None,
    progress: bool = True,
    desc: str | None = None,
    chunksize: int = 1,
    start_method: str | None = None,
    scheduler: str | None = None,
    retries: int = 3,
) -> pd.DataFrame:
    """Evaluate ``fn`` on ``n_samples`` independent disorder samples.

    Parameters
    ----------
    fn : callable
        ``fn(params, seed) -> dict`` of scalars for one sample, where ``seed`` is a
        `numpy.random.SeedSequence`. Must be a picklable top-level function when
        ``workers > 1``. Its wall time is added as ``seconds`` unless it returns one.
    params : dict
        Parameters passed to ``fn`` and copied into the table; JSON scalar values.
    n_samples : int
        Number of samples; sample ``i`` gets ``sample_seed(seed, i)`` (:mod:`polycone.seeds`).
    seed : int
        Root seed (non-negative).
    path : str or Path, optional
        JSON-lines file that receives each sample as it finishes. If it exists, its
        samples are reused (``params`` and ``seed`` must match its header; a larger
        ``n_samples`` extends the run) and a half-written last line is cut off.
    workers : int, optional
        Processes; ``None`` means one per available CPU, ``1`` runs in this process.
        Ignored on a Dask cluster, whose workers run the samples.
    progress : bool
        Show a tqdm bar on stderr (counting resumed samples as done).
    desc : str, optional
        Label of the progress bar.
    chunksize : int
        Consecutive samples per task sent to a worker.
    start_method : str, optional
        Multiprocessing start method; default ``"forkserver"`` (``"spawn"`` if absent).
    scheduler : str, optional
        Address of a ``dask.distributed`` scheduler (``"tcp://host:8786"``) that runs
        the samples. Precedence: a non-empty ``scheduler`` always uses that cluster;
        ``None`` uses ``$DASK_SCHEDULER_ADDRESS`` if set and non-empty, unless
        ``workers == 1``; ``""`` ignores the environment. Otherwise samples run locally.
    retries : int
        Dask only: times a task that raised is rerun (transient failures on a node).
        Tasks of a worker that died are rescheduled anyway, up to Dask's
        ``distributed.scheduler.allowed-failures``.

    Returns
    -------
    pandas.DataFrame
        One row per sample ``0 .. n_samples - 1``, sorted by ``sample``: the params,
        ``sample``, ``seed`` (the root seed), the values of ``fn``, then ``seconds``.

    Raises
    ------
    ValueError
        Bad params, or a results file recorded with other params or root seed.
    RuntimeError
        ``fn`` failed on a sample (after every finished sample is on disk).
    OSError
        The Dask scheduler could not be reached (``distributed.comm.timeouts.connect``).

    Examples
    --------
    More in :doc:`/tutorials/04_ensembles` and :doc:`/howto/cluster`.

    >>> from ensembles import run_ensemble
    >>> from polycone import self_coupled_fiber, threshold
    >>> def task(params, seed):  # one disorder sample: a record of plain values
    ...     net = self_coupled_fiber(params["N"], seed=seed)
    ...     return {"Lambda_c": params["N"] * threshold(net).lam / 2}
    >>> df = run_ensemble(task, {"N": 200}, n_samples=4, seed=2018, workers=1,
    ...                   progress=False)
    >>> list(df.columns[:4]), len(df)
    (['N', 'sample', 'seed', 'Lambda_c'], 4)
    >>> df["Lambda_c"].round(4).tolist()  # the same for every run with root seed 2018
    [3.3708, 4.4239, 3.7118, 3.1187]
    """
    params = _check_params(params)
    seed, n_samples, workers, chunksize, scheduler = _check_run_args(
        seed, n_samples, workers, chunksize, retries, scheduler)
    store = _Store(Path(path)) if path is not None else None
    try:
        samples = {} if store is None else _open_store(store, fn, params, seed, n_samples)
        children = [sample_seed(seed, i) for i in range(n_samples)]
        todo = [i for i in range(n_samples) if i not in samples]
        chunks = [[(i, children[i]) for i in todo[k : k + chunksize]]
                  for k in range(0, len(todo), chunksize)]
        bar = tqdm(total=n_samples, initial=n_samples - len(todo), desc=desc, unit="sample",
                   disable=not progress, file=sys.stderr, dynamic_ncols=True)
        try:
            failure = _execute(fn, params, chunks, _Recorder(store, samples, bar), workers=workers,
                               start_method=start_method, scheduler=scheduler,
                               retries=int(retries))
        finally:
            bar.close()
    finally:
        if store is not None:
            store.close()
    if failure is not None:
        i, exc, tb = failure
        if tb is not None:
            exc.__cause__ = _RemoteTraceback(tb)
        raise RuntimeError(
            f"sample {i} (seed entropy={seed}, spawn_key={children[i].spawn_key}) failed: "
            f"{type(exc).__name__}: {exc}"
        ) from exc
    return _table(params, seed, samples, range(n_samples))


def _check_run_args(seed, n_samples, workers, chunksize, retries, scheduler):
    """Checked ``(seed, n_samples, workers, chunksize, scheduler)``; ValueError naming one."""
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ValueError(f"seed must be a non-negative int, not {seed!r}")
    if isinstance(n_samples, bool) or not isinstance(n_samples, int | np.integer):
        raise ValueError(f"n_samples must be an int, not {n_samples!r}")
    if int(n_samples) < 0:
        raise ValueError(f"n_samples must be >= 0, got {n_samples}")
    workers = _default_workers() if workers is None else int(workers)
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    if int(chunksize) < 1:
        raise ValueError(f"chunksize must be >= 1, got {chunksize}")
    if isinstance(retries, bool) or not isinstance(retries, int | np.integer) or retries < 0:
        raise ValueError(f"retries must be a non-negative int, not {retries!r}")
    if scheduler is None and workers != 1:
        scheduler = os.environ.get("DASK_SCHEDULER_ADDRESS") or None
    elif scheduler is not None and not isinstance(scheduler, str):
        raise ValueError(f"scheduler must be an address string, not {type(scheduler).__name__}")
    return int(seed), int(n_samples), workers, int(chunksize), scheduler


def _open_store(store: _Store, fn, params: dict, seed: int, n_samples: int) -> dict[int, dict]:
    """Samples already in the file (a half-written last line cut off); writes the header
    of a new file, checks that of an old one, records a larger ``n_samples``."""
    header, samples, recorded, good_end = _parse(store.read(), store.path)
    if good_end < os.fstat(store.fd).st_size:
        store.truncate(good_end)
    if header is None:
        store.append({"kind": "header", "params": params, "root_seed": seed,
                      "n_samples": n_samples, "versions": _versions(),
                      "fn": f"{getattr(fn, '__module__', '?')}."
                            f"{getattr(fn, '__qualname__', fn)}"})
    else:
        _check_header(header, params, seed, store.path)
        if n_samples > recorded:
            store.append({"kind": "extend", "n_samples": n_samples})
    return samples


class _Recorder:
    """Stores finished samples (file first, then memory) and advances the bar."""

    def __init__(self, store: _Store | None, samples: dict[int, dict], bar) -> None:
        self.store, self.samples, self.bar = store, samples, bar

    def __call__(self, outcomes) -> tuple[int, BaseException, str | None] | None:
        """Store finished samples; return the failure, if any."""
        for i, values, exc, tb in outcomes:
            if exc is not None:
                return i, exc, tb
            if i in self.samples:
                continue
            if self.store is not None:
                self.store.append({"kind": "sample", "sample": i, "values": values})
            self.samples[i] = values
            self.bar.update(1)
        return None


def _execute(fn, params, chunks, record, *, workers, start_method, scheduler, retries):
    """Run the chunks here, on a process pool or on Dask; the first failure, if any."""
    if not chunks:
        return None
    if scheduler:
        return _run_dask(fn, params, chunks, scheduler, retries, record)
    if workers > 1:
        return _run_pool(fn, params, chunks, workers, start_method, record)
    for chunk in chunks:
        if failure := record(_run_chunk(fn, params, chunk, remote=False)):
            return failure
    return None


def _run_pool(fn, params, chunks, workers, start_method, record):
    """Run ``chunks`` on a process pool, storing results as they complete."""
    try:
        pickle.dumps(fn)
    except Exception as exc:
        raise TypeError(
            f"fn must be a picklable top-level function when workers > 1: {exc}"
        ) from exc
    if start_method is None:
        methods = multiprocessing.get_all_start_methods()
        start_method = "forkserver" if "forkserver" in methods else "spawn"
    context = multiprocessing.get_context(start_method)
    pool = ProcessPoolExecutor(max_workers=min(workers, len(chunks)), mp_context=context)
    futures: dict[Future, list] = {}
    try:
        futures = {pool.submit(_run_chunk, fn, params, c, True): c for c in chunks}
        failure = None
        for future in as_completed(futures):
            try:
                outcomes = future.result()
            except Exception as exc:  # the pool broke, or a result did not unpickle
                failure = (futures[future][0][0], exc, None)
            else:
                failure = record(outcomes)
            if failure is not None:
                break
        if failure is not None:
            # cancel what has not started, keep what was already running
            for future in futures:
                future.cancel()
            wait(futures)
            for future in futures:
                if not future.cancelled() and future.exception() is None:
                    record(future.result())  # no-op for chunks stored already
        pool.shutdown(wait=True)
        return failure
    except BaseException:  # KeyboardInterrupt and the like: do not wait for the queue
        pool.shutdown(wait=False, cancel_futures=True)
        raise


def _run_dask(fn, params, chunks, address, retries, record):
    """Run ``chunks`` on the Dask cluster at ``address``, storing results as they complete."""
    try:
        from distributed import Client
        from distributed import as_completed as dask_as_completed
    except ImportError as exc:
        raise ImportError(
            f"scheduler={address!r} needs dask.distributed: pip install 'dask[distributed]'"
        ) from exc
    try:
        pickle.dumps(fn)
    except Exception as exc:
        raise TypeError(f"fn must be a picklable top-level function on a cluster: {exc}") from exc
    # our own client, not the default one: the caller may hold another client
    client = Client(address, set_as_default=False)
    futures: dict = {}
    try:
        # pure=False: tasks are never deduplicated against each other or cached results
        futures = {
            client.submit(_run_chunk_dask, fn, params, c, pure=False, retries=retries): c
            for c in chunks
        }
        failure = None
        for future in dask_as_completed(futures, loop=client.loop):
            failure = _dask_outcome(future, futures.pop(future), record)
            if failure is not None:
                break
        if failure is not None:
            # keep what finished already, drop the rest (running tasks cannot be stopped)
            for future, chunk in futures.items():
                if future.status in ("finished", "error"):
                    _dask_outcome(future, chunk, record)
            client.cancel(list(futures))
        return failure
    except BaseException:  # KeyboardInterrupt and the like: free the cluster
        client.cancel(list(futures))
        raise
    finally:
        futures.clear()
        client.close()


def _dask_outcome(future, chunk, record):
    """Store a finished Dask task's samples; return its failure, if any."""
    try:
        outcomes = future.result()
    except _ChunkFailed as exc:  # fn raised, on the last try: keep the samples before it
        outcomes = exc.args[0]
    except Exception as exc:  # e.g. KilledWorker: the task took down too many workers
        return chunk[0][0], exc, None
    return record(outcomes)
