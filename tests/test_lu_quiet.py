"""SuperLU never sees a structurally singular matrix: it would print BLAS errors
("On entry to DTRSV parameter number 6 had an illegal value") before raising."""

import subprocess
import sys

import numpy as np
import pytest
import scipy.sparse as sp

from polycone.pencil import pencil_root, sparse_lu

#: A yarn (sample 139 of the yarn_length study's m6 N = 32 point) whose pencil search
#: factorizes structurally singular pencils at its shifts.
SAMPLE = ("polycone.yarn(32, 6, 2, seed=np.random.SeedSequence(305751920, "
          "spawn_key=(139,)))")


def test_sparse_lu_refuses_structurally_singular():
    A = sp.csc_matrix(np.array([[1.0, 2.0, 0.0], [3.0, 4.0, 0.0], [5.0, 6.0, 0.0]]))
    with pytest.raises(RuntimeError, match="singular"):
        sparse_lu(A)
    B = sp.csc_matrix(np.array([[2.0, 1.0], [1.0, 3.0]]))
    np.testing.assert_allclose(sparse_lu(B).solve(np.array([3.0, 4.0])), [1.0, 1.0])


def test_singular_pencil_has_no_root():
    # a 70 x 70 pencil (above the dense cut-off) whose last column is empty: det = 0
    P0 = sp.random(70, 70, density=0.2, random_state=1, format="lil") + sp.identity(70)
    P0 = sp.lil_matrix(P0)
    P0[:, 69] = 0.0
    P1 = sp.lil_matrix((70, 70))
    P1[:, :69] = sp.identity(70).tolil()[:, :69]
    assert pencil_root(sp.csc_matrix(P0), sp.csc_matrix(P1), 1.0) is None


def test_threshold_prints_no_blas_error():
    code = ("import numpy as np, polycone\n"
            f"r = polycone.threshold({SAMPLE})\n"
            "print(repr(r.lam * 32))\n")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=300)
    assert run.returncode == 0, run.stderr
    assert "On entry" not in run.stderr + run.stdout
    assert abs(float(run.stdout) - 10.224758968540794) < 1e-8
