"""Per-call overhead of copath.solve against the solve time inside Rust.

For every paper-protocol instance with |M| = 12 of the scenario graphs (made by
`copath gen instances`), times `copath.solve(graph, start, dest, mandatory)` (ids
mapped, instance built, solved on a worker thread with the GIL released, report
parsed) and `Instance.solve()` (instance built once), against the report's
`wall_ms` (closure, bounder, search and verification inside Rust).

    python python/benchmarks/overhead.py DIR [DIR...] [--strategy bnb] [--repeat 5]
"""

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import copath


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("dirs", nargs="+", type=Path)
    ap.add_argument("--strategy", default="bnb")
    ap.add_argument("--m", type=int, default=12)
    ap.add_argument("--repeat", type=int, default=5)
    a = ap.parse_args()
    cases = []
    for d in a.dirs:
        g = copath.Graph.load(d / "graph.json")
        for f in sorted(d.glob(f"m{a.m:02d}-*.json")):
            inst = json.loads(f.read_text())
            m = [u for c in inst["constraints"] for u in c["nodes"]]
            cases.append((g, inst["start"], inst["dest"], m))
    if not cases:
        sys.exit(f"no instance with |M| = {a.m} in {a.dirs}")
    call, prebuilt, inner = [], [], []
    for g, s, t, m in cases:
        inst = copath.Instance(g, s, t, m)
        for _ in range(a.repeat):
            t0 = time.perf_counter()
            r = copath.solve(g, s, t, m, strategy=a.strategy, time_limit=60)
            call.append((time.perf_counter() - t0) * 1e3)
            inner.append(r["wall_ms"])
            t0 = time.perf_counter()
            inst.solve(a.strategy, time_limit=60)
            prebuilt.append((time.perf_counter() - t0) * 1e3)
    med = statistics.median
    print(f"{len(cases)} instances with |M| = {a.m}, strategy {a.strategy}, {a.repeat} runs each")
    print(f"  Rust solve (report wall_ms)      median {med(inner):.3f} ms   mean {statistics.mean(inner):.3f} ms")
    print(f"  copath.solve(...) per call       median {med(call):.3f} ms   mean {statistics.mean(call):.3f} ms")
    print(f"  Instance.solve() per call        median {med(prebuilt):.3f} ms   mean {statistics.mean(prebuilt):.3f} ms")
    over = [c - i for c, i in zip(call, inner)]
    over_pre = [c - i for c, i in zip(prebuilt, inner)]
    print(f"  overhead of copath.solve         median {med(over):.3f} ms")
    print(f"  overhead of Instance.solve       median {med(over_pre):.3f} ms")


if __name__ == "__main__":
    main()
