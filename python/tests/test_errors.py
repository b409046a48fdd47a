"""Every error reaches Python as a copath exception with the library's message: the
input's fault is InputError, what a strategy cannot take Unsupported, both
CopathError; nothing panics across the boundary."""

import json

import pytest

import copath
from conftest import SCENARIOS, TSPLIB


@pytest.fixture(scope="module")
def g1():
    return copath.Graph.load(SCENARIOS / "g1.json")


@pytest.fixture(scope="module")
def named():
    return copath.Graph.from_edges([("a", "b", 1), ("b", "c", 2), ("c", "a", 2)])


def test_the_hierarchy_of_exceptions():
    assert issubclass(copath.InputError, copath.CopathError)
    assert issubclass(copath.Unsupported, copath.CopathError)
    assert issubclass(copath.CopathError, Exception)
    assert not issubclass(copath.InputError, copath.Unsupported)
    assert copath.CopathError.__module__ == "copath"


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda g, n: copath.solve(g, 0, 99, time_limit=5), "invalid dest: node 99 is out of range (the graph has 15 nodes, ids 0..14)"),
        (lambda g, n: copath.solve(g, -1, 3, time_limit=5), "invalid start: node -1 is out of range"),
        (lambda g, n: copath.solve(g, 0, 3, [2.5], time_limit=5), "invalid mandatory[0]: 2.5 is not a node id"),
        (lambda g, n: copath.solve(g, "name:nowhere", 3, time_limit=5), "no node is named `nowhere`"),
        (lambda g, n: copath.solve(g, "osm:12", 3, time_limit=5), "this graph has no OSM ids"),
        (lambda g, n: copath.solve(n, "a", "z", time_limit=5), "invalid dest: node 'z' is not in the graph"),
        (lambda g, n: copath.solve(n, "a", ["b"], time_limit=5), "is not a node id (unhashable)"),
        (lambda g, n: copath.solve(g, 0, 3, strategy="fastest", time_limit=5), "unknown strategy `fastest` (known: "),
        (lambda g, n: copath.solve(g, 0, 3, bounder="oracle", time_limit=5), "unknown bounder `oracle` (known: "),
        (lambda g, n: copath.solve(g, 0, 3, strategy=3, time_limit=5), "is not a registry name"),
        (lambda g, n: copath.solve(g, 0, 3, options={"memroy": 5}, time_limit=5), "unknown option `memroy`"),
        (lambda g, n: copath.solve(g, 0, 3, strategy="dp", options={"memory": "lots"}, time_limit=5), "option `memory` of strategy dp"),
        (lambda g, n: copath.solve(g, 0, 3, strategy="bnb", options={"lower-bound": "magic"}, time_limit=5), "lower-bound"),
        (lambda g, n: copath.solve(g, 0, 3, constraints=[{"type": "teleport"}], time_limit=5), "unknown constraint type `teleport`"),
        (lambda g, n: copath.solve(g, 0, 3, constraints=[{"type": "budget", "max": "x"}], time_limit=5), "constraints[0].max"),
        (lambda g, n: copath.solve(g, 0, 3, constraints=[{"type": "mandatory", "nodes": [40]}], time_limit=5), "constraints[0]"),
        (lambda g, n: copath.solve(g, 0, 3, constraints=[{"type": "mandatory", "nodes": [1], "extra": 1}], time_limit=5), "unknown field"),
        (lambda g, n: copath.solve(g, 0, 3, constraints={"type": "budget"}, time_limit=5), "invalid constraints"),
        (lambda g, n: copath.solve(g, 0, 3, constraints=["budget"], time_limit=5), "invalid constraints[0]"),
        (lambda g, n: copath.solve(g, 0, 3, mandatory="12", time_limit=5), "invalid mandatory"),
        (lambda g, n: copath.solve(g, 0, 3, time_limit=-1), "invalid time_limit"),
        (lambda g, n: copath.solve(g, 0, 3, time_limit="soon"), "invalid time_limit"),
        (lambda g, n: copath.solve(g, 0, 3, time_limit=float("inf")), "invalid time_limit"),
        (lambda g, n: copath.solve(g, 0, 3, node_limit=-5, time_limit=5), "invalid node_limit"),
        (lambda g, n: copath.solve("g1.json", 0, 3, time_limit=5), "is not a copath.Graph"),
        (lambda g, n: copath.Graph.from_edges([(0, 1, -2.0)]), "cost -2 is negative"),
        (lambda g, n: copath.Graph.from_edges([(0, 1, float("nan"))]), "cost is NaN"),
        (lambda g, n: copath.Graph.from_edges([(0, 1, "far")]), "is not a number"),
        (lambda g, n: copath.Graph.from_edges([(0,)]), "is not (u, v) or (u, v, cost)"),
        (lambda g, n: copath.Graph.from_edges([([0], 1, 1.0)]), "must be hashable"),
        (lambda g, n: copath.Graph.from_edges([(0, 1)], coords={0: (0, 0)}), "node 1 has none"),
        (lambda g, n: copath.Graph.from_edges([(0, 1)], names=["x"]), "1 entries for 2 nodes"),
        (lambda g, n: copath.Graph.load("/nonexistent/graph.json"), "cannot read /nonexistent/graph.json"),
        (lambda g, n: copath.Graph.load(SCENARIOS / "g1.json", closure="magic"), "invalid closure"),
        (lambda g, n: copath.solve_instance("/nonexistent/i.json", time_limit=5), "cannot read /nonexistent/i.json"),
        (lambda g, n: copath.solve_instance(SCENARIOS / "README.md", time_limit=5), "README.md"),
        (lambda g, n: copath.solve_instance({"start": 0, "dest": 1}, time_limit=5), "missing: give `graph` or `graph_file`"),
        (lambda g, n: copath.solve_instance(42, time_limit=5), "is not a path, dict or copath.Instance"),
        (lambda g, n: copath.verify(g, 0, 14, [0, 14]), "the solution does not verify"),
        (lambda g, n: copath.verify(g, 0, 14, [0, 1, 14], mandatory=[3]), "the solution does not verify"),
        (lambda g, n: copath.verify(n, "a", "c", ["a", "q", "c"]), "invalid path[1]"),
    ],
)
def test_input_errors_carry_the_message(g1, named, call, message):
    with pytest.raises(copath.InputError) as e:
        call(g1, named)
    assert message in str(e.value)


