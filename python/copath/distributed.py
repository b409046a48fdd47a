"""Batches of instances on a Ray cluster (``pip install copath[ray]``).

:func:`solve_many` solves many instances and yields their reports in input order as
they complete; :func:`bench` runs every solver on every instance and gives the rows
of ``copath bench``'s ``results.jsonl``. Both run on the cluster at ``address``, on
the Ray already initialised in this process, or on a local Ray started for the call.

How the work is spread (see docs/distributed.md):

- each distinct :class:`copath.Graph` of the batch is put into the object store once
  (``ray.put``); a worker fetches it on first use and keeps it, with its closure
  engine, for the later chunks it runs;
- instances are cut into chunks of ``chunk_size`` consecutive instances, one Ray task
  each, and the driver yields a chunk's reports as soon as it and every chunk before
  it are done, so the order is the input's;
- a task that fails or whose worker is lost (a killed process, a lost node) is
  submitted again, up to ``max_retries`` times; after that every instance of it is an
  ``error`` report (status ``"error"``, ``report.error`` says why). An instance that
  is itself at fault (a bad file, an unknown node) is an ``error`` report at once,
  without a retry. No instance is silently lost: there is one report per instance.
"""

from __future__ import annotations

import json
import math
import os
import time
from collections import OrderedDict
from collections.abc import Iterable, Iterator, Mapping, Sequence
from typing import Any, Dict, List, NamedTuple, Optional, Tuple, Union

from ._api import (
    CopathError,
    Graph,
    InputError,
    Instance,
    Report,
    _limit,
    _name,
    _node_limit,
    _options,
)

__all__ = ["solve_many", "bench", "Batch"]

#: A worker keeps this many graphs (and their closure engines) between chunks.
GRAPH_CACHE_SIZE = 8

#: Seconds the driver waits for a chunk before it looks for signals again.
WAIT_SLICE = 0.5

_WORKER_GRAPHS: "OrderedDict[str, Any]" = OrderedDict()


def _worker_graph(ref: Any) -> Any:
    """The raw graph behind an object-store reference, fetched once per worker."""
    import ray

    key = ref.hex()
    g = _WORKER_GRAPHS.get(key)
    if g is None:
        from . import _copath

        g = _copath.RawGraph.from_json(ray.get(ref))
        _WORKER_GRAPHS[key] = g
        while len(_WORKER_GRAPHS) > GRAPH_CACHE_SIZE:
            _WORKER_GRAPHS.popitem(last=False)
    else:
        _WORKER_GRAPHS.move_to_end(key)
    return g


def _raw_instance(spec: tuple, graph_refs: List[Any]) -> Any:
    from . import _copath

    kind = spec[0]
    if kind == "path":
        return _copath.RawInstance.load(spec[1], spec[2])
    if kind == "json":
        return _copath.RawInstance.from_json(spec[1], spec[2])
    _, slot, s, d, m, constraints, name = spec
    return _copath.RawInstance(_worker_graph(graph_refs[slot]), s, d, m, constraints, name)


def _run_chunk(mode: str, specs: List[tuple], graph_refs: List[Any], settings: Dict[str, Any]) -> Tuple[int, List[tuple]]:
    """A Ray task: every instance of a chunk; returns the worker's pid and one row per
    instance (``("ok", json)`` or ``("err", kind, message)``; for bench one row per
    solver)."""
    from . import _copath

    rows: List[tuple] = []
    solvers = None
    if mode == "bench":
        solvers = [_copath.RawSolver(spec, b, settings["options"]) for spec, b in settings["solvers"]]
    for spec in specs:
        try:
            inst = _raw_instance(spec, graph_refs)
        except _copath.CopathError as e:
            rows.append(("err", type(e).__name__, str(e)))
            continue
        if solvers is None:
            try:
                text = inst.solve(
                    settings["strategy"],
                    settings["bounder"],
                    settings["time_limit"],
                    settings["node_limit"],
                    settings["options"],
                )
                rows.append(("ok", text))
            except _copath.CopathError as e:
                rows.append(("err", type(e).__name__, str(e)))
        else:
            rows.append(("ok", [s.run(inst, settings["time_limit"], settings["node_limit"]) for s in solvers]))
    return os.getpid(), rows


