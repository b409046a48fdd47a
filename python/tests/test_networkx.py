"""Graphs from networkx and edge lists keep the caller's node ids: in arguments, in
reports, through pickling and back to networkx."""

import itertools
import math
import pickle
import random

import networkx as nx
import pytest

import copath


def town(seed: int = 7, n: int = 30) -> nx.Graph:
    """A connected random geometric graph with string node ids and Euclidean costs."""
    rnd = random.Random(seed)
    G = nx.random_geometric_graph(n, 0.35, seed=seed)
    while not nx.is_connected(G):
        a, b = rnd.sample(range(n), 2)
        G.add_edge(a, b)
    for u, v in G.edges:
        (x1, y1), (x2, y2) = G.nodes[u]["pos"], G.nodes[v]["pos"]
        G.edges[u, v]["weight"] = round(math.hypot(x1 - x2, y1 - y2) * 1000, 3)
    return nx.relabel_nodes(G, {u: f"site-{u:02d}" for u in G.nodes})


def brute_force(G: nx.Graph, s, t, mandatory) -> float:
    """The optimum by enumeration over the shortest-path closure (the oracle)."""
    d = dict(nx.all_pairs_dijkstra_path_length(G))
    best = math.inf
    for perm in itertools.permutations(mandatory):
        stops = [s, *perm, t]
        best = min(best, sum(d[a][b] for a, b in zip(stops, stops[1:])))
    return best


def walk_cost(G: nx.Graph, path) -> float:
    return sum(G.edges[a, b]["weight"] for a, b in zip(path, path[1:]))


@pytest.mark.parametrize("seed", [1, 2, 3, 4, 5])
def test_string_ids_round_trip_and_the_optimum_is_right(seed):
    G = town(seed)
    g = copath.Graph.from_networkx(G)
    assert g.num_nodes == G.number_of_nodes() and g.num_edges == G.number_of_edges()
    rnd = random.Random(seed)
    s, t, *m = rnd.sample(sorted(G.nodes), 8)
    r = copath.solve(g, s, t, m, strategy="bnb", time_limit=30)
    assert r.status == "optimal"
    assert r.path[0] == s and r.path[-1] == t
    assert all(G.has_edge(a, b) for a, b in zip(r.path, r.path[1:])), "a step is not an edge of G"
    assert sorted(r.order) == sorted(m) and set(m) <= set(r.path)
    assert r.cost == pytest.approx(walk_cost(G, r.path))
    assert r.cost == pytest.approx(brute_force(G, s, t, m))
    # Each strategy agrees, and the walk verifies.
    for strategy in ("dp", "astar-mst", "milp"):
        assert copath.solve(g, s, t, m, strategy=strategy, time_limit=30).cost == pytest.approx(r.cost)
    v = copath.verify(g, s, t, r.path, r.order, mandatory=m)
    assert v.cost == pytest.approx(r.cost) and len(v.served_at) == len(m)


def test_back_to_networkx_and_through_pickle():
    G = town(9)
    g = copath.Graph.from_networkx(G)
    H = g.to_networkx()
    assert set(H.nodes) == set(G.nodes)
    assert {frozenset(e) for e in H.edges} == {frozenset(e) for e in G.edges}
    for u, v, w in H.edges(data="weight"):
        assert w == G.edges[u, v]["weight"]
    assert copath.Graph.from_networkx(H).fingerprint == g.fingerprint
    back = pickle.loads(pickle.dumps(g))
    assert back.fingerprint == g.fingerprint and back.nodes == g.nodes
    s, t, *m = sorted(G.nodes)[:6]
    assert copath.solve(back, s, t, m, time_limit=10).to_dict()["path"] == copath.solve(g, s, t, m, time_limit=10).path
    r = copath.solve(g, s, t, m, time_limit=10)
    assert pickle.loads(pickle.dumps(r)) == r


def test_directed_graphs_with_tuple_ids_and_weight_functions():
    D = nx.DiGraph()
    cells = [(x, y) for x in range(4) for y in range(4)]
    for (x, y) in cells:
        for (dx, dy) in ((1, 0), (0, 1)):
            if (x + dx, y + dy) in cells:
                D.add_edge((x, y), (x + dx, y + dy), length=1 + x)  # one way: right and up
    g = copath.Graph.from_networkx(D, weight=lambda u, v, d: 2 * d["length"])
    assert g.directed
    r = copath.solve(g, (0, 0), (3, 3), [(2, 0), (2, 2)], time_limit=10)
    assert r.status == "optimal" and r.path[0] == (0, 0) and r.path[-1] == (3, 3)
    assert r.cost == pytest.approx(sum(2 * D.edges[a, b]["length"] for a, b in zip(r.path, r.path[1:])))
    # Backwards is impossible on one-way edges: proven infeasible.
    assert copath.solve(g, (3, 3), (0, 0), time_limit=10).status == "infeasible"