def test_a_bad_file_names_the_file_and_line(tmp_path):
    bad = tmp_path / "broken.json"
    bad.write_text('{"start": 0, "dest": 1, "graph": {"nodes": [{"id": 0}], "edges": [}}')
    with pytest.raises(copath.InputError, match="broken.json"):
        copath.solve_instance(bad, time_limit=5)
    csv = tmp_path / "roads.csv"
    csv.write_text("source,target,cost\na,b,1\n")
    with pytest.raises(copath.InputError, match="has no start or destination"):
        copath.solve_instance(csv, time_limit=5)
    # As a graph it loads, and CSV ids are node names.
    g = copath.Graph.load(csv)
    assert copath.solve(g, "name:a", "name:b", time_limit=5).cost == 1.0


def test_unsupported_names_the_strategy_and_the_constraint(g1):
    windows = [{"type": "time-windows", "windows": [{"node": 3, "open": 0, "close": 1e9}]}]
    with pytest.raises(copath.Unsupported, match="strategy `astar-mst` does not support constraint `time-windows`"):
        copath.solve(g1, 0, 14, [3, 4], windows, strategy="astar-mst", time_limit=5)
    # The same instance is fine for a strategy that honours resources.
    assert copath.solve(g1, 0, 14, [3, 4], windows, strategy="dp", time_limit=5).status == "optimal"
    with pytest.raises(copath.Unsupported, match="over the memory budget"):
        copath.solve_instance(TSPLIB / "ch150.tsp", strategy="dp", time_limit=5)


def test_a_limit_is_a_status_not_an_error(g1):
    r = copath.solve_instance(TSPLIB / "kroA100.tsp", strategy="bnb", time_limit=0.3)
    assert r.status in ("feasible", "unknown") and r.stats["stop_reason"] == "time-limit"
    r = copath.solve(g1, 0, 14, list(range(1, 14)), strategy="bnb", node_limit=3, time_limit=5)
    assert r.stats["stop_reason"] == "node-limit"


def test_mission_events_are_checked_and_atomic(named):
    m = copath.Mission(named, "a", "a", ["b", "c"], time_limit=5)
    before = m.state
    with pytest.raises(copath.InputError, match="events"):
        m.event({"type": "block", "edges": [["a", "b"]]}, {"type": "teleport"})
    assert m.state == before
    with pytest.raises(copath.InputError, match="not in the graph"):
        m.event({"type": "advance", "to": "nowhere"})
    with pytest.raises(copath.InputError, match="not an event object"):
        m.event(42)
    # The library's messages name nodes in the caller's ids.
    with pytest.raises(copath.InputError, match="invalid events\\[0\\].nodes: node 'a' is not a remaining task"):
        m.event({"type": "remove", "nodes": ["a"]})


def test_an_instance_from_json_keeps_its_messages():
    text = {"graph": {"nodes": [{"id": 0}, {"id": 1}], "edges": [{"from": 0, "to": 1, "cost": -1}]}, "start": 0, "dest": 1}
    with pytest.raises(copath.InputError, match="negative"):
        copath.solve_instance(text, time_limit=5)
    with pytest.raises(copath.InputError, match="not JSON-serialisable"):
        copath.solve_instance({"start": object()}, time_limit=5)
    json.dumps(text)


def test_batches_check_their_input_before_anything_runs(g1):
    import copath.distributed as dist

    for bad, message in [
        (lambda: dist.solve_many([42]), "instances[0]: invalid instance: int"),
        (lambda: dist.solve_many([(g1, 0, 99, [1])]), "instances[0]: invalid dest: node 99 is out of range"),
        (lambda: dist.solve_many("a.json"), "give a list"),
        (lambda: dist.solve_many([], chunk_size=0), "invalid chunk_size"),
        (lambda: dist.solve_many([], max_retries=-1), "invalid max_retries"),
        (lambda: dist.solve_many([], strategy=None), "is not a registry name"),
        (lambda: dist.solve_many([], time_limit="1 h"), "invalid time_limit"),
        (lambda: dist.bench([], solvers=["dp:pi"]), "dp takes no lower bound"),
        (lambda: dist.bench([], solvers=["fastest"]), "unknown strategy `fastest`"),
        (lambda: dist.bench([], solvers="dp"), "give lists of names"),
    ]:
        with pytest.raises(copath.InputError, match=message.replace("[", "\\[").replace("]", "\\]")):
            bad()
