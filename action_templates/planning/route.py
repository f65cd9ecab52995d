"""Ordering the sites on a traversability graph of the terrain (SciPy's sparse graphs).

The graph's nodes are the cells of a grid over the terrain (``GRAPH_STEP_M`` apart); an
8-connected edge joins two cells when neither is steeper than ``MAX_DRIVE_SLOPE_DEG`` nor
nearer a rock's edge than ``BASE_ROCK_CLEARANCE_M`` (where the rover's body clears it), and
weighs its length times 1 + slope / 10° (climbing costs). Sites and the lander
join their nearest passable cell. The tour is greedy: from where the rover stands, the
nearest undeployed site by slope-weighted shortest-path cost; back to the lander when the
rack is empty.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.sparse import csr_array

from ..errors import PlanningError
from ..network.layout import XY
from ..network.terrain import Terrain
from .shortest import Searcher

GRAPH_STEP_M = 1.0
MAX_DRIVE_SLOPE_DEG = 20.0
#: The rover's base keeps this far from a rock's edge, driving or stopping to work, m: about
#: half the length of the shipped rovers' footprints (0.86–1.01 m long, 0.69–0.84 m wide),
#: so that the body clears the rock.
BASE_ROCK_CLEARANCE_M = 0.5
#: And this far inside the terrain's edge, m.
BASE_EDGE_MARGIN_M = 0.5
#: A search's costs per node (m, inf: not reached), its predecessors (scipy's dijkstra's
#: int32, negative for none), and node numbers.
Costs = NDArray[np.float64]
Tree = NDArray[np.int32]
Nodes = NDArray[np.int64]
#: Neighbours of a cell, (di, dj): each edge of the 8-connected grid once.
_NEIGHBOURS = ((1, 0), (0, 1), (1, 1), (1, -1))


def can_stand(terrain: Terrain, x: float, y: float) -> bool:
    """Return whether the rover's base may stop at (x, y): on the terrain, drivable, clear
    of rocks."""
    return (
        terrain.spec.contains((x, y), BASE_EDGE_MARGIN_M)
        and terrain.slope_at(x, y) <= MAX_DRIVE_SLOPE_DEG
        and terrain.clearance_at(x, y) > BASE_ROCK_CLEARANCE_M
    )


def _clear_cells(
    terrain: Terrain, xs: NDArray[np.float64], ys: NDArray[np.float64]
) -> NDArray[np.bool_]:
    """Return which cells of the grid ``xs`` × ``ys`` (m) are farther than
    :data:`BASE_ROCK_CLEARANCE_M` from every rock's edge: ``rock_clearance_m(gx, gy) >
    BASE_ROCK_CLEARANCE_M`` to the bit, each rock's distances reckoned the same way but only
    on the cells within a metre more of it (beyond, it cannot come that near)."""
    clear = np.ones((len(xs), len(ys)), dtype=bool)
    for rock in terrain.rocks:
        (cx, cy), radius = rock.center, rock.radius_m
        near = radius + BASE_ROCK_CLEARANCE_M + 1.0
        i = slice(*np.searchsorted(xs, [cx - near, cx + near]))
        j = slice(*np.searchsorted(ys, [cy - near, cy + near]))
        edge = np.hypot(xs[i][:, None] - cx, ys[j][None, :] - cy) - radius
        clear[i, j] &= edge > BASE_ROCK_CLEARANCE_M
    return clear


@dataclass(frozen=True)
class Leg:
    """One drive: from a place to another along a path (m)."""

    start: str
    end: str
    path: tuple[XY, ...]
    length_m: float


class TraversabilityGraph:
    """Shortest drivable paths between points of the terrain.

    Node ``i * len(ys) + j`` is the cell at (``xs[i]``, ``ys[j]``); an impassable cell is a
    node without edges. ``weights`` is the symmetric sparse matrix of edge costs (m,
    slope-weighted).
    """

    def __init__(self, terrain: Terrain, step_m: float = GRAPH_STEP_M) -> None:
        spec = terrain.spec
        xs = np.arange(
            spec.center[0] - spec.size_m[0] / 2 + 0.5,
            spec.center[0] + spec.size_m[0] / 2 - 0.5 + 1e-9,
            step_m,
        )
        ys = np.arange(
            spec.center[1] - spec.size_m[1] / 2 + 0.5,
            spec.center[1] + spec.size_m[1] / 2 - 0.5 + 1e-9,
            step_m,
        )
        gx, gy = np.meshgrid(xs, ys, indexing="ij")
        slope = terrain.slope_deg(gx, gy)
        passable = (slope <= MAX_DRIVE_SLOPE_DEG) & _clear_cells(terrain, xs, ys)
        self.xs, self.ys, self.passable, self.step_m = xs, ys, passable, step_m
        index = np.arange(passable.size).reshape(passable.shape)
        rows, cols, costs = [], [], []
        for di, dj in _NEIGHBOURS:
            # Cells (i, j) and (i + di, j + dj) both on the grid: the slices of each end.
            here = (slice(0, len(xs) - di), slice(max(0, -dj), len(ys) - max(0, dj)))
            there = (slice(di, len(xs)), slice(max(0, dj), len(ys) + min(0, dj)))
            both = passable[here] & passable[there]
            climb = 1.0 + np.maximum(slope[here], slope[there])[both] / 10.0
            rows.append(index[here][both])
            cols.append(index[there][both])
            costs.append(step_m * math.hypot(di, dj) * climb)
        a, b, w = np.concatenate(rows), np.concatenate(cols), np.concatenate(costs)
        size = passable.size
        weights = csr_array(
            (np.concatenate([w, w]), (np.concatenate([a, b]), np.concatenate([b, a]))),
            shape=(size, size),
        )
        # 32-bit indices, as SciPy's search takes them (and the compiled search, one signature).
        self.weights = csr_array(
            (weights.data, weights.indices.astype(np.int32), weights.indptr.astype(np.int32)),
            shape=(size, size),
        )
        self._centres = list(zip(gx.ravel().tolist(), gy.ravel().tolist(), strict=True))
        self._searcher = Searcher(self.weights.indptr, self.weights.indices, self.weights.data)

    def node(self, point: XY) -> int:
        """Return the passable cell nearest to ``point`` (the first of equals, by index).

        The search looks in a window of cells about the point, doubled until the nearest
        passable cell in it is nearer than any cell outside it can be.
        """
        if not self.passable.any():
            raise PlanningError("the terrain has no drivable cell")
        x, y = point
        size_i, size_j = self.passable.shape
        ci = min(max(round((x - self.xs[0]) / self.step_m), 0), size_i - 1)
        cj = min(max(round((y - self.ys[0]) / self.step_m), 0), size_j - 1)
        half = 1
        while True:
            i0, i1 = max(ci - half, 0), min(ci + half, size_i - 1)
            j0, j1 = max(cj - half, 0), min(cj + half, size_j - 1)
            outside = min(
                x - self.xs[i0 - 1] if i0 > 0 else math.inf,
                self.xs[i1 + 1] - x if i1 < size_i - 1 else math.inf,
                y - self.ys[j0 - 1] if j0 > 0 else math.inf,
                self.ys[j1 + 1] - y if j1 < size_j - 1 else math.inf,
            )
            ii, jj = np.nonzero(self.passable[i0 : i1 + 1, j0 : j1 + 1])  # in index order
            if len(ii):
                d = np.hypot(self.xs[i0 + ii] - x, self.ys[j0 + jj] - y)
                best = int(np.argmin(d))
                if d[best] < outside:
                    return int((i0 + ii[best]) * size_j + j0 + jj[best])
            half *= 2

    def xy(self, node: int) -> XY:
        """Return the centre of a node's cell, m."""
        return self._centres[node]

    def search(self, source: int) -> tuple[Costs, Tree]:
        """Return the costs from ``source`` to every node (inf where not reached) and each
        node's predecessor on its cheapest path (negative for none): SciPy's ``dijkstra``
        of :attr:`weights` to the bit (:mod:`.shortest`)."""
        return self._searcher.whole(source)

    def way(self, start: XY, end: XY) -> tuple[XY, ...]:
        """Return the drivable way from ``start`` to ``end`` (m): through the cells of the
        cheapest path between their nearest passable cells, as the tour's legs go; the
        straight line when no drivable path joins them. The search stops at the end's
        cell."""
        source, target = self.node(start), self.node(end)
        found, nodes = self._searcher.nearest(source, np.array([target], dtype=np.int64))
        if found < 0:
            return (start, end)
        return self._through(start, end, nodes)

    def leg(self, start: tuple[str, XY], end: tuple[str, XY], nodes: Sequence[int]) -> Leg:
        """Return the leg from ``start`` to ``end`` (name, position) through the cells of
        ``nodes``, its length measured along them, m."""
        points = self._through(start[1], end[1], nodes)
        length = sum(map(math.dist, points[:-1], points[1:]))
        return Leg(start[0], end[0], points, length)

    def _through(self, start: XY, end: XY, nodes: Sequence[int]) -> tuple[XY, ...]:
        """Return the points from ``start`` through the cells of ``nodes`` to ``end``, m."""
        return (start, *map(self._centres.__getitem__, nodes), end)

    def tour(self, lander: XY, sites: Sequence[tuple[str, XY]], capacity: int) -> list[Leg]:
        """Return the legs of a greedy tour visiting every site, refilling at the lander.

        One search from the lander, over the whole graph, serves every leg to or from it.
        From a site the search stops at the cheapest remaining site (:mod:`.shortest`: the
        vertices nearer than it are all it settles), the first of equals in ``sites``.
        """
        names = [name for name, _ in sites]
        targets = np.array([self.node(xy) for _, xy in sites], dtype=np.int64)
        home = self.node(lander)
        from_lander, tree_array = self.search(home)
        lander_tree = tree_array.tolist()  # walked for every leg to or from the lander
        left = np.ones(len(sites), dtype=bool)
        legs: list[Leg] = []
        at_lander = ("lander", lander)
        here, here_node = at_lander, home
        carried = capacity
        for _ in range(len(sites)):
            if carried == 0:
                back = tree_path(lander_tree, here_node)[::-1]
                legs.append(self.leg(here, at_lander, back))
                here, here_node, carried = at_lander, home, capacity
            remaining = np.flatnonzero(left)
            if here is at_lander:
                found, path = _cheapest(from_lander, lander_tree, targets[remaining])
            else:
                found, path = self._searcher.nearest(here_node, targets[remaining])
            if found < 0:
                raise PlanningError(
                    f"receiver {names[remaining[0]]}: no drivable path from {here[0]}"
                )
            k = int(remaining[found])
            left[k] = False
            legs.append(self.leg(here, sites[k], path))
            here, here_node = sites[k], int(targets[k])
            carried -= 1
        return legs


def _cheapest(costs: Costs, tree: list[int], targets: Nodes) -> tuple[int, list[int]]:
    """Return the index in ``targets`` of the first as cheap by ``costs`` as any (−1 if none
    is reached) and the nodes of its path along ``tree`` (a search's predecessors)."""
    reached = costs[targets]
    if not np.isfinite(reached).any():
        return -1, []
    found = int(np.argmin(reached))
    return found, tree_path(tree, int(targets[found]))


def tree_path(predecessors: Tree | list[int], node: int) -> list[int]:
    """Return the nodes from a search's source to ``node`` along its predecessors."""
    path = [node]
    append = path.append
    previous = predecessors[node]
    while previous >= 0:
        append(previous)
        previous = predecessors[previous]
    return path[::-1]
