"""A/B: the working tree's gibbs_advance against HEAD's (copied to /tmp/gbprev), same
process, taking turns; steps per thread-CPU second, medians."""
import os, pickle, sys, time
import numpy as np
sys.path.insert(0, os.getcwd()); sys.path.insert(0, "/tmp/gbprev")
from ensembles.chains import _gibbs as new
from prevpkg import _gibbs_prev as old
from ensembles.chains.kernels import GibbsKernel
Ns = [int(x) for x in sys.argv[1].split(",")]; steps = int(sys.argv[2]); repeats = int(sys.argv[3])
runs = {}
for N in Ns:
    d, z0, dim = pickle.load(open(f"/tmp/gb_kern_{N}.pkl", "rb"))
    k = object.__new__(GibbsKernel); k.__dict__.update(d); k.lookahead = 2  # the new engine; the old one ignores it
    for name, mod in (("before", old), ("new", new)):
        sts = [k.start(z0[c], np.random.default_rng(c)) for c in range(2)]
        runs[N, name] = (mod, k, sts, dim)
        out = np.empty(1); mod.gibbs_advance(k.arrays, sts[0].work, k._layout, k.beta, sts[0].rng, out, np.empty((0, sts[0].work.z.size)), 1, k.rate_tol, k._no_push)
rates = {key: [] for key in runs}
for _ in range(repeats):
    for key, (mod, k, sts, dim) in runs.items():
        sweeps = max(1, round(steps / dim))
        out = np.empty(sweeps); noz = np.empty((0, sts[0].work.z.size))
        c0 = time.thread_time()
        for st in sts:
            mod.gibbs_advance(k.arrays, st.work, k._layout, k.beta, st.rng, out, noz, dim, k.rate_tol, k._no_push)
        rates[key].append(2 * sweeps * dim / (time.thread_time() - c0))
for name in ("before", "new"):
    base = np.median(rates[Ns[0], name])
    for N in Ns:
        r = np.median(rates[N, name])
        print(f"{name:6} N={N:>8} steps/cpu_s {r:.3e} vs N={Ns[0]}: {r/base:.3f}  new/before {np.median(rates[N, 'new'])/np.median(rates[N, 'before']):.3f}")
