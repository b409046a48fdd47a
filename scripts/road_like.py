#!/usr/bin/env python3
"""Directed road-like instances from a `copath gen graph` graph (stdin or a file).

Every undirected edge becomes two arcs with near-symmetric costs (each direction
perturbed by up to +-5 %); a fraction of the edges (default 15 %) become one-way
streets, a random direction kept. Start, dest and |M| mandatory nodes are drawn from
the largest strongly connected component, so every instance is feasible.

    copath gen graph --kind geometric --nodes 2000 --seed 3 \\
      | scripts/road_like.py --mandatory 20 --count 3 --seed 1 --out DIR

writes DIR/road-M20-s1-0.json ... (graph inline, costs rounded to integers when
--integral is given).
"""
import argparse
import json
import os
import random
import sys


def sccs(n, adj):
    """Kosaraju, iterative: the strongly connected components."""
    order, seen = [], [False] * n
    for s in range(n):
        if seen[s]:
            continue
        stack = [(s, 0)]
        seen[s] = True
        while stack:
            v, i = stack.pop()
            if i < len(adj[v]):
                stack.append((v, i + 1))
                w = adj[v][i]
                if not seen[w]:
                    seen[w] = True
                    stack.append((w, 0))
            else:
                order.append(v)
    radj = [[] for _ in range(n)]
    for v in range(n):
        for w in adj[v]:
            radj[w].append(v)
    comp = [-1] * n
    comps = []
    for s in reversed(order):
        if comp[s] != -1:
            continue
        c = len(comps)
        comps.append([])
        stack = [s]
        comp[s] = c
        while stack:
            v = stack.pop()
            comps[c].append(v)
            for w in radj[v]:
                if comp[w] == -1:
                    comp[w] = c
                    stack.append(w)
    return comps


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("graph", nargs="?", help="graph JSON (stdin when absent)")
    p.add_argument("--mandatory", type=int, required=True)
    p.add_argument("--count", type=int, default=1)
    p.add_argument("--one-way", type=float, default=0.15)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--integral", action="store_true")
    p.add_argument("--out", required=True)
    a = p.parse_args()
    g = json.load(open(a.graph) if a.graph else sys.stdin)
    rng = random.Random(a.seed)
    n = len(g["nodes"])
    arcs = []
    for e in g["edges"]:
        u, v, c = e["from"], e["to"], e["cost"]
        dirs = [(u, v), (v, u)]
        if rng.random() < a.one_way:
            dirs = [rng.choice(dirs)]
        for s, t in dirs:
            w = c * (1.0 + rng.uniform(-0.05, 0.05))
            arcs.append({"from": s, "to": t, "cost": float(round(w)) if a.integral else w})
    adj = [[] for _ in range(n)]
    for e in arcs:
        adj[e["from"]].append(e["to"])
    big = max(sccs(n, adj), key=len)
    graph = {"directed": True, "nodes": g["nodes"], "edges": arcs}
    os.makedirs(a.out, exist_ok=True)
    for i in range(a.count):
        pick = rng.sample(big, a.mandatory + 2)
        inst = {
            "graph": graph,
            "start": pick[0],
            "dest": pick[1],
            "constraints": [{"type": "mandatory", "nodes": sorted(pick[2:])}],
        }
        path = os.path.join(a.out, f"road-M{a.mandatory}-s{a.seed}-{i}.json")
        with open(path, "w") as f:
            json.dump(inst, f)
        print(path)


if __name__ == "__main__":
    main()
