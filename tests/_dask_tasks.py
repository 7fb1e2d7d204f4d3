"""Toy task for ``test_dask.py``, in its own module so that Dask workers can import it.

The workers find it because ``test_dask.py`` puts ``tests/`` on their ``PYTHONPATH``
(and ``spawn`` hands them the test process's ``sys.path`` too). Not a test module:
pytest does not collect it.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np


def _log(params: dict, event: str, i: int) -> None:
    if params.get("log"):
        with open(params["log"], "a") as f:  # one short O_APPEND write per line
            f.write(f"{event} {i} {os.getpid()}\n")


def toy(params: dict, seed: np.random.SeedSequence) -> dict:
    """One normal draw; optionally logs start/end, sleeps, waits, fails once or always."""
    i = seed.spawn_key[-1]
    _log(params, "start", i)
    if params.get("sleep"):
        time.sleep(params["sleep"])
    if params.get("hold_at") == i:  # in flight until the test releases it (at most 2 min)
        deadline = time.monotonic() + 120
        while not Path(params["release"]).exists() and time.monotonic() < deadline:
            time.sleep(0.01)
    if params.get("flaky_at") == i:
        marker = Path(params["flaky_dir"]) / f"failed-{i}"
        if not marker.exists():  # fails on the first try only, like a node hiccup
            marker.touch()
            raise OSError(f"transient failure at {i}")
    if params.get("fail_at") == i:
        raise ValueError(f"boom at {i}")
    rng = np.random.default_rng(seed)
    _log(params, "end", i)
    return {"x": params["scale"] * rng.normal(), "n": np.int64(i % 4)}


def read_log(path: Path) -> list[tuple[str, int, int]]:
    """``(event, sample, pid)`` lines of a log; a line still being written is skipped."""
    if not path.exists():
        return []
    out = []
    for line in path.read_text().split("\n")[:-1]:  # [:-1]: only newline-terminated lines
        parts = line.split()
        if len(parts) == 3 and parts[0] in ("start", "end"):
            out.append((parts[0], int(parts[1]), int(parts[2])))
    return out
