"""Ways of writing the same network differently, and of combining two.

A threshold, a max-slack state and any other result are properties of the physical
network, not of how its tables are written. These functions return the same network
written otherwise (fibres relabelled, contact rows reordered, the two sides of
contacts swapped, every fibre read backwards), ``xi`` scaled (which rescales
``lam``: the caps read ``lam xi``, so ``lam_c(c xi) = lam_c(xi) / c``), and the
disjoint union of two networks (which locks at the smaller threshold). They are the
transformations of the metamorphic tests (``tests/test_metamorphic.py``); the element
maps they return say where each element of the input went, so that tensions can be
compared.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .networks import ContactNetwork, NetworkError

__all__ = [
    "disjoint_union",
    "relabel_fibers",
    "reverse_fibers",
    "scale_xi",
    "shuffle_contacts",
    "swap_sides",
]


def _like(net: ContactNetwork, how: str, **fields: Any) -> ContactNetwork:
    base = {name: getattr(net, name) for name in (
        "N", "free_start", "free_end", "fiber_a", "k_a", "fiber_b", "k_b", "over_a", "xi")}
    base.update(fields)
    meta = {**net.meta, "transform": (net.meta.get("transform", "") + " " + how).strip()}
    return ContactNetwork(**base, symmetrized=net.symmetrized, meta=meta)


def relabel_fibers(net: ContactNetwork, perm: np.ndarray) -> tuple[ContactNetwork, np.ndarray]:
    """Fibre ``f`` becomes fibre ``perm[f]``.

    Returns the network and the element map (element ``i`` of ``net`` is element
    ``map[i]`` of the result).

    Examples
    --------
    The threshold does not depend on the fibres' labels (:doc:`/model`):

    >>> import numpy as np
    >>> from polycone import relabel_fibers, threshold, yarn
    >>> net = yarn(16, 6, 2, seed=1)
    >>> other, _ = relabel_fibers(net, np.random.default_rng(1).permutation(net.n_fibers))
    >>> bool(abs(threshold(other).lam - threshold(net).lam) <= 1e-12 * threshold(net).lam)
    True
    """
    perm = np.asarray(perm, dtype=np.int64)
    if sorted(perm.tolist()) != list(range(net.n_fibers)):
        raise NetworkError(f"perm must be a permutation of 0..{net.n_fibers - 1}")
    inv = np.argsort(perm)  # new fibre g was old fibre inv[g]
    out = _like(net, "relabel_fibers", N=net.N[inv], free_start=net.free_start[inv],
                free_end=net.free_end[inv], fiber_a=perm[net.fiber_a],
                fiber_b=perm[net.fiber_b])
    f_of = np.repeat(np.arange(net.n_fibers), net.N + 1)
    e_of = np.arange(net.n_elements) - net.offsets[f_of]
    return out, out.element(perm[f_of], e_of)


def shuffle_contacts(net: ContactNetwork, order: np.ndarray) -> ContactNetwork:
    """The contact rows in the order ``order`` (a permutation of the contacts).

    Examples
    --------
    The threshold does not depend on the order of the contact rows:

    >>> import numpy as np
    >>> from polycone import shuffle_contacts, threshold, yarn
    >>> net = yarn(16, 6, 2, seed=1)
    >>> order = np.random.default_rng(0).permutation(net.n_contacts)
    >>> shuffled = shuffle_contacts(net, order)
    >>> bool(abs(threshold(shuffled).lam - threshold(net).lam) < 1e-12)
    True
    """
    order = np.asarray(order, dtype=np.int64)
    if sorted(order.tolist()) != list(range(net.n_contacts)):
        raise NetworkError(f"order must be a permutation of 0..{net.n_contacts - 1}")
    return _like(net, "shuffle_contacts", **{
        name: getattr(net, name)[order]
        for name in ("fiber_a", "k_a", "fiber_b", "k_b", "over_a", "xi")})


def swap_sides(net: ContactNetwork, which: np.ndarray | None = None) -> ContactNetwork:
    """Contacts in ``which`` (bool mask or indices; default all) written b-first.

    Examples
    --------
    Writing a contact b-first (its fibres swapped, the over-wrap flag with them) leaves
    the physics unchanged:

    >>> from polycone import swap_sides, threshold, yarn
    >>> net = yarn(16, 6, 2, seed=1)
    >>> swapped = swap_sides(net)
    >>> bool((swapped.fiber_a == net.fiber_b).all())
    True
    >>> bool(abs(threshold(swapped).lam - threshold(net).lam) < 1e-12)
    True
    """
    sw = np.zeros(net.n_contacts, dtype=bool)
    sw[np.arange(net.n_contacts) if which is None else np.asarray(which)] = True
    return _like(net, "swap_sides",
                 fiber_a=np.where(sw, net.fiber_b, net.fiber_a),
                 k_a=np.where(sw, net.k_b, net.k_a),
                 fiber_b=np.where(sw, net.fiber_a, net.fiber_b),
                 k_b=np.where(sw, net.k_a, net.k_b),
                 over_a=np.where(sw, ~net.over_a, net.over_a))


def reverse_fibers(net: ContactNetwork) -> tuple[ContactNetwork, np.ndarray]:
    """Every fibre read backwards: position ``k -> N + 1 - k``, element ``e -> N - e``,
    start and end swapped. All fibres at once: reversing one fibre alone would flip the
    sign of its tension change at each contact, which is not the same physical network.

    Returns the network and the element map.

    Examples
    --------
    >>> from polycone import reverse_fibers, threshold, yarn
    >>> net = yarn(16, 6, 2, seed=1)
    >>> rev, _ = reverse_fibers(net)
    >>> bool(abs(threshold(rev).lam - threshold(net).lam) <= 1e-12 * threshold(net).lam)
    True
    """
    out = _like(net, "reverse_fibers", free_start=net.free_end, free_end=net.free_start,
                k_a=net.N[net.fiber_a] + 1 - net.k_a, k_b=net.N[net.fiber_b] + 1 - net.k_b)
    f_of = np.repeat(np.arange(net.n_fibers), net.N + 1)
    e_of = np.arange(net.n_elements) - net.offsets[f_of]
    return out, out.element(f_of, net.N[f_of] - e_of)


def scale_xi(net: ContactNetwork, c: float) -> ContactNetwork:
    """``xi -> c xi`` (``c > 0``): thresholds scale as ``1/c``.

    Examples
    --------
    Scaling every ``xi`` by ``c`` divides the threshold by ``c``:

    >>> from polycone import scale_xi, threshold, yarn
    >>> net = yarn(16, 6, 2, seed=1)
    >>> round(2 * threshold(scale_xi(net, 2.0)).lam / threshold(net).lam, 12)
    1.0
    """
    c = float(c)
    if not (np.isfinite(c) and c > 0):
        raise NetworkError(f"c must be finite and > 0, got {c!r}")
    return _like(net, f"scale_xi({c:g})", xi=c * net.xi)


def disjoint_union(first: ContactNetwork, second: ContactNetwork) -> ContactNetwork:
    """The two networks side by side, sharing no fibre (``second``'s fibres follow
    ``first``'s). Its cone is the product of theirs, so it locks at the smaller
    threshold.

    Examples
    --------
    Two networks side by side lock at the smaller of their thresholds:

    >>> from polycone import disjoint_union, self_coupled_fiber, threshold, yarn
    >>> a, b = yarn(16, 6, 2, seed=1), self_coupled_fiber(50, seed=2)
    >>> both = disjoint_union(a, b)
    >>> both.n_fibers, bool(abs(threshold(both).lam - min(threshold(a).lam, threshold(b).lam))
    ...                     <= 1e-12 * threshold(both).lam)
    (13, True)
    """
    if first.symmetrized != second.symmetrized:
        raise NetworkError("disjoint_union needs two networks with the same `symmetrized`")
    nf = first.n_fibers
    cat = {name: np.concatenate([getattr(first, name), getattr(second, name)])
           for name in ("N", "free_start", "free_end", "k_a", "k_b", "over_a", "xi")}
    cat["fiber_a"] = np.concatenate([first.fiber_a, second.fiber_a + nf])
    cat["fiber_b"] = np.concatenate([first.fiber_b, second.fiber_b + nf])
    meta = {"builder": "disjoint_union", "first": first.identity(), "second": second.identity()}
    return ContactNetwork(**cat, symmetrized=first.symmetrized, meta=meta)