def _spec_of(x: Any, graphs: Dict[int, Tuple[int, Graph]]) -> Tuple[tuple, Optional[Graph], str]:
    """The shippable form of one instance, the graph its report's ids refer to, and
    its name."""
    if isinstance(x, (str, os.PathLike)):
        # Absolute, for workers whose working directory is not the driver's; the
        # report names the file as given.
        p = os.fspath(x)
        return ("path", os.path.abspath(p), p), None, p
    if isinstance(x, Mapping):
        gf = x.get("graph_file")
        if isinstance(gf, str) and not os.path.isabs(gf):
            x = {**x, "graph_file": os.path.abspath(gf)}
        try:
            text = json.dumps(x)
        except (TypeError, ValueError) as e:
            raise InputError(f"invalid instance: not JSON-serialisable ({e})") from None
        name = str(x.get("name", "<dict>"))
        return ("json", text, name), None, name
    if isinstance(x, Instance):
        if x._spec is None:
            raise InputError("invalid instance: an Instance read from a file or dict; pass its path or dict instead")
        g = x.graph
        s, d, m, text, name = x._spec
    elif isinstance(x, tuple) and 3 <= len(x) <= 5 and isinstance(x[0], Graph):
        inst = Instance(*x)
        g = x[0]
        s, d, m, text, name = inst._spec
    else:
        raise InputError(
            f"invalid instance: {type(x).__name__}; give an instance path, an instance dict, "
            "a copath.Instance or a (graph, start, dest, mandatory[, constraints]) tuple"
        )
    slot = graphs.setdefault(id(g), (len(graphs), g))[0]
    return ("raw", slot, s, d, m, text, name), g, name


class Batch(Iterator[Report]):
    """The reports of :func:`solve_many`, in input order, as they complete.

    ``summary`` is filled in as the batch runs and complete once the iterator is
    exhausted: ``instances``, ``chunks``, ``retries`` (task resubmissions), ``errors``
    (error reports), ``status`` (reports by status), ``workers`` (distinct worker
    processes that returned a chunk), ``seconds`` and ``instances_per_second``.
    """

    def __init__(self, gen: Iterator[Report], summary: Dict[str, Any]) -> None:
        self._gen = gen
        self.summary = summary

    def __iter__(self) -> "Batch":
        return self

    def __next__(self) -> Report:
        return next(self._gen)

    def close(self) -> None:
        """Stops the batch: pending tasks are cancelled."""
        self._gen.close()


def _ray() -> Any:
    try:
        import ray
    except ImportError:  # pragma: no cover - depends on the environment
        raise CopathError("copath.distributed needs Ray: pip install 'copath[ray]'") from None
    return ray


def _start_ray(address: Optional[str], num_cpus: Optional[int]) -> bool:
    """Connects to (or starts) Ray; True when this call started it."""
    ray = _ray()
    if ray.is_initialized():
        return False
    kwargs: Dict[str, Any] = {"include_dashboard": False, "log_to_driver": False}
    if address is not None:
        kwargs["address"] = address
    elif num_cpus is not None:
        kwargs["num_cpus"] = num_cpus
    ray.init(**kwargs)
    return True


def _chunks(n: int, chunk_size: Optional[int]) -> int:
    if chunk_size is None:
        cpus = max(1, int(_ray().cluster_resources().get("CPU", 1)))
        return max(1, min(256, math.ceil(n / (8 * cpus))))
    return chunk_size


class _Prepared(NamedTuple):
    """A batch checked and in shippable form, before anything runs."""

    specs: List[tuple]
    meta: List[Tuple[Optional[Graph], str]]
    graphs: Dict[int, Tuple[int, Graph]]


def _prepare(instances: Iterable[Any], chunk_size: Optional[int], max_retries: int) -> _Prepared:
    if isinstance(max_retries, bool) or not isinstance(max_retries, int) or max_retries < 0:
        raise InputError(f"invalid max_retries: {max_retries!r}; give a whole number >= 0")
    if chunk_size is not None and (isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1):
        raise InputError(f"invalid chunk_size: {chunk_size!r}; give a whole number >= 1")
    if isinstance(instances, (str, bytes, Mapping)) or not isinstance(instances, Iterable):
        raise InputError("invalid instances: give a list (or any iterable) of instances")
    graphs: Dict[int, Tuple[int, Graph]] = {}
    specs: List[tuple] = []
    meta: List[Tuple[Optional[Graph], str]] = []
    for i, x in enumerate(instances):
        try:
            spec, g, name = _spec_of(x, graphs)
        except InputError as e:
            raise InputError(f"instances[{i}]: {e}") from None
        specs.append(spec)
        meta.append((g, name))
    return _Prepared(specs, meta, graphs)


