"""Dijkstra's search on a compressed sparse row graph of positive edge costs, compiled.

Vertices are settled in the order of their cost and, between equal costs, of their number,
highest first; each settled vertex's edges are relaxed in its row's order, and a cost is
replaced only by a strictly lower one. That is the order SciPy's ``dijkstra`` settles them
in (SciPy 1.16 and later: a binary heap of (−cost, vertex) pairs, the greatest popped
first), so costs and predecessors are SciPy's to the bit, the choices between equal costs
included (tests/test_route.py holds the two to it).

As each vertex's cost is final once settled, a search that stops after settling every
vertex as cheap as the first target it settles gives those vertices the whole search's
costs and predecessors: :func:`nearest` finds the cheapest of several targets at the cost
of the vertices nearer than it, with no bound to guess and grow.
"""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray

Costs = NDArray[np.float64]
Index = NDArray[np.int32]
#: A graph's CSR arrays: row pointers, column indices, edge costs.
Graph = tuple[Index, Index, Costs]
#: A search's working arrays: stop, cost, predecessor, place, heap, reached.
Work = tuple[NDArray[np.bool_], Costs, Index, Index, Index, Index]
#: SciPy's predecessor of a vertex with none (the source, or one not reached).
NO_PREDECESSOR = -9999
#: A vertex's place in the heap when it has never been in it, and once it is settled.
_UNSEEN, _SETTLED = -1, -2


@numba.njit(cache=True)
def _before(cost: Costs, a: int, b: int) -> bool:
    """Return whether vertex ``a`` is settled before ``b``: cheaper, or as cheap and higher."""
    return cost[a] < cost[b] or (cost[a] == cost[b] and a > b)


@numba.njit(cache=True)
def _put(heap: Index, place: Index, k: int, v: int) -> None:
    """Put vertex ``v`` at the heap's entry ``k``."""
    heap[k] = v
    place[v] = k


@numba.njit(cache=True)
def _rise(heap: Index, place: Index, cost: Costs, k: int) -> None:
    """Move the heap's entry at ``k`` up to where it belongs."""
    v = heap[k]
    while k > 0 and _before(cost, v, heap[(k - 1) // 2]):
        _put(heap, place, k, heap[(k - 1) // 2])
        k = (k - 1) // 2
    _put(heap, place, k, v)


@numba.njit(cache=True)
def _sink(heap: Index, place: Index, cost: Costs, size: int) -> None:
    """Move the heap's root down to where it belongs among its first ``size`` entries."""
    k, v = 0, heap[0]
    while True:
        child = 2 * k + 1
        if child + 1 < size and _before(cost, heap[child + 1], heap[child]):
            child += 1
        if child >= size or not _before(cost, heap[child], v):
            break
        _put(heap, place, k, heap[child])
        k = child
    _put(heap, place, k, v)


@numba.njit(cache=True)
def settle(graph: Graph, source: int, work: Work) -> tuple[int, float]:
    """Search ``graph`` from ``source``; return how many vertices it gave a cost (listed in
    ``reached``) and the cost of the first ``stop`` vertex it settled (inf if none).

    The search settles every vertex as cheap as that first ``stop`` vertex, or all it
    reaches when none is. On entry ``cost`` is all inf, ``predecessor`` all
    :data:`NO_PREDECESSOR` and ``place`` all ``_UNSEEN``; ``heap`` and ``reached`` are as
    long as there are vertices (their contents do not matter).
    """
    indptr, indices, weights = graph
    stop, cost, predecessor, place, heap, reached = work
    cost[source] = 0.0
    _put(heap, place, 0, source)
    reached[0] = source
    size, count = 1, 1
    stop_cost = np.inf
    while size > 0:
        v = heap[0]
        here = cost[v]
        if here > stop_cost:
            break
        size -= 1
        if size > 0:
            _put(heap, place, 0, heap[size])
            _sink(heap, place, cost, size)
        place[v] = _SETTLED
        if stop[v] and stop_cost == np.inf:
            stop_cost = here
        for e in range(indptr[v], indptr[v + 1]):
            j = indices[e]
            lower = here + weights[e]
            if lower < cost[j]:  # never a settled vertex's: the costs are positive
                cost[j] = lower
                predecessor[j] = v
                if place[j] == _UNSEEN:
                    _put(heap, place, size, j)
                    reached[count] = j
                    size += 1
                    count += 1
                _rise(heap, place, cost, place[j])
    return count, stop_cost


@numba.njit(cache=True)
def nearest(
    graph: Graph, source: int, targets: NDArray[np.int64], work: Work
) -> tuple[int, NDArray[np.int64]]:
    """Return the first of ``targets`` (its index in them, −1 if none is reached) as cheap
    to reach from ``source`` as any, and the vertices of its cheapest path from ``source``.

    The working arrays are as :func:`settle` takes them, and ``stop`` all False; they are
    left so.
    """
    stop, cost, predecessor, place, _, reached = work
    for t in targets:
        stop[t] = True
    count, stop_cost = settle(graph, source, work)
    found = -1
    for i in range(targets.size):
        if cost[targets[i]] == stop_cost < np.inf:
            found = i
            break
    path = np.empty(0, dtype=np.int64)
    if found >= 0:
        length = 1
        v = targets[found]
        while predecessor[v] >= 0:
            v = predecessor[v]
            length += 1
        path = np.empty(length, dtype=np.int64)
        v = targets[found]
        for k in range(length - 1, -1, -1):
            path[k] = v
            v = predecessor[v]
    for t in targets:
        stop[t] = False
    for k in range(count):
        v = reached[k]
        cost[v] = np.inf
        predecessor[v] = NO_PREDECESSOR
        place[v] = _UNSEEN
    return found, path


class Searcher:
    """Searches of one graph (its CSR arrays: row pointers, column indices, edge costs),
    with working arrays kept between :meth:`nearest` searches (one search at a time)."""

    def __init__(
        self, indptr: NDArray[np.int32], indices: NDArray[np.int32], weights: NDArray[np.float64]
    ) -> None:
        self.graph = (indptr, indices, weights)
        self.size = indptr.size - 1
        self._work: Work | None = None

    def _fresh(self) -> Work:
        """Return new working arrays: stop, cost, predecessor, place, heap, reached."""
        n = self.size
        return (
            np.zeros(n, dtype=np.bool_),
            np.full(n, np.inf),
            np.full(n, NO_PREDECESSOR, dtype=np.int32),
            np.full(n, _UNSEEN, dtype=np.int32),
            np.empty(n, dtype=np.int32),
            np.empty(n, dtype=np.int32),
        )

    def whole(self, source: int) -> tuple[NDArray[np.float64], NDArray[np.int32]]:
        """Return the costs from ``source`` to every vertex (inf where not reached) and each
        vertex's predecessor on its cheapest path (:data:`NO_PREDECESSOR` for none)."""
        work = self._fresh()
        settle(self.graph, source, work)
        return work[1], work[2]

    def nearest(self, source: int, targets: NDArray[np.int64]) -> tuple[int, list[int]]:
        """Return the index in ``targets`` of the first as cheap to reach from ``source`` as
        any (−1 if none is reached) and the vertices of its cheapest path from ``source``."""
        if self._work is None:
            self._work = self._fresh()
        found, path = nearest(self.graph, source, targets, self._work)
        return int(found), path.tolist()