def test_edge_lists_with_coordinates_names_and_plain_ids():
    g = copath.Graph.from_edges([(0, 1, 2.0), (1, 2, 2.0), (0, 2, 5.0), (2, 3)],
                                coords=[(0, 0), (1, 0), (2, 0), (3, 0)], names=["base", None, "well", "camp"])
    assert g.nodes == [0, 1, 2, 3] and g.num_edges == 4
    r = copath.solve(g, 0, 3, [1], time_limit=10)
    assert r.path == [0, 1, 2, 3] and r.cost == 5.0
    assert r["names"] == {0: "base", 2: "well", 3: "camp"}
    # A loaded-style graph takes node references as strings too.
    assert copath.solve(g, "name:base", "@2.9,0.1", time_limit=10).path == [0, 1, 2, 3]
    # Ids that are not 0..n-1 are kept: OSM-like integers.
    h = copath.Graph.from_edges([(1001, 2002, 1.0), (2002, 3003, 1.0)], nodes=[4004])
    assert h.num_nodes == 4 and h.nodes == [1001, 2002, 3003, 4004]
    assert copath.solve(h, 1001, 3003, time_limit=10).path == [1001, 2002, 3003]
    assert copath.solve(h, 1001, 4004, time_limit=10).status == "infeasible"


def test_constraints_take_the_callers_ids():
    G = town(3)
    g = copath.Graph.from_networkx(G)
    s, t, a, b, c = sorted(G.nodes)[:5]
    free = copath.solve(g, s, t, [a, b, c], time_limit=10)
    first, second = free.order[-1], free.order[0]
    r = copath.solve(g, s, t, [a, b, c], constraints=[{"type": "precedence", "pairs": [[first, second]]}],
                     strategy="bnb", time_limit=10)
    assert r.order.index(first) < r.order.index(second) and r.cost >= free.cost
    banned = free.path[1]
    if banned not in (s, t, a, b, c):
        r = copath.solve(g, s, t, [a, b, c], constraints=[{"type": "forbidden-nodes", "nodes": [banned]}], time_limit=10)
        assert r.status in ("optimal", "infeasible") and banned not in (r.path or [])
    r = copath.solve(g, s, t, [a, b, c], constraints=[{"type": "budget", "max": free.cost / 2}], time_limit=10)
    assert r.status == "infeasible"


def test_plugins_lists_every_builtin():
    names = {(p["kind"], p["name"]) for p in copath.plugins()}
    for kind, name in [("strategy", "bnb"), ("strategy", "dp"), ("strategy", "astar-mst"), ("strategy", "milp"),
                       ("bounder", "local-search"), ("bounder", "gcn"), ("bounder", "gnn"),
                       ("constraint", "time-windows"),
                       ("constraint", "precedence")]:
        assert (kind, name) in names
    bnb = next(p for p in copath.plugins() if p["name"] == "bnb")
    assert any(o["name"] == "lower-bound" for o in bnb["options"])
    assert copath.solve_instance({"graph": {"nodes": [{"id": 0}, {"id": 1}], "edges": [{"from": 0, "to": 1, "cost": 3}]},
                                  "start": 0, "dest": 1}, strategy="bnb", options={"lower-bound": "pi"},
                                 time_limit=5).cost == 3.0


def test_the_general_model_bounds_a_networkx_graph_it_never_saw():
    """The `gnn` bounder ships with the wheel and works on any graph: its bound is a
    real order's cost, never below the proven optimum, and the beam option is read."""
    G = nx.convert_node_labels_to_integers(nx.grid_2d_graph(9, 9), label_attribute="cell")
    for u, v in G.edges:
        G.edges[u, v]["weight"] = 1.0 + ((u * 7 + v * 3) % 5)
    g = copath.Graph.from_networkx(G)
    nodes = list(G.nodes)
    mandatory = nodes[3:70:7]
    plain = copath.solve(g, nodes[0], nodes[-1], mandatory, strategy="bnb", time_limit=20)
    for options in ({}, {"beam": 4}):
        r = copath.solve(g, nodes[0], nodes[-1], mandatory, strategy="bnb", bounder="gnn",
                         options=options, time_limit=20)
        assert r.status == "optimal" and r.cost == pytest.approx(plain.cost)
        assert r.stats["upper_bound"] >= r.cost - 1e-9
    with pytest.raises(copath.CopathError, match="beam"):
        copath.solve(g, nodes[0], nodes[-1], mandatory, bounder="gnn", options={"beam": 0}, time_limit=5)
