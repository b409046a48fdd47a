"""copath.distributed on a local Ray with 2 CPUs: every report in input order, a
worker killed mid-batch retried with nothing lost, and `copath bench`'s rows."""

import json
import os
import random
import shutil
import signal
import threading
import time

import pytest

import copath
from conftest import SCENARIOS, TSPLIB, run_cli

ray = pytest.importorskip("ray") if os.environ.get("COPATH_TEST_WITHOUT_RAY") else __import__("ray")
import copath.distributed as dist  # noqa: E402

pytestmark = pytest.mark.bound(240)


def test_a_local_ray_is_started_for_the_call_and_relative_paths_work(scenario_instances, monkeypatch, time_bound):
    """Without a Ray in this process, solve_many starts a local one and stops it at
    the end; paths relative to the driver's working directory reach the workers."""
    assert not ray.is_initialized()
    folder = scenario_instances[4][0].parent
    monkeypatch.chdir(folder.parent)
    names = [f"{folder.name}/{f.name}" for f in scenario_instances[4][:30]]
    inline = json.loads((folder / scenario_instances[4][0].name).read_text())
    inline["graph_file"] = f"{folder.name}/{inline['graph_file']}"
    batch = dist.solve_many(names + [inline], num_cpus=1, time_limit=30)
    reports = list(batch)
    assert not ray.is_initialized()
    assert [r.instance for r in reports[:-1]] == names
    assert all(r.status == "optimal" for r in reports), [r for r in reports if r.status != "optimal"]
    assert reports[-1].cost == reports[0].cost
    assert batch.summary["workers"] == 1


@pytest.fixture(scope="module")
def cluster():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


