"""Chain files: a sampler's draws saved block by block, and resumed bit for bit.

Format: a directory with ``header.json`` (what the chains sample: network fingerprint,
``lam``, root seed, kernel and its settings) and one ``block-NNNNNN.npz`` per block of
draws, holding that block's order parameter ``R`` (n_chains, n), the kept transfer
variables ``Z`` (n_chains, n_kept, n_var) when kept, and the state of every chain
after the block (the kernel's working arrays and the ``numpy.random.Generator`` state).

Why this format and not zarr, netCDF or parquet: a block must be written *atomically*
together with the chain states that continue it, or a resumed run would not be bit for
bit the uninterrupted one. A ``.npz`` is written to a temporary name, fsynced and renamed
(``os.replace`` is atomic on POSIX), so ``kill -9`` loses at most the block in flight and
never leaves a half-written block behind; float64 draws and generator states are stored
exactly; and it needs nothing beyond numpy (zarr and xarray are not dependencies of the
toolkit, and parquet is a table format, not one for ``(chain, draw, variable)`` arrays
next to a generator state). :meth:`ensembles.chains.sampler.MaxEntropySampler.to_inference_data`
converts to ArviZ (netCDF) when that is wanted.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["ChainFile", "network_fingerprint"]


def network_fingerprint(net) -> str:
    """SHA-256 (16 hex digits) of a network's arrays: any change of a contact, a fiber
    length, an end or ``xi`` changes it (relabelled copies count as other networks)."""
    h = hashlib.sha256()
    for name in ("N", "free_start", "free_end", "fiber_a", "k_a", "fiber_b", "k_b", "over_a",
                 "xi"):
        a = np.ascontiguousarray(getattr(net, name))
        h.update(name.encode() + str(a.dtype).encode() + a.tobytes())
    h.update(b"sym" if net.symmetrized else b"plain")
    return h.hexdigest()[:16]


def _fsync_dir(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


class ChainFile:
    """A chain directory: ``header.json`` plus one ``.npz`` per block (see module doc)."""

    def __init__(self, path: str | Path, header: dict[str, Any]) -> None:
        self.path = Path(path)
        self.header = json.loads(json.dumps(header))  # as it reads back
        self.path.mkdir(parents=True, exist_ok=True)
        head = self.path / "header.json"
        if head.is_file():
            self._check(json.loads(head.read_text()))
        else:
            tmp = head.with_suffix(".tmp")
            tmp.write_text(json.dumps(self.header, indent=1))
            os.replace(tmp, head)
            _fsync_dir(self.path)

    def _check(self, old: dict) -> None:
        for key in self.header:
            if old.get(key, "<absent>") != self.header[key]:
                raise ValueError(
                    f"{self.path}: {key} is {self.header[key]!r} in this sampler but "
                    f"{old.get(key, '<absent>')!r} in the file; refusing to continue chains "
                    "of another run (use another path)")

    def blocks(self) -> list[Path]:
        return sorted(self.path.glob("block-*.npz"))

    def write(self, R: np.ndarray, Z: np.ndarray | None, states: list[dict[str, np.ndarray]],
              rng_states: list[dict], meta: dict[str, Any]) -> None:
        """Append one block atomically (temporary file, fsync, rename)."""
        k = len(self.blocks())
        final = self.path / f"block-{k:06d}.npz"
        tmp = self.path / f".block-{k:06d}.tmp.npz"
        arrays = {"R": R, "rng": np.array(json.dumps(rng_states)),
                  "meta": np.array(json.dumps(meta))}
        if Z is not None:
            arrays["Z"] = Z
        for c, st in enumerate(states):
            arrays.update({f"state{c}_{name}": v for name, v in st.items()})
        with open(tmp, "wb") as f:
            np.savez(f, **arrays)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, final)
        _fsync_dir(self.path)

    def read(self, n_chains: int) -> tuple[list[np.ndarray], list[np.ndarray], list, list, list]:
        """``(R blocks, Z blocks, last states, last rng states, metas)`` of every block."""
        Rs, Zs, metas = [], [], []
        states: list[dict[str, np.ndarray]] = []
        rngs: list = []
        for p in self.blocks():
            with np.load(p) as d:
                Rs.append(d["R"])
                if "Z" in d:
                    Zs.append(d["Z"])
                metas.append(json.loads(str(d["meta"])))
                rngs = json.loads(str(d["rng"]))
                states = [{k.split("_", 1)[1]: d[k] for k in d.files
                           if k.startswith(f"state{c}_")} for c in range(n_chains)]
        return Rs, Zs, states, rngs, metas
