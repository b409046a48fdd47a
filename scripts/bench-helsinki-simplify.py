#!/usr/bin/env python3
"""Helsinki, simplified or not: the same random junctions solved on both graphs.

Usage: python3 scripts/bench-helsinki-simplify.py [COPATH]   (default target/release/copath)

Imports data/osm/helsinki.osm.pbf with --simplify to learn the junctions' OSM ids,
draws start, dest and |M| = 10, 20, 40 junctions (three draws each, seed 5), writes an
instance per graph with "graph_file" naming the extract ("simplify": true or not) and
the junctions by OSM id (a JSON number on an extract is its OSM id),
solves each with --time-limit 60 and prints status, cost, closure and search ms and the
process's wall time, and whether the two optima agree. Numbers in docs/hierarchy.md.
"""
import json, os, random, subprocess, sys, tempfile, time

root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
copath = sys.argv[1] if len(sys.argv) > 1 else os.path.join(root, "target/release/copath")
pbf = os.path.join(root, "data/osm/helsinki.osm.pbf")
tmp = tempfile.mkdtemp()
out = os.path.join(tmp, "simplified.json")
subprocess.run([copath, "import", "osm", pbf, "--simplify", "--out", out], check=True)
junctions = json.load(open(out))["nodes"]
rng = random.Random(5)
for m in (10, 20, 40):
    for draw in range(3):
        t = rng.sample(range(len(junctions)), m + 2)
        nodes = [junctions[u]["osm_id"] for u in t]
        res = {}
        for kind, extra in (("full", {}), ("simplified", {"simplify": True})):
            inst = os.path.join(tmp, f"i_{kind}.json")
            json.dump({"graph_file": pbf, "start": nodes[0], "dest": nodes[1],
                       "mandatory": nodes[2:], **extra}, open(inst, "w"))
            t0 = time.time()
            r = subprocess.run([copath, "solve", inst, "--time-limit", "60"],
                               capture_output=True, text=True)
            wall = time.time() - t0
            rep = json.loads(r.stdout.strip().splitlines()[-1])
            st = rep.get("stats", {})
            res[kind] = (rep["status"], rep.get("cost"), st.get("closure_ms"),
                         st.get("search_ms"), round(wall, 3))
        a, b = res["full"][1], res["simplified"][1]
        same = a is not None and b is not None and abs(a - b) <= 1e-9 * abs(a)
        print(f"|M|={m} draw {draw}: full {res['full']}  simplified {res['simplified']}  "
              f"{'same optimum' if same else 'DIFFERENT'}", flush=True)
