"""Loading graphs in every format, and the closure engine kept with a Graph: a
contraction hierarchy attached once serves every later solve, with the same answers."""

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
