#!/usr/bin/env python3
"""Helsinki, simplified or not: the same random junctions solved on both graphs.

Usage: python3 scripts/bench-helsinki-simplify.py [COPATH]   (default target/release/copath)

Imports data/osm/helsinki.osm.pbf twice (plain and --simplify) to learn the node ids,
draws start, dest and |M| = 10, 20, 40 junctions (three draws each, seed 5), writes an
instance per graph with "graph_file" naming the extract ("simplify": true or not),
solves each with --time-limit 60 and prints status, cost, closure and search ms and the
process's wall time, and whether the two optima agree. Numbers in docs/hierarchy.md.
"""
import json, os, random, subprocess, sys, tempfile, time

root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
copath = sys.argv[1] if len(sys.argv) > 1 else os.path.join(root, "target/release/copath")
pbf = os.path.join(root, "data/osm/helsinki.osm.pbf")
tmp = tempfile.mkdtemp()
graphs = {}
for kind, extra in (("full", []), ("simplified", ["--simplify"])):
    out = os.path.join(tmp, f"{kind}.json")
    subprocess.run([copath, "import", "osm", pbf, *extra, "--out", out], check=True)
    graphs[kind] = json.load(open(out))
full_id = {n["osm_id"]: n["id"] for n in graphs["full"]["nodes"]}
rng = random.Random(5)
for m in (10, 20, 40):
    for draw in range(3):
        t = rng.sample(range(len(graphs["simplified"]["nodes"])), m + 2)
        osm = [graphs["simplified"]["nodes"][u]["osm_id"] for u in t]
        res = {}
        for kind, nodes, extra in (
            ("full", [full_id[o] for o in osm], {}),
            ("simplified", t, {"simplify": True}),
        ):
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
