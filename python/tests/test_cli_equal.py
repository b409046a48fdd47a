"""The package gives the very reports of `copath solve`: on the scenario graphs
G1..G4 (every paper-protocol instance) and on TSPLIB tours."""

import csv

import pytest

import copath
from conftest import TSPLIB, cli_reports

# Fields that are the same on every run (timings are not).
STABLE = ("instance", "status", "cost", "lower_bound", "gap", "order", "path", "strategy", "bounder",
          "delegate", "lower_bound_kind", "schema")


def same(py: dict, cli: dict) -> None:
    for k in STABLE:
        assert py.get(k) == cli.get(k), f"{cli['instance']}: {k} differs: {py.get(k)!r} != {cli.get(k)!r}"
    for k in ("nodes", "upper_bound", "stop_reason", "delegate"):
        assert py["stats"].get(k) == cli["stats"].get(k), f"{cli['instance']}: stats.{k} differs"


@pytest.mark.parametrize("strategy", ["auto", "bnb", "dp"])
def test_scenario_graphs_match_the_cli(scenario_instances, strategy, time_bound):
    for k, files in scenario_instances.items():
        cli = cli_reports(files, "--strategy", strategy, "--time-limit", "30")
        for f, c in zip(files, cli):
            r = copath.solve_instance(str(f), strategy=strategy, time_limit=30)
            assert r.status == "optimal"
            same(r.to_dict(), c)


def test_instances_built_in_python_match_the_cli(scenario_instances, time_bound):
    """The same instances built from a loaded graph and node ids: same optimum, order
    and path as the CLI on the files."""
    import json

    for k, files in scenario_instances.items():
        g = copath.Graph.load(files[0].parent / "graph.json")
        picked = files[::7]
        cli = cli_reports(picked, "--strategy", "bnb", "--bounder", "local-search", "--time-limit", "30")
        for f, c in zip(picked, cli):
            inst = json.loads(f.read_text())
            mandatory = [u for con in inst["constraints"] for u in con["nodes"]]
            r = copath.solve(g, inst["start"], inst["dest"], mandatory, strategy="bnb",
                             bounder="local-search", time_limit=30)
            assert (r.status, r.cost, r.order, r.path) == (c["status"], c["cost"], c["order"], c["path"])
            assert r.stats["nodes"] == c["stats"]["nodes"]


def optima() -> dict:
    with open(TSPLIB / "OPTIMA.tsv", newline="") as f:
        return {row["name"]: float(row["optimal_tour_length"]) for row in csv.DictReader(f, delimiter="\t")}


@pytest.mark.parametrize("name", ["burma14", "ulysses16", "gr17", "gr21"])
def test_tsplib_tours_match_the_cli_and_the_published_optimum(name, time_bound):
    path = str(TSPLIB / f"{name}.tsp")
    (cli,) = cli_reports([path], "--strategy", "bnb", "--time-limit", "60")
    r = copath.solve_instance(path, strategy="bnb", time_limit=60)
    same(r.to_dict(), cli)
    assert r.status == "optimal" and r.cost == optima()[name]
    g = copath.Graph.load(path)
    assert g.num_nodes == len(r.order) + 1
    again = copath.solve(g, 0, 0, range(1, g.num_nodes), strategy="bnb", time_limit=60)
    assert again.cost == r.cost and again.path == r.path
