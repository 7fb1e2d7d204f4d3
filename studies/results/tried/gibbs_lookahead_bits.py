import os, pickle, sys
import numpy as np
sys.path.insert(0, os.getcwd()); sys.path.insert(0, "/tmp/gbprev")
from ensembles.chains import _gibbs as new
from prevpkg import _gibbs_prev as old
from ensembles.chains.kernels import GibbsKernel
d, z0, dim = pickle.load(open("/tmp/gb_kern_1000.pkl", "rb"))
res = {}
for la in (1, 2):
    k = object.__new__(GibbsKernel); k.__dict__.update(d); k.lookahead = la
    for name, mod in (("before", old), ("new", new)):
        st = k.start(z0[0], np.random.default_rng(5))
        R = np.empty(200); noz = np.empty((200, st.work.z.size))
        mod.gibbs_advance(k.arrays, st.work, k._layout, k.beta, st.rng, R, noz, dim, k.rate_tol, k._no_push)
        res[name, la] = (R, noz)
print("lookahead 1, new == before bit for bit:", np.array_equal(res["new", 1][1], res["before", 1][1]) and np.array_equal(res["new", 1][0], res["before", 1][0]))
print("lookahead 2, new == before:", np.array_equal(res["new", 2][1], res["before", 2][1]))
print("means of R over 200 draws: before", res["before", 1][0].mean(), "new (2 ahead)", res["new", 2][0].mean())
