"""Interleaved tag/tmin (strided views of one buffer) against separate arrays, same engine."""
import os, pickle, sys, time
import numpy as np
sys.path.insert(0, os.getcwd())
from ensembles.chains import _gibbs as g
from ensembles.chains.kernels import GibbsKernel
Ns = [int(x) for x in sys.argv[1].split(",")]; steps = int(sys.argv[2]); repeats = int(sys.argv[3])
runs = {}
for N in Ns:
    d, z0, dim = pickle.load(open(f"/tmp/gb_kern_{N}.pkl", "rb"))
    k = object.__new__(GibbsKernel); k.__dict__.update(d); k.lookahead = 2
    for name in ("separate", "interleaved"):
        sts = [k.start(z0[c], np.random.default_rng(c)) for c in range(2)]
        if name == "interleaved":
            new = []
            for st in sts:
                w = st.work
                nb = w.lazy.shape[0]
                buf = np.empty(2 * nb + 8)
                off = (-(buf.ctypes.data // 8)) % 8  # align to 64 bytes
                buf = buf[off:off + 2 * nb]
                lazy, bmin = buf[1::2], buf[0::2]
                w2 = w._replace(lazy=lazy, bmin=bmin)
                g.gibbs_refresh(k.arrays, w2, k._layout)
                st.work = w2
        runs[N, name] = (k, sts, dim)
        out = np.empty(1)
        g.gibbs_advance(k.arrays, sts[0].work, k._layout, k.beta, sts[0].rng, out, np.empty((0, sts[0].work.z.size)), 1, k.rate_tol, k._no_push)
rates = {key: [] for key in runs}
for _ in range(repeats):
    for key, (k, sts, dim) in runs.items():
        sweeps = max(1, round(steps / dim))
        out = np.empty(sweeps); noz = np.empty((0, sts[0].work.z.size))
        c0 = time.thread_time()
        for st in sts:
            g.gibbs_advance(k.arrays, st.work, k._layout, k.beta, st.rng, out, noz, dim, k.rate_tol, k._no_push)
        rates[key].append(2 * sweeps * dim / (time.thread_time() - c0))
for N in Ns:
    a, b = np.median(rates[N, "separate"]), np.median(rates[N, "interleaved"])
    print(f"N={N:>8} separate {a:.3e} interleaved {b:.3e} interleaved/separate {b/a:.3f}")
