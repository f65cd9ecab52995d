"""The tour against a reference: the same greedy tour by networkx's Dijkstra on the same grid."""

from __future__ import annotations

import itertools
import math

import networkx as nx
import numpy as np
import pytest
from scipy.sparse import csr_array
from scipy.sparse.csgraph import dijkstra

from action_templates.errors import PlanningError
from action_templates.network.layout import TerrainSpec
from action_templates.network.terrain import Terrain
from action_templates.planning.route import (
    BASE_ROCK_CLEARANCE_M,
    MAX_DRIVE_SLOPE_DEG,
    TraversabilityGraph,
    _clear_cells,
    tree_path,
)
from action_templates.planning.shortest import Searcher


def reference_graph(terrain: Terrain) -> tuple[nx.Graph, np.ndarray, np.ndarray, np.ndarray]:
    """Return the 1 m grid's 8-connected drivable graph built cell by cell, its cells' x, y
    (m) and which are passable."""
    spec = terrain.spec
    xs = np.arange(spec.center[0] - spec.size_m[0] / 2 + 0.5, spec.center[0] + spec.size_m[0] / 2)
    ys = np.arange(spec.center[1] - spec.size_m[1] / 2 + 0.5, spec.center[1] + spec.size_m[1] / 2)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    slope = terrain.slope_deg(gx, gy)
    clear = terrain.rock_clearance_m(gx, gy) > BASE_ROCK_CLEARANCE_M
    passable = (slope <= MAX_DRIVE_SLOPE_DEG) & clear
    graph = nx.Graph()
    for i, j in itertools.product(range(len(xs)), range(len(ys))):
        for a, b in ((i + 1, j), (i, j + 1), (i + 1, j + 1), (i + 1, j - 1)):
            if 0 <= a < len(xs) and 0 <= b < len(ys) and passable[i, j] and passable[a, b]:
                climb = 1.0 + max(slope[i, j], slope[a, b]) / 10.0
                graph.add_edge((i, j), (a, b), weight=math.hypot(a - i, b - j) * climb)
    return graph, xs, ys, passable


def reference_tour(terrain, lander, sites, capacity):
    """Return the greedy tour as (start, end, cost) by a full Dijkstra search from every
    stop: the nearest remaining site by cost (the first listed among equals), the lander
    when the rack is empty."""
    graph, xs, ys, passable = reference_graph(terrain)
    cells = [c for c in zip(*np.nonzero(passable), strict=True) if c in graph]

    def node(xy):
        return min(cells, key=lambda c: math.hypot(xs[c[0]] - xy[0], ys[c[1]] - xy[1]))

    nodes = {name: node(xy) for name, xy in sites}
    nodes["lander"] = node(lander)
    legs, here, left, carried = [], "lander", [name for name, _ in sites], capacity
    while left:
        if carried == 0:
            legs.append(
                (here, "lander", nx.dijkstra_path_length(graph, nodes[here], nodes["lander"]))
            )
            here, carried = "lander", capacity
        costs = nx.single_source_dijkstra_path_length(graph, nodes[here])
        name = min((n for n in left if nodes[n] in costs), key=lambda n: costs[nodes[n]])
        legs.append((here, name, costs[nodes[name]]))
        left.remove(name)
        here, carried = name, carried - 1
    return legs


def path_cost(graph: TraversabilityGraph, path) -> float:
    """Return a leg's cost along its cells (its first and last points are off the grid)."""
    nodes = [graph.node(p) for p in path[1:-1]]
    return sum(float(graph.weights[a, b]) for a, b in itertools.pairwise(nodes))


@pytest.fixture(scope="module")
def terrain() -> Terrain:
    """Craters and rocks: the greedy order is not the sites' order, and detours are long."""
    spec = TerrainSpec((60.0, 40.0), (0.0, 0.0), 0.25, 0.02, 6, 40)
    return Terrain(spec, 7, [(0.0, 0.0)])


