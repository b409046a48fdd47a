"""solve_many throughput on many instance files, against one `copath solve` process.

    python python/benchmarks/throughput.py DIR [DIR...] --cpus 1 [--strategy auto] [--chunk 256]
    python python/benchmarks/throughput.py DIR [DIR...] --cpus 1 --tuples   # graphs shipped once
    python python/benchmarks/throughput.py --files-from LIST --cpus 2 --strategy bnb --option lower-bound=none

Starts a local Ray with --cpus CPUs (its start-up is timed apart), solves every
`m*.json` file of the folders with copath.distributed.solve_many, and prints the batch's
wall time and instances per second; `--cli` times `copath solve` over the same files
instead (one process, all files on its command line).
"""

import argparse
import json
import os
import subprocess
import time
from pathlib import Path

import copath


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("dirs", nargs="*", type=Path)
    ap.add_argument("--cpus", type=int, default=2)
    ap.add_argument("--strategy", default="auto")
    ap.add_argument("--chunk", type=int, default=None)
    ap.add_argument("--tuples", action="store_true", help="(graph, start, dest, mandatory) tuples, not file paths")
    ap.add_argument("--cli", metavar="COPATH", help="time this copath binary instead")
    ap.add_argument("--option", action="append", default=[], metavar="KEY=VALUE", help="a plugin option (repeatable)")
    ap.add_argument("--files-from", type=Path, help="a file listing the instance files, one a line (instead of DIRs)")
    a = ap.parse_args()
    files = [str(f) for d in a.dirs for f in sorted(d.glob("m*.json"))]
    if a.files_from:
        files += [line.strip() for line in a.files_from.read_text().splitlines() if line.strip()]
    options = dict(o.split("=", 1) for o in a.option)
    if a.cli:
        t0 = time.perf_counter()
        flags = [f for o in a.option for f in ("--option", o)]
        out = subprocess.run([a.cli, "solve", *files, "--strategy", a.strategy, "--time-limit", "60", *flags],
                             capture_output=True, text=True)
        dt = time.perf_counter() - t0
        n = len(out.stdout.splitlines())
        print(f"copath solve: {n} instances in {dt:.2f} s = {n / dt:.0f} instances/s (exit {out.returncode})")
        return
    import ray

    import copath.distributed as dist

    t0 = time.perf_counter()
    ray.init(num_cpus=a.cpus, include_dashboard=False, log_to_driver=False)
    started = time.perf_counter() - t0
    if a.tuples:
        graphs = {}
        items = []
        for f in files:
            inst = json.loads(Path(f).read_text())
            gpath = os.path.join(os.path.dirname(f), inst["graph_file"])
            g = graphs.get(gpath) or graphs.setdefault(gpath, copath.Graph.load(gpath))
            items.append((g, inst["start"], inst["dest"], [u for c in inst["constraints"] for u in c["nodes"]]))
    else:
        items = files
    t0 = time.perf_counter()
    batch = dist.solve_many(items, strategy=a.strategy, time_limit=60, chunk_size=a.chunk, options=options)
    n = sum(1 for _ in batch)
    dt = time.perf_counter() - t0
    s = batch.summary
    print(f"solve_many on {a.cpus} Ray CPU(s) ({'tuples' if a.tuples else 'files'}): {n} instances in {dt:.2f} s "
          f"= {n / dt:.0f} instances/s; {s['chunks']} chunks, {s['workers']} workers, errors {s['errors']}, "
          f"status {s['status']}; ray.init {started:.1f} s")
    ray.shutdown()


if __name__ == "__main__":
    main()
