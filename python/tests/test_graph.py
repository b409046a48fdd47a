"""Loading graphs in every format, and the closure engine kept with a Graph: a
contraction hierarchy attached once serves every later solve, with the same answers."""

import pickle
import shutil

import pytest

import copath
from conftest import SCENARIOS, TSPLIB


def test_a_hierarchy_is_built_cached_reused_and_gives_the_same_answers(tmp_path):
    path = tmp_path / "g2.json"
    shutil.copy(SCENARIOS / "g2.json", path)
    plain = copath.Graph.load(path, closure="dijkstra")
    assert not plain.has_hierarchy
    ch = copath.Graph.load(path, closure="ch")
    assert ch.has_hierarchy and ch.fingerprint == plain.fingerprint
    cache = tmp_path / ".copath-cache" / f"ch-{ch.fingerprint:016x}.bin"
    assert cache.is_file()
    # `auto` finds the cache; `build_hierarchy` on a graph that has one keeps it.
    auto = copath.Graph.load(path)
    assert auto.has_hierarchy and auto.build_hierarchy() == "attached"
    assert copath.Graph.load(path, closure="dijkstra").build_hierarchy(cache) == "loaded"
    for s, t, m in [(0, 5, [3, 7, 9, 12]), (1, 20, [2, 4, 6, 8, 10, 14, 16]), (22, 22, list(range(1, 22, 2)))]:
        a = copath.solve(plain, s, t, m, strategy="bnb", time_limit=30)
        b = copath.solve(ch, s, t, m, strategy="bnb", time_limit=30)
        assert (a.status, a.cost, a.order) == (b.status, b.cost, b.order)
        assert b.path[0] == s and b.path[-1] == t


def test_every_format_loads(tmp_path):
    tsp = copath.Graph.load(TSPLIB / "burma14.tsp")
    assert tsp.num_nodes == 14 and not tsp.directed
    gr = tmp_path / "tiny.gr"
    gr.write_text("p sp 3 2\na 1 2 5\na 2 3 7\n")
    g = copath.Graph.load(gr)
    assert g.directed and g.num_nodes == 3 and g.edges() == [(0, 1, 5.0), (1, 2, 7.0)]
    assert copath.solve(g, 0, 2, time_limit=5).cost == 12.0
    csv = tmp_path / "roads.csv"
    csv.write_text("source,target,cost\ndepot,a,2\na,b,3\n")
    c = copath.Graph.load(csv)
    assert copath.solve(c, "name:depot", "name:b", time_limit=5).cost == 5.0
    assert repr(c).startswith("Graph(num_nodes=3, num_edges=2")


REPO_OSM = SCENARIOS.parent / "data" / "osm" / "test.osm.pbf"


def test_a_loaded_graph_is_named_by_the_files_own_ids(tmp_path):
    """A CSV graph by its CSV ids (any strings; an int is the same digits), an
    extract by its OSM ids: as arguments, in constraints, events and reports."""
    csv = tmp_path / "ring.csv"
    csv.write_text("from,to,cost\n300,100,1\n100,200,1\n200,400,1\n400,300,1\n")
    g = copath.Graph.load(csv)
    assert g.nodes == ["300", "100", "200", "400"]
    r = copath.solve(g, 100, "100", [200], [{"type": "mandatory", "nodes": ["400"]}], time_limit=5)
    assert r.cost == 4.0 and r.path[0] == "100" and r.path[-1] == "100"
    assert set(r.order) == {"200", "400"}
    # The node numbered 0 is CSV id 300; 0 is no CSV id.
    with pytest.raises(copath.InputError, match="no node has CSV id `0`"):
        copath.solve(g, 0, 100, time_limit=5)
    with pytest.raises(copath.InputError, match=r"constraints\[0\]\.nodes\[0\]"):
        copath.solve(g, 100, 100, [], [{"type": "forbidden-nodes", "nodes": ["999"]}], time_limit=5)
    m = copath.Mission(g, "100", "100", ["200"], time_limit=5)
    plan = m.event({"type": "add", "nodes": [400]}, {"type": "block", "edges": [["300", 100]]})
    assert plan.status == "optimal" and set(m.state["remaining"]) == {"200", "400"}
    assert "300" not in plan.path
    # Pickled, the graph keeps its ids (as caller's ids).
    again = pickle.loads(pickle.dumps(copath.Instance(g, "100", "100", ["200"], [{"type": "mandatory", "nodes": [400]}])))
    assert again.graph.nodes == g.nodes and again.solve(time_limit=5).path == r.path

    osm = copath.Graph.load(REPO_OSM)
    ids = osm.nodes
    assert all(isinstance(u, int) for u in ids) and len(set(ids)) == osm.num_nodes
    s, d = ids[0], ids[40]
    r = copath.solve(osm, s, d, [ids[10]], time_limit=20)
    assert r.status == "optimal" and r.path[0] == s and r.path[-1] == d and r.order == [ids[10]]
    assert r.to_dict()["osm_ids"] == r.path
    off = next(u for u in ids if u not in r.path)
    by_ref = copath.solve(osm, f"osm:{s}", str(d), [ids[10]], [{"type": "forbidden-nodes", "nodes": [f"osm:{off}"]}], time_limit=20)
    assert (by_ref.cost, by_ref.path) == (r.cost, r.path)
    with pytest.raises(copath.InputError, match="no node has OSM id 0"):
        copath.solve(osm, 0, d, time_limit=5)
