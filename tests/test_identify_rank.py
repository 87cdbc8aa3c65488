"""The seed's rank from its symbolic model beside the numerical QR rank (pycoop.identify).

The symbolic model: the planar closed chain of symbolic/ (CasADi SX), its regressor W(q, q̇, q̇_r,
q̈_r) built from the seed's own description (its kin numbers put in, the states left symbolic).
Its rank as a matrix of functions of the state (the symbolic rank): W's entries are analytic in
the state, so a minor that is not identically zero is non-zero at almost every state, and the SX
expressions evaluated by CasADi at random states (seeded), not through the compiled library, give
that rank with probability one. (The structural rank, ``casadi.sprank`` of W stacked over
independent symbolic states, is 20 here: the expression graph keeps terms that cancel identically,
so it bounds nothing.)

Beside them the numerical rank of the compiled model (``identify.base_parameters``, QR with column
pivoting): 10 of 20 (docs/identify.md), and the same relations among the columns.
"""
import numpy as np
import pytest

import pycoop
from pycoop import identify


@pytest.fixture(scope="module")
def symbolic_w():
    """(model, W as a CasADi Function of (q, q̇, q̈), q̇_r = q̇ and q̈_r = q̈)."""
    ca = pytest.importorskip("casadi")
    from pycoop.generate import symbolic_package
    model = pycoop.Model("seed")
    regressor = next(f for f in symbolic_package().kernels.build() if f.name().endswith("regressor"))
    n = model.n
    q, dq, ddq = (ca.SX.sym(name, n) for name in ("q", "dq", "ddq"))
    # qc is not read by the planar kernels (they close the chain in closed form)
    w = regressor(q, ca.SX.zeros(n), dq, dq, ddq, model.kin)
    return model, ca.Function("W", [q, dq, ddq], [w])


def test_the_symbolic_rank_equals_the_numerical_rank(symbolic_w):
    model, w_of = symbolic_w
    base = identify.base_parameters(model)
    assert (base.rank, base.n_parameters) == (10, 20)
    for seed in (3, 4):
        q, dq, ddq = identify.random_states(model, 30, seed=seed)
        Y = np.vstack([np.asarray(w_of(q[k], dq[k], ddq[k])) for k in range(len(q))])
        s = np.linalg.svd(Y, compute_uv=False)
        # the gap is wide: the 10th singular value is ~1e-3 of the first, the 11th at round-off
        assert s[9] > 1e-6 * s[0] and s[10] < 1e-12 * s[0], s / s[0]
        assert int(np.sum(s > identify.RANK_RTOL * s[0])) == base.rank
        # the compiled model's W is the symbolic one (generated code against its source, 1e-12)
        np.testing.assert_allclose(identify.stacked_regressor(model, (q, dq, ddq)), Y, rtol=0,
                                   atol=1e-12 * np.abs(Y).max())
        # and the relations the QR found hold in the symbolic W: W Θ = W_base β for any Θ
        theta = np.random.default_rng(seed).normal(size=base.n_parameters)
        np.testing.assert_allclose(base.regressor(Y) @ base.values(theta), Y @ theta, rtol=0,
                                   atol=1e-10 * np.abs(Y).max() * np.abs(theta).sum())