def _run(
    mode: str,
    prepared: _Prepared,
    settings: Dict[str, Any],
    chunk_size: Optional[int],
    address: Optional[str],
    max_retries: int,
    num_cpus: Optional[int],
    summary: Dict[str, Any],
) -> Iterator[Tuple[List[tuple], List[Tuple[Optional[Graph], str]]]]:
    """Runs the chunks; yields, in input order, each chunk's rows with the graph and
    name of each of its instances."""
    specs, meta, graphs = prepared
    started_here = _start_ray(address, num_cpus)
    ray = _ray()
    t0 = time.monotonic()
    pending: Dict[Any, Tuple[int, int]] = {}
    try:
        # Each graph once into the object store, as its JSON text.
        refs = [None] * len(graphs)
        for slot, g in graphs.values():
            refs[slot] = ray.put(g._raw.to_json())
        size = _chunks(len(specs), chunk_size)
        bounds = [(i, min(i + size, len(specs))) for i in range(0, len(specs), size)]
        summary.update(instances=len(specs), chunks=len(bounds), retries=0, graphs=len(refs))
        task = ray.remote(max_retries=0)(_run_chunk)
        # Nested in a list, the graph references reach the task unresolved: it fetches
        # each graph once per worker, not once per chunk.
        wrapped_refs = list(refs)

        def submit(ci: int, attempt: int) -> None:
            a, b = bounds[ci]
            ref = task.remote(mode, specs[a:b], wrapped_refs, settings)
            pending[ref] = (ci, attempt)

        for ci in range(len(bounds)):
            submit(ci, 0)
        done: Dict[int, List[tuple]] = {}
        workers = set()
        next_ci = 0
        while next_ci < len(bounds):
            # A bounded wait, so that signals (Ctrl-C, a test's alarm) are handled
            # while the cluster works.
            ready, _ = ray.wait(list(pending), num_returns=1, timeout=WAIT_SLICE)
            for ref in ready:
                ci, attempt = pending.pop(ref)
                try:
                    pid, rows = ray.get(ref)
                    workers.add(pid)
                    done[ci] = rows
                except ray.exceptions.RayError as e:
                    if attempt < max_retries:
                        summary["retries"] += 1
                        submit(ci, attempt + 1)
                    else:
                        a, b = bounds[ci]
                        why = f"the task failed {attempt + 1} times (last: {type(e).__name__}: {str(e).splitlines()[0] if str(e) else ''})"
                        done[ci] = [("lost", why)] * (b - a)
            while next_ci in done:
                a, b = bounds[next_ci]
                rows = done.pop(next_ci)
                summary["workers"] = len(workers)
                yield rows, meta[a:b]
                next_ci += 1
        summary["seconds"] = time.monotonic() - t0
        summary["instances_per_second"] = len(specs) / summary["seconds"] if summary["seconds"] > 0 else None
    finally:
        for ref in pending:
            try:
                ray.cancel(ref, force=True)
            except Exception:  # pragma: no cover - best effort
                pass
        if started_here:
            ray.shutdown()


def solve_many(
    instances: Iterable[Union[str, "os.PathLike[str]", Mapping[str, Any], Instance, tuple]],
    *,
    strategy: str = "auto",
    bounder: Optional[str] = None,
    time_limit: Optional[float] = None,
    node_limit: Optional[int] = None,
    options: Optional[Mapping[str, Any]] = None,
    chunk_size: Optional[int] = None,
    address: Optional[str] = None,
    max_retries: int = 3,
    num_cpus: Optional[int] = None,
) -> Batch:
    """Solves every instance on Ray; returns a :class:`Batch` that yields one
    :class:`copath.Report` per instance, in input order, as they complete, and whose
    ``summary`` tells how the batch ran.

    Args:
        instances: instance file paths (read by the workers: on a cluster, the same
            path must exist on every node; relative paths are taken from the driver's
            working directory), instance dicts in the JSON format (a relative
            ``graph_file`` likewise),
            :class:`copath.Instance` objects built from a graph, or ``(graph, start,
            dest, mandatory[, constraints])`` tuples in the graph's ids.
        strategy, bounder, time_limit, node_limit, options: as :func:`copath.solve`,
            for every instance (the time limit is per instance).
        chunk_size: instances per Ray task; by default about eight tasks per CPU of
            the cluster (at most 256 instances each).
        address: the Ray cluster (``"auto"``, ``"ray://head:10001"``, ...); without
            it, the Ray this process already initialised, or a local one started for
            the call (``num_cpus`` CPUs) and stopped at the end.
        max_retries: how often a failed or lost task is submitted again before its
            instances become error reports.

    Raises:
        InputError: at the call, before anything runs: an instance that is not one
            of the accepted forms (or a tuple with an unknown node), a bad argument.
    """
    settings = {
        "strategy": _name(strategy, "strategy"),
        "bounder": "none" if bounder is None else _name(bounder, "bounder"),
        "time_limit": _limit("time_limit", time_limit),
        "node_limit": _node_limit(node_limit),
        "options": _options(options),
    }
    prepared = _prepare(instances, chunk_size, max_retries)
    summary: Dict[str, Any] = {}

    def reports() -> Iterator[Report]:
        status: Dict[str, int] = {}
        summary["status"] = status
        summary["errors"] = 0
        for rows, meta in _run("solve", prepared, settings, chunk_size, address, max_retries, num_cpus, summary):
            for row, (graph, name) in zip(rows, meta):
                if row[0] == "ok":
                    r = Report._from_json(row[1], graph)
                elif row[0] == "lost":
                    r = Report._error(name, row[1], "TaskLost")
                else:
                    r = Report._error(name, row[2], row[1])
                status[r.status] = status.get(r.status, 0) + 1
                if r.status == "error":
                    summary["errors"] += 1
                yield r

    return Batch(reports(), summary)


