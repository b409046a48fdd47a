"""copath: provably optimal constrained paths in graphs, from Rust.

Find the cheapest walk from a start to a destination that serves a set of mandatory
nodes (in any order), under pluggable constraints (precedence, budgets, time windows,
capacities, forbidden nodes and edges), with exact strategies (branch and bound, DP,
A*, MILP) that prove optimality. Batches run on Ray: :mod:`copath.distributed`.

Example::

    import networkx as nx, copath
    G = nx.Graph()
    G.add_weighted_edges_from([("depot", "a", 4), ("a", "b", 2), ("b", "c", 3), ("depot", "c", 5)])
    g = copath.Graph.from_networkx(G)
    r = copath.solve(g, "depot", "depot", mandatory=["a", "b", "c"], time_limit=10)
    print(r.status, r.cost, r.order, r.path)
"""

from ._api import (
    CopathError,
    Graph,
    InputError,
    Instance,
    Mission,
    Report,
    Unsupported,
    Verified,
    plugins,
    solve,
    solve_instance,
    verify,
)
from ._copath import __version__

__all__ = [
    "CopathError",
    "InputError",
    "Unsupported",
    "Graph",
    "Instance",
    "Mission",
    "Report",
    "Verified",
    "plugins",
    "solve",
    "solve_instance",
    "verify",
    "__version__",
]
