"""Missions from Python: each re-plan equals a fresh solve of the equivalent
instance, in the caller's ids."""

import networkx as nx
import pytest

import copath


def grid() -> nx.Graph:
    G = nx.grid_2d_graph(5, 5)
    for (a, b) in G.edges:
        G.edges[a, b]["weight"] = 1 + (a[0] * 7 + b[1] * 3) % 4
    return nx.relabel_nodes(G, {u: f"{u[0]}-{u[1]}" for u in G.nodes})


def test_replans_equal_fresh_solves():
    G = grid()
    g = copath.Graph.from_networkx(G)
    tasks = ["0-4", "4-4", "4-0", "2-2"]
    m = copath.Mission(g, "0-0", "0-0", tasks, strategy="dp", time_limit=10)
    plan = m.plan()
    fresh = copath.solve(g, "0-0", "0-0", tasks, strategy="dp", time_limit=10)
    assert plan.status == "optimal" and plan.cost == pytest.approx(fresh.cost)
    assert plan["mission"]["at"] == "0-0" and sorted(plan["mission"]["remaining"]) == sorted(tasks)

    first = plan.order[0]
    step = plan.path[plan.path.index(first) + 1]
    plan = m.event({"type": "advance", "to": first}, {"type": "block", "edges": [[first, step]]})
    state = m.state
    assert state["at"] == first and state["served"] == [first]
    assert m.walk[0] == "0-0" and m.walk[-1] == first
    H = G.copy()
    H.remove_edge(first, step)
    rest = [t for t in tasks if t != first]
    fresh = copath.solve(copath.Graph.from_networkx(H), first, "0-0", rest, strategy="dp", time_limit=10)
    assert plan.status == "optimal" and plan.cost == pytest.approx(fresh.cost)
    assert (first, step) not in list(zip(plan.path, plan.path[1:]))

    gone = rest[-1]
    plan = m.event({"type": "add", "nodes": ["3-1"]}, {"type": "remove", "nodes": [gone]})
    assert "3-1" in plan.order and gone not in plan.order
    assert sorted(m.state["remaining"]) == sorted([t for t in rest if t != gone] + ["3-1"])
    # The budget counts what was driven: just above it leaves too little for the rest.
    with pytest.raises(copath.InputError, match="over the budget"):
        m.event({"type": "budget", "max": m.state["driven_cost"] - 1.0})
    plan = m.event({"type": "budget", "max": m.state["driven_cost"] + 1.0})
    assert plan.status == "infeasible"
    assert "Mission(at='" in repr(m)