def bench(
    instances: Iterable[Union[str, "os.PathLike[str]", Mapping[str, Any], Instance, tuple]],
    solvers: Sequence[str] = ("bnb",),
    bounders: Sequence[str] = ("none",),
    *,
    time_limit: Optional[float] = None,
    node_limit: Optional[int] = None,
    options: Optional[Mapping[str, Any]] = None,
    chunk_size: Optional[int] = None,
    address: Optional[str] = None,
    max_retries: int = 3,
    num_cpus: Optional[int] = None,
    out: Optional[Union[str, "os.PathLike[str]"]] = None,
) -> List[Dict[str, Any]]:
    """``copath bench`` on Ray: every solver on every instance, one row per run with
    the fields of ``results.jsonl`` (``instance``, ``m``, ``solver``, ``strategy``,
    ``lower_bound_kind``, ``bounder``, ``status``, ``cost``, ``lower_bound``,
    ``nodes``, ``time_ms``, ``timed_out``, ``stop_reason``, ``error``), in instance
    order, then solver order, as the CLI writes them.

    ``solvers`` are strategies as ``copath bench --strategies`` takes them (``bnb``,
    ``bnb:pi``, ``dp``, ...), ``bounders`` as ``--bounders``: each strategy that uses a
    bounder runs once per bounder (labelled ``bnb+local-search``), the others once.
    A run the strategy cannot take is ``skipped``, an error ``failed``. ``out``: also
    write the rows to that ``results.jsonl``. Other arguments as :func:`solve_many`.
    """
    from . import _copath

    opts = _options(options)
    if isinstance(solvers, str) or isinstance(bounders, str):
        raise InputError("invalid solvers/bounders: give lists of names, e.g. ['dp', 'bnb:pi']")
    lineup: List[Tuple[str, str]] = []
    labels: List[str] = []
    for spec in [s.strip() for s in solvers if s.strip()]:
        for b in [b.strip() for b in bounders if b.strip()]:
            s = _copath.RawSolver(spec, b, opts)  # checks every name and option here
            if s.label not in labels:
                labels.append(s.label)
                lineup.append((spec, b if s.uses_bounder else "none"))
    if not lineup:
        raise InputError("invalid solvers: the list is empty")
    settings = {
        "solvers": lineup,
        "options": opts,
        "time_limit": _limit("time_limit", time_limit),
        "node_limit": _node_limit(node_limit),
    }
    prepared = _prepare(instances, chunk_size, max_retries)
    summary: Dict[str, Any] = {}
    rows_out: List[Dict[str, Any]] = []
    for rows, meta in _run("bench", prepared, settings, chunk_size, address, max_retries, num_cpus, summary):
        for row, (_, name) in zip(rows, meta):
            if row[0] == "ok":
                rows_out.extend(json.loads(t) for t in row[1])
                continue
            message = row[1] if row[0] == "lost" else row[2]
            for label, (spec, b) in zip(labels, lineup):
                name_, _, lb = spec.partition(":")
                rows_out.append(
                    {
                        "instance": name,
                        "m": None,
                        "solver": label,
                        "strategy": name_,
                        "lower_bound_kind": lb or None,
                        "bounder": b,
                        "status": "failed",
                        "cost": None,
                        "lower_bound": None,
                        "nodes": 0,
                        "time_ms": 0.0,
                        "timed_out": False,
                        "stop_reason": None,
                        "error": message,
                    }
                )
    if out is not None:
        tmp = os.fspath(out) + ".tmp"
        with open(tmp, "w", encoding="utf-8") as f:
            for r in rows_out:
                f.write(json.dumps(r, separators=(",", ":")) + "\n")
        os.replace(tmp, out)
    return rows_out
