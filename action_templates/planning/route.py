"""Ordering the sites on a traversability graph of the terrain (networkx).

The graph's nodes are the cells of a grid over the terrain (``GRAPH_STEP_M`` apart); an
8-connected edge joins two cells when neither is steeper than ``MAX_DRIVE_SLOPE_DEG`` nor on a
rock, and weighs its length times 1 + slope / 10° (climbing costs). Sites and the lander
join their nearest passable cell. The tour is greedy: from where the rover stands, the
nearest undeployed site by slope-weighted shortest-path cost; back to the lander when the
rack is empty.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import networkx as nx
import numpy as np

from ..errors import PlanningError
from ..network.layout import XY
from ..network.terrain import Terrain

GRAPH_STEP_M = 1.0
MAX_DRIVE_SLOPE_DEG = 20.0
#: The rover's base keeps this far from a rock's edge where it stops to work, m.
BASE_ROCK_CLEARANCE_M = 0.5
#: And this far inside the terrain's edge, m.
BASE_EDGE_MARGIN_M = 0.5


def can_stand(terrain: Terrain, x: float, y: float) -> bool:
    """Return whether the rover's base may stop at (x, y): on the terrain, drivable, clear
    of rocks."""
    return (
        terrain.spec.contains((x, y), BASE_EDGE_MARGIN_M)
        and float(terrain.slope_deg(x, y)) <= MAX_DRIVE_SLOPE_DEG
        and float(terrain.rock_clearance_m(x, y)) > BASE_ROCK_CLEARANCE_M
    )


@dataclass(frozen=True)
class Leg:
    """One drive: from a place to another along a path (m)."""

    start: str
    end: str
    path: tuple[XY, ...]
    length_m: float


class TraversabilityGraph:
    """Shortest drivable paths between points of the terrain."""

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
        passable = (slope <= MAX_DRIVE_SLOPE_DEG) & (terrain.rock_clearance_m(gx, gy) > 0.3)
        self.xs, self.ys, self.passable = xs, ys, passable
        graph = nx.Graph()
        for i in range(len(xs)):
            for j in range(len(ys)):
                if not passable[i, j]:
                    continue
                for di, dj in ((1, 0), (0, 1), (1, 1), (1, -1)):
                    a, b = i + di, j + dj
                    if 0 <= a < len(xs) and 0 <= b < len(ys) and passable[a, b]:
                        length = step_m * math.hypot(di, dj)
                        climb = 1.0 + max(slope[i, j], slope[a, b]) / 10.0
                        graph.add_edge((i, j), (a, b), weight=length * climb, length=length)
        self.graph = graph

    def node(self, point: XY) -> tuple[int, int]:
        """Return the passable cell nearest to ``point``."""
        cells = np.argwhere(self.passable)
        if not len(cells):
            raise PlanningError("the terrain has no drivable cell")
        d = np.hypot(self.xs[cells[:, 0]] - point[0], self.ys[cells[:, 1]] - point[1])
        i, j = cells[int(np.argmin(d))]
        return int(i), int(j)

    def path(self, start: XY, end: XY) -> tuple[tuple[XY, ...], float]:
        """Return the drivable path between two points and its length, m."""
        a, b = self.node(start), self.node(end)
        try:
            cells = nx.shortest_path(self.graph, a, b, weight="weight")
        except (nx.NetworkXNoPath, nx.NodeNotFound):
            raise PlanningError(
                f"no drivable path from ({start[0]:.1f}, {start[1]:.1f}) to "
                f"({end[0]:.1f}, {end[1]:.1f}) m"
            ) from None
        points = [start, *((float(self.xs[i]), float(self.ys[j])) for i, j in cells), end]
        length = sum(math.dist(p, q) for p, q in itertools.pairwise(points))
        return tuple(points), length

    def tour(self, lander: XY, sites: Sequence[tuple[str, XY]], capacity: int) -> list[Leg]:
        """Return the legs of a greedy tour visiting every site, refilling at the lander.

        From each stop one Dijkstra search reaches every cell; the next site is the nearest
        remaining one by that (slope-weighted) cost, so a tour of N sites costs N searches.
        """
        nodes = {name: self.node(xy) for name, xy in sites}
        legs: list[Leg] = []
        here_name, here = "lander", lander
        left = dict(sites)
        carried = capacity
        while left:
            if carried == 0:
                points, length = self.path(here, lander)
                legs.append(Leg(here_name, "lander", points, length))
                here_name, here, carried = "lander", lander, capacity
            costs, routes = nx.single_source_dijkstra(self.graph, self.node(here), weight="weight")
            reachable = [name for name in left if nodes[name] in costs]
            if not reachable:
                name = next(iter(left))
                raise PlanningError(f"receiver {name}: no drivable path from {here_name}")
            name = min(reachable, key=lambda n: costs[nodes[n]])
            xy = left.pop(name)
            cells = routes[nodes[name]]
            points = [here, *((float(self.xs[i]), float(self.ys[j])) for i, j in cells), xy]
            length = sum(math.dist(p, q) for p, q in itertools.pairwise(points))
            legs.append(Leg(here_name, name, tuple(points), length))
            here_name, here = name, xy
            carried -= 1
        return legs