def test_every_report_comes_back_in_input_order(cluster, scenario_instances, time_bound):
    g2 = copath.Graph.load(SCENARIOS / "g2.json")
    rnd = random.Random(5)
    tuples = []
    for _ in range(300):
        s, t, *m = rnd.sample(range(g2.num_nodes), 2 + rnd.randint(5, 10))
        tuples.append((g2, s, t, m))
    files = [str(f) for f in scenario_instances[1][:100]]
    dicts = []
    for f in scenario_instances[3][:20]:
        d = json.loads(open(f).read())
        d["graph_file"] = os.path.join(os.path.dirname(f), d["graph_file"])
        dicts.append(d)
    mixed = tuples[:150] + files + ["/nonexistent/instance.json"] + dicts + tuples[150:]
    batch = dist.solve_many(mixed, strategy="bnb", time_limit=30, chunk_size=16)
    reports = list(batch)
    assert len(reports) == len(mixed)
    for x, r in zip(mixed, reports):
        if isinstance(x, tuple):
            want = copath.solve(*x, strategy="bnb", time_limit=30)
        elif isinstance(x, dict):
            want = copath.solve_instance(x, strategy="bnb", time_limit=30)
        elif x.startswith("/nonexistent"):
            assert r.status == "error" and "cannot read /nonexistent/instance.json" in r.error
            continue
        else:
            want = copath.solve_instance(x, strategy="bnb", time_limit=30)
            assert r.instance == x
        assert (r.status, r.cost, r.order, r.path, r.stats["nodes"]) == (
            want.status, want.cost, want.order, want.path, want.stats["nodes"])
    s = batch.summary
    assert s["instances"] == len(mixed) and s["errors"] == 1 and s["graphs"] == 1
    assert s["status"] == {"optimal": len(mixed) - 1, "error": 1}
    assert s["chunks"] == -(-len(mixed) // 16) and s["retries"] == 0


def ray_task_pids():
    """Worker processes running a chunk right now (Ray titles them `ray::_run_chunk`)."""
    pids = []
    for p in os.listdir("/proc"):
        if p.isdigit():
            try:
                with open(f"/proc/{p}/cmdline", "rb") as f:
                    if f.read().startswith(b"ray::_run_chunk"):
                        pids.append(int(p))
            except OSError:
                pass
    return pids


def kill_one_worker_mid_batch(box):
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        pids = ray_task_pids()
        if pids:
            time.sleep(0.2)  # well inside the chunk
            os.kill(pids[0], signal.SIGKILL)
            box["killed"] = pids[0]
            return
        time.sleep(0.02)


def slow_batch():
    """Twelve tours that each run into their time limit: chunks of two take a second."""
    g = copath.Graph.load(TSPLIB / "eil51.tsp")
    return [(g, 0, 0, range(1, 51))] * 12


def test_a_worker_killed_mid_batch_is_retried_and_nothing_is_lost(cluster, time_bound):
    box = {}
    killer = threading.Thread(target=kill_one_worker_mid_batch, args=(box,))
    killer.start()
    batch = dist.solve_many(slow_batch(), strategy="bnb", options={"lower-bound": "pi"}, time_limit=0.5, chunk_size=2)
    reports = list(batch)
    killer.join()
    assert "killed" in box, "no chunk was seen running"
    assert len(reports) == 12
    assert all(r.status == "feasible" and r.stats["stop_reason"] == "time-limit" for r in reports), reports
    assert batch.summary["retries"] >= 1 and batch.summary["errors"] == 0


def test_a_task_lost_beyond_its_retries_becomes_error_reports(cluster, time_bound):
    box = {}
    killer = threading.Thread(target=kill_one_worker_mid_batch, args=(box,))
    killer.start()
    batch = dist.solve_many(slow_batch(), strategy="bnb", options={"lower-bound": "pi"}, time_limit=0.5,
                            chunk_size=2, max_retries=0)
    reports = list(batch)
    killer.join()
    assert "killed" in box
    assert len(reports) == 12
    errors = [i for i, r in enumerate(reports) if r.status == "error"]
    # Exactly the killed chunk: two consecutive instances, each saying why.
    assert len(errors) == 2 and errors[1] == errors[0] + 1 and errors[0] % 2 == 0, errors
    assert all("the task failed 1 times" in reports[i].error for i in errors)
    assert batch.summary["errors"] == 2 and batch.summary["retries"] == 0


def test_bench_rows_equal_copath_bench(cluster, scenario_instances, tmp_path, time_bound):
    folder = tmp_path / "instances"
    folder.mkdir()
    src = scenario_instances[2]
    shutil.copy(src[0].parent / "graph.json", folder / "graph.json")
    for f in src[::40]:
        shutil.copy(f, folder / f.name)
    strategies, bounders = ["dp", "bnb:pi", "astar-mst", "milp"], ["none", "local-search"]
    run_cli("bench", "--instances", str(folder), "--strategies", ",".join(strategies), "--bounders",
            ",".join(bounders), "--time-limit", "30", "--out", str(tmp_path / "cli"))
    cli = [json.loads(line) for line in open(tmp_path / "cli" / "results.jsonl")]
    files = sorted(str(p) for p in folder.glob("m*.json"))
    rows = dist.bench(files, solvers=strategies, bounders=bounders, time_limit=30, chunk_size=3,
                      out=tmp_path / "py.jsonl")
    assert len(rows) == len(cli) == len(files) * 5  # milp and astar-mst take no bounder
    for py, c in zip(rows, cli):
        assert list(py) == list(c), "the fields and their order are the CLI's"
        py.pop("time_ms"), c.pop("time_ms")
        assert py == c
    assert len(open(tmp_path / "py.jsonl").read().splitlines()) == len(rows)


def test_ctrl_c_stops_a_batch_and_cancels_its_tasks(cluster, time_bound):
    import _thread

    timer = threading.Timer(1.0, _thread.interrupt_main)
    started = time.monotonic()
    timer.start()
    got = []
    with pytest.raises(KeyboardInterrupt):
        for r in dist.solve_many(slow_batch() * 4, strategy="bnb", options={"lower-bound": "pi"},
                                 time_limit=0.5, chunk_size=2):
            got.append(r)
    timer.join()
    # 48 instances of half a second on 2 CPUs would take 12 s; the batch stopped at once.
    assert time.monotonic() - started < 6.0 and len(got) < 48
    # The cluster is still usable afterwards.
    after = list(dist.solve_many(slow_batch()[:2], time_limit=5, chunk_size=1))
    assert len(after) == 2 and all(r.status in ("optimal", "feasible") for r in after), after
