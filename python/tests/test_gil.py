"""Solves release the GIL: other Python threads run during a solve, and two threads
solve at once. Counted in work done (loop turns, tree nodes), never asserted on
timings. And KeyboardInterrupt stops a long solve."""

import _thread
import os
import threading
import time

import pytest

import copath
from conftest import SCENARIOS, TSPLIB

# A tour that bnb with the pi bound cannot finish in seconds: its node count grows
# with the CPU time the search gets.
HARD = TSPLIB / "kroA100.tsp"
BNB_PI = {"lower-bound": "pi"}


@pytest.fixture(scope="module")
def hard():
    return copath.Instance.load(HARD)


def test_python_threads_run_while_a_solve_runs(hard, time_bound):
    box = {}
    t = threading.Thread(target=lambda: box.setdefault("r", hard.solve("bnb", options=BNB_PI, time_limit=1.0)))
    turns = 0
    t.start()
    while t.is_alive():
        turns += 1
    t.join()
    assert box["r"].stats["stop_reason"] == "time-limit"
    # Holding the GIL for the whole solve would leave this loop a handful of turns
    # (one per switch interval at most); released, it spins freely for a second.
    assert turns > 100_000, turns


def test_two_threads_solve_at_once(hard, time_bound):
    """While one thread runs a long solve, another completes many short solves. With
    the GIL held for the length of a solve, the second thread could complete none
    until the first returned (solves in series); released, both progress at once.
    Counted in solves and tree nodes, so a busy machine only lowers the counts."""
    small = copath.Instance(copath.Graph.load(SCENARIOS / "g1.json"), 0, 14, range(1, 13))
    box = {}
    long = threading.Thread(target=lambda: box.setdefault("r", hard.solve("bnb", options=BNB_PI, time_limit=1.5)))
    long.start()
    time.sleep(0.1)  # let it enter the solve
    during, nodes = 0, 0
    while long.is_alive():
        r = small.solve("bnb", time_limit=5)
        if long.is_alive():
            during += 1
            nodes += r.stats["nodes"]
    long.join()
    assert box["r"].stats["stop_reason"] == "time-limit" and box["r"].stats["nodes"] > 0
    assert during >= 20, during
    assert nodes >= 20 * 100, nodes


def solve_threads() -> int:
    """Threads of this process running a solve (named `copath-solve` by the bindings)."""
    n = 0
    for t in os.listdir("/proc/self/task"):
        try:
            with open(f"/proc/self/task/{t}/comm") as f:
                n += f.read().strip() == "copath-solve"
        except OSError:
            pass
    return n


def test_keyboard_interrupt_stops_a_long_solve(hard, time_bound):
    """Ctrl-C cancels the search (the limits' cancel token) and the call returns once
    its thread has stopped: no solve keeps running in the background."""
    assert solve_threads() == 0
    timer = threading.Timer(0.3, _thread.interrupt_main)
    started = time.monotonic()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        hard.solve("bnb", options=BNB_PI, time_limit=20.0)
    elapsed = time.monotonic() - started
    timer.join()
    assert solve_threads() == 0
    # The wait ends at the next 50 ms slice after the signal, the search at its next
    # limit check: far sooner than its 20 s limit.
    assert elapsed < 5.0, elapsed
    # The same instance solves again afterwards.
    assert hard.solve("bnb", options=BNB_PI, time_limit=0.2).stats["stop_reason"] == "time-limit"