def test_the_tour_matches_a_full_dijkstra_search_from_every_stop(terrain):
    rng = np.random.default_rng(3)
    graph = TraversabilityGraph(terrain)
    sites = []
    while len(sites) < 25:
        xy = (float(rng.uniform(-28, 28)), float(rng.uniform(-18, 18)))
        if graph.passable[graph.node(xy) // len(graph.ys), graph.node(xy) % len(graph.ys)]:
            sites.append((f"S{len(sites)}", xy))
    legs = graph.tour((0.0, 0.0), sites, 3)
    expected = reference_tour(terrain, (0.0, 0.0), sites, 3)
    assert [(leg.start, leg.end) for leg in legs] == [(a, b) for a, b, _ in expected]
    for leg, (_, _, cost) in zip(legs, expected, strict=True):
        assert path_cost(graph, leg.path) == pytest.approx(cost, rel=1e-12)
        where = dict(sites) | {"lander": (0.0, 0.0)}
        assert leg.path[0] == where[leg.start] and leg.path[-1] == where[leg.end]
        steps = [math.dist(p, q) for p, q in itertools.pairwise(leg.path[1:-1])]
        assert all(s == pytest.approx(1.0) or s == pytest.approx(math.sqrt(2)) for s in steps)
        assert leg.length_m == pytest.approx(
            sum(math.dist(p, q) for p, q in itertools.pairwise(leg.path))
        )
    assert sum(leg.end == "lander" for leg in legs) == 8  # 25 sites, 3 a load


def test_a_site_walled_off_has_no_path(terrain):
    rocks = [
        {"center": [10.0 + 3.0 * math.cos(a), 3.0 * math.sin(a)], "radius_m": 0.6}
        for a in np.radians(np.arange(0, 360, 10))
    ]
    spec = TerrainSpec((30.0, 20.0), (5.0, 0.0), 0.25, 0.0, 0, tuple(rocks))
    graph = TraversabilityGraph(Terrain(spec, 1))
    with pytest.raises(PlanningError, match="receiver inside: no drivable path from near"):
        graph.tour((0.0, 0.0), [("near", (3.0, 0.0)), ("inside", (10.0, 0.0))], 4)


@pytest.fixture(scope="module")
def walled() -> Terrain:
    """A wall of rocks at x = 10 m, open north of y = 12 m."""
    wall = [{"center": [10.0, y], "radius_m": 0.4} for y in np.arange(-20.0, 12.0, 0.5)]
    return Terrain(TerrainSpec((60.0, 40.0), (0.0, 0.0), 0.25, 0.0, 0, tuple(wall)), 1)


def test_a_site_across_a_wall_comes_after_a_farther_one_on_this_side(walled):
    """B is 4 m from A as the crow flies and over 20 m by road, so C (7 m from A) comes
    first, and from each of A and C the search must reach far beyond the straight distance
    to find B."""
    terrain = walled
    sites = [("B", (12.0, 0.0)), ("C", (8.0, 7.0)), ("A", (8.0, 0.0))]
    legs = TraversabilityGraph(terrain).tour((0.0, 0.0), sites, 4)
    assert [leg.end for leg in legs] == ["A", "C", "B"]
    assert legs[-1].length_m > 20.0  # C to B: 8.1 m straight
    expected = reference_tour(terrain, (0.0, 0.0), sites, 4)
    assert [(leg.start, leg.end) for leg in legs] == [(a, b) for a, b, _ in expected]


@pytest.mark.parametrize("name", ["terrain", "walled"])
def test_a_point_joins_its_nearest_passable_cell_the_first_of_equals(name, request):
    graph = TraversabilityGraph(request.getfixturevalue(name))
    cells = np.flatnonzero(graph.passable)
    i, j = np.divmod(cells, len(graph.ys))
    rng = np.random.default_rng(5)
    # Off the grid too, on cell corners (four cells equally near) and on the wall, whose
    # nearest passable cells lie on both sides of it.
    points = [(float(x), float(y)) for x, y in rng.uniform(-40, 40, size=(300, 2))]
    points += [(float(x), float(y)) for x, y in rng.integers(-31, 31, size=(100, 2))]
    points += [(10.0 + float(dx), float(y)) for dx, y in rng.uniform(-1, 1, (100, 2)) * (1, 20)]
    for x, y in points:
        expected = cells[np.argmin(np.hypot(graph.xs[i] - x, graph.ys[j] - y))]
        assert graph.node((x, y)) == expected, (x, y)


def test_one_point_heights_slopes_and_clearances_are_the_arrays_to_the_bit(terrain):
    """The planner's checks at single points give exactly what the array functions give."""
    rng = np.random.default_rng(11)
    for x, y in rng.uniform(-35, 35, size=(2000, 2)):
        x, y = float(x), float(y)
        assert terrain.height_at(x, y) == float(terrain.height(x, y))
        assert terrain.slope_at(x, y) == float(terrain.slope_deg(x, y))
        assert terrain.clearance_at(x, y) == float(terrain.rock_clearance_m(x, y))
    bare = Terrain(TerrainSpec((10.0, 10.0), (0.0, 0.0), 0.25, 0.0, 0, 0), 1)
    assert bare.clearance_at(1.0, 2.0) == math.inf == float(bare.rock_clearance_m(1.0, 2.0))


@pytest.fixture(scope="module")
def ring() -> TraversabilityGraph:
    """The graph of a terrain with a closed ring of rocks 3 m about the origin."""
    shut = [{"center": [3.0 * math.cos(a), 3.0 * math.sin(a)], "radius_m": 0.6} for a in
            np.radians(np.arange(0, 360, 10))]  # fmt: skip
    return TraversabilityGraph(Terrain(TerrainSpec((30.0, 20.0), (0.0, 0.0), 0.25, 0.0, 0,
                                                   tuple(shut)), 1))  # fmt: skip


@pytest.fixture(scope="module")
def flat() -> Terrain:
    """Level ground: equal paths everywhere."""
    return Terrain(TerrainSpec((60.0, 40.0), (0.0, 0.0), 0.25, 0.0, 0, 0), 7, [(0.0, 0.0)])


def test_a_drives_way_goes_round_the_wall_by_the_cheapest_cells(walled, ring):
    """The way a drive follows from A to B, 4 m apart across the wall: round its open end
    (the search grown past its first bound), cell to cell, as cheap as networkx's path; the
    straight line where nothing joins them."""
    graph = TraversabilityGraph(walled)
    start, end = (8.0, 0.0), (12.0, 0.0)
    way = graph.way(start, end)
    assert way[0] == start and way[-1] == end
    assert max(y for _, y in way) >= 12.0  # round the wall's open end
    reference, xs, ys, _ = reference_graph(walled)

    def cell(p):
        return (int(np.argmin(np.abs(xs - p[0]))), int(np.argmin(np.abs(ys - p[1]))))

    cost = nx.dijkstra_path_length(reference, cell(graph.xy(graph.node(start))), cell(end))
    assert path_cost(graph, way) == pytest.approx(cost, rel=1e-12)
    assert ring.way((0.0, 0.0), (10.0, 0.0)) == ((0.0, 0.0), (10.0, 0.0))


def test_the_compiled_search_is_scipys_to_the_bit(terrain, flat):
    """The whole search gives the costs and predecessors of SciPy's ``dijkstra``, the choices
    between equal costs too (a flat terrain is full of them)."""
    for ground in (terrain, flat):
        graph = TraversabilityGraph(ground)
        for point in [(0.0, 0.0), (-28.0, 18.0), (12.3, -4.1)]:
            source = graph.node(point)
            costs, tree = graph.search(source)
            whole, whole_tree = dijkstra(graph.weights, indices=source, return_predecessors=True)
            assert np.isfinite(costs).sum() > 1000
            assert np.array_equal(costs, whole) and np.array_equal(tree, whole_tree)
            assert tree.dtype == whole_tree.dtype


def test_ties_are_broken_as_scipys_on_a_graph_full_of_them():
    """Edges of costs 1 and 2 between random vertices: many paths cost the same, and which
    vertex of equal cost is settled first decides predecessors (settled lowest first, they
    differ). The whole search and the stopped one are SciPy's to the bit."""
    rng = np.random.default_rng(3)
    n = 400
    rows, cols = rng.integers(0, n, 3000), rng.integers(0, n, 3000)
    keep = rows != cols
    graph = csr_array(
        (rng.integers(1, 3, keep.sum()).astype(float), (rows[keep], cols[keep])), shape=(n, n)
    )
    search = Searcher(graph.indptr.astype(np.int32), graph.indices.astype(np.int32), graph.data)
    for source in range(0, n, 7):
        whole, tree = dijkstra(graph, indices=source, return_predecessors=True)
        costs, predecessors = search.whole(source)
        assert np.array_equal(costs, whole) and np.array_equal(predecessors, tree)
        targets = rng.integers(0, n, 6)
        best = int(np.argmin(whole[targets]))
        assert search.nearest(source, targets) == (best, tree_path(tree, int(targets[best])))


def searcher(graph: TraversabilityGraph) -> Searcher:
    """Return a searcher of ``graph``'s edges."""
    return Searcher(graph.weights.indptr, graph.weights.indices, graph.weights.data)


def test_the_search_stopped_at_the_nearest_target_is_the_whole_searchs(terrain, flat, ring):
    """Stopped at the first of several targets it settles, the search picks the first of
    the cheapest by SciPy's whole search and its path to the bit (rough and flat ground,
    where equal paths abound; a target listed twice); equal targets: the first listed; none
    reached: −1."""
    rng = np.random.default_rng(5)
    for ground in (terrain, flat):
        graph = TraversabilityGraph(ground)
        search = searcher(graph)
        open_cells = np.flatnonzero(graph.passable.ravel())
        for _ in range(40):
            source = int(rng.choice(open_cells))
            whole, tree = dijkstra(graph.weights, indices=source, return_predecessors=True)
            targets = rng.choice(open_cells, size=int(rng.integers(1, 12))).astype(np.int64)
            targets = np.concatenate([targets, targets[:1]])
            best = int(np.argmin(whole[targets]))
            assert search.nearest(source, targets) == (best, tree_path(tree, int(targets[best])))
    columns = graph.passable.shape[1]
    source = graph.node((0.0, 0.0))
    west, east = source - 3 * columns, source + 3 * columns  # 3 m either side, as cheap
    assert search.nearest(source, np.array([west, east]))[0] == 0
    assert search.nearest(source, np.array([east, west])) == (
        0,
        [source + k * columns for k in range(4)],
    )
    inside, outside = ring.node((0.0, 0.0)), ring.node((10.0, 0.0))
    assert searcher(ring).nearest(inside, np.array([outside, outside])) == (-1, [])


def test_the_cells_clear_of_rocks_are_the_whole_grids_to_the_bit(terrain):
    """Each rock tested only on the cells near it: the same cells as every rock on all."""
    graph = TraversabilityGraph(terrain)
    gx, gy = np.meshgrid(graph.xs, graph.ys, indexing="ij")
    whole = terrain.rock_clearance_m(gx, gy) > BASE_ROCK_CLEARANCE_M
    assert (~whole).sum() > 10
    assert np.array_equal(_clear_cells(terrain, graph.xs, graph.ys), whole)
