"""Sweeps: one function run over many jobs (worlds x settings x seeds), on Dask distributed.

    from contactgen.api import sweep
    results = sweep.run(jobs, fn, out="map.jsonl")                 # a LocalCluster on this machine's cores
    results = sweep.run(jobs, fn, out="map.jsonl", address="tcp://host:8786")   # the user's cluster
    results = sweep.run(jobs, fn, workers=0)                        # in this process, one after another

A job is a JSON-serializable dict; its key is the SHA-256 of its canonical JSON (sorted keys), so
the same job has the same key on every machine. `fn(job)` returns a JSON-serializable dict (the
verdict); it must be importable by the workers (a module-level function). An exception in `fn`
is that job's result (`{"error": "..."}`), never the sweep's end.

Results are appended to `out` (JSON lines: {"key", "job", "result"}) as they come, flushed and
fsynced one by one, so a sweep killed at any moment is resumed by running it again: the jobs
whose key is in the file are not run again (a torn last line is ignored). The local and the
distributed run call the same `fn` on the same jobs: their verdicts are the same where `fn` is
deterministic (seeds are part of the job).
"""

import hashlib
import json
import math
import os
import sys
import time
import traceback
from pathlib import Path


class SweepError(Exception):
    """A sweep that cannot run (a bad job list, an unreadable results file, no scheduler)."""


def job_key(job):
    """The job's key: SHA-256 of its canonical JSON."""
    try:
        text = json.dumps(job, sort_keys=True, separators=(",", ":"), allow_nan=False)
    except (TypeError, ValueError) as e:
        raise SweepError(f"a job is not plain JSON data ({e}): {job!r:.200}") from None
    return hashlib.sha256(text.encode()).hexdigest()


def load(out):
    """{key: record} of the results file (missing: empty); a torn last line (a kill mid-write) is
    skipped, any other bad line is an error naming the line."""
    path = Path(out)
    if not path.exists():
        return {}
    lines = path.read_text().splitlines()
    done = {}
    for n, line in enumerate(lines, 1):
        try:
            rec = json.loads(line)
            done[rec["key"]] = rec
        except (ValueError, KeyError, TypeError):
            if n == len(lines):
                continue  # the last line, torn by a kill: its job runs again
            raise SweepError(f"{path}:{n}: not a sweep record") from None
    return done


def _call(fn, job):
    """fn(job), its exception as a result (one line naming its type and message)."""
    try:
        return fn(job)
    except Exception as e:  # noqa: BLE001 - a failing world is a result, not the sweep's end
        tb = traceback.extract_tb(e.__traceback__)
        where = f" at {Path(tb[-1].filename).name}:{tb[-1].lineno}" if tb else ""
        return {"error": f"{type(e).__name__}: {e}{where}"}


class _Sink:
    """The results file, appended one record at a time (flush and fsync each)."""

    def __init__(self, out):
        self.fh = None
        if out is not None:
            path = Path(out)
            path.parent.mkdir(parents=True, exist_ok=True)
            if path.exists():
                data = path.read_bytes()
                if data and not data.endswith(b"\n"):  # a record torn by a kill: cut it (its job runs again)
                    os.truncate(path, data.rfind(b"\n") + 1)
            self.fh = open(path, "a")

    def write(self, rec):
        if self.fh is not None:
            self.fh.write(json.dumps(rec, sort_keys=True, allow_nan=True) + "\n")
            self.fh.flush()
            os.fsync(self.fh.fileno())

    def close(self):
        if self.fh is not None:
            self.fh.close()


class _Progress:
    """One line per `every` seconds (and at the end): done/total, rate, time left."""

    def __init__(self, total, stream, every=10.0):
        self.total, self.stream, self.every = total, stream, every
        self.t0 = self.last = time.monotonic()
        self.done = 0

    def step(self, force=False):
        self.done += 0 if force else 1
        now = time.monotonic()
        if self.stream is None or not (force or now - self.last >= self.every):
            return
        self.last = now
        rate = self.done / max(now - self.t0, 1e-9) * 60.0
        left = (self.total - self.done) / rate * 60.0 if rate > 0 else math.inf
        print(
            f"sweep: {self.done}/{self.total} done, {rate:.1f} per minute, {left:.0f} s left"
            if math.isfinite(left)
            else f"sweep: {self.done}/{self.total} done",
            file=self.stream,
            flush=True,
        )


def _todo(jobs, out):
    """[(key, job)] to run (not in out's file, each key once), and the records already done."""
    if not isinstance(jobs, (list, tuple)):
        raise SweepError("jobs must be a list of dicts")
    done = load(out) if out is not None else {}
    todo, seen = [], set()
    for job in jobs:
        if not isinstance(job, dict):
            raise SweepError(f"a job is not a dict: {job!r:.200}")
        k = job_key(job)
        if k not in done and k not in seen:
            seen.add(k)
            todo.append((k, job))
    return todo, done


def _run_serial(fn, todo, sink, prog):
    for k, job in todo:
        rec = {"key": k, "job": job, "result": _call(fn, job)}
        sink.write(rec)
        prog.step()
        yield rec


def _client(address, workers, timeout=20.0):
    """A distributed Client: to the scheduler at address (waiting at most timeout seconds), or to a
    LocalCluster of `workers` single-threaded worker processes (default: this machine's cores)."""
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise SweepError("Dask distributed is not installed (pip install 'contactgen[sim]')") from None
    if address is not None:
        try:
            return Client(address, timeout=f"{timeout}s"), None
        except (OSError, TimeoutError) as e:
            raise SweepError(f"no Dask scheduler at {address}: {e}") from None
    n = workers or os.cpu_count() or 1
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None)
    return Client(cluster), cluster


def _run_dask(fn, todo, sink, prog, address, workers, timeout):
    from distributed import as_completed

    client, cluster = _client(address, workers, timeout)
    try:
        futures = {client.submit(_call, fn, job, key=f"sweep-{k}", pure=False): (k, job) for k, job in todo}
        for fut in as_completed(futures):
            k, job = futures[fut]
            rec = {"key": k, "job": job, "result": fut.result()}
            sink.write(rec)
            prog.step()
            yield rec
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def run(jobs, fn, out=None, address=None, workers=None, progress=sys.stderr, every=10.0, timeout=20.0):
    """Run fn over the jobs not yet in `out`; returns every record ({"key", "job", "result"}),
    those from the file first, in the jobs' order. workers=0: in this process, serially;
    else on Dask distributed (address: a scheduler; none: a LocalCluster of `workers` processes)."""
    todo, done = _todo(jobs, out)
    sink, prog = _Sink(out), _Progress(len(todo), progress, every)
    try:
        if workers == 0 and address is None:
            new = list(_run_serial(fn, todo, sink, prog))
        else:
            new = list(_run_dask(fn, todo, sink, prog, address, workers, timeout)) if todo else []
    finally:
        sink.close()
    prog.step(force=True)
    by_key = dict(done)
    by_key.update((r["key"], r) for r in new)
    return [by_key[job_key(j)] for j in jobs if job_key(j) in by_key]


def get(job, key):
    """job's value at a dotted key ("world.friction": job["world"]["friction"]; absent: None)."""
    v = job
    for part in key.split("."):
        if not isinstance(v, dict) or part not in v:
            return None
        v = v[part]
    return v


def expand(spec):
    """Jobs from a spec: a list of jobs as they are, or {"base": job, "grid": {dotted key: [values]}}
    (every combination, the last key varying fastest), or {"base": job, "samples": [{dotted key:
    value}, ...]} (each sample over the base)."""
    import copy
    import itertools

    if isinstance(spec, list):
        return spec
    if not isinstance(spec, dict) or "base" not in spec or not isinstance(spec["base"], dict):
        raise SweepError('a sweep spec is a list of jobs or {"base": job, "grid": ...} / {"samples": ...}')
    grid, samples = spec.get("grid", {}), spec.get("samples")
    if not isinstance(grid, dict) or any(not isinstance(v, list) or not v for v in grid.values()):
        raise SweepError("grid: each dotted key takes a non-empty list of values")
    combos = [dict(zip(grid, vals)) for vals in itertools.product(*grid.values())] if samples is None else samples
    if not isinstance(combos, list) or any(not isinstance(c, dict) for c in combos):
        raise SweepError("samples: a list of {dotted key: value}")
    jobs = []
    for c in combos:
        job = copy.deepcopy(spec["base"])
        for key, v in c.items():
            node, parts = job, key.split(".")
            for part in parts[:-1]:
                node = node.setdefault(part, {})
                if not isinstance(node, dict):
                    raise SweepError(f"{key}: {part} is not a table of the base job")
            node[parts[-1]] = v
        jobs.append(job)
    return jobs


def plot_map(records, x, y, path, verdict="passed", title=None):
    """A map figure: the jobs' x against their y (dotted keys), each cell the fraction of its records whose result's
    `verdict` is true (green 1 .. red 0; an error counts as a failure), the counts written in."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cells = {}
    for r in records:
        key = (get(r["job"], x), get(r["job"], y))
        ok = bool(r["result"].get(verdict)) and "error" not in r["result"]
        a, n = cells.get(key, (0, 0))
        cells[key] = (a + ok, n + 1)
    xs = sorted({k[0] for k in cells}, key=str)
    ys = sorted({k[1] for k in cells}, key=str)
    fig, ax = plt.subplots(figsize=(1.0 + 0.9 * len(xs), 1.0 + 0.6 * len(ys)))
    grid = [[cells[(a, b)][0] / cells[(a, b)][1] if (a, b) in cells else float("nan") for a in xs] for b in ys]
    ax.imshow(grid, cmap="RdYlGn", vmin=0, vmax=1, aspect="auto", origin="lower")
    for (a, b), (k, n) in cells.items():
        ax.text(xs.index(a), ys.index(b), f"{k}/{n}", ha="center", va="center", fontsize=8)
    ax.set_xticks(range(len(xs)), [str(v) for v in xs])
    ax.set_yticks(range(len(ys)), [str(v) for v in ys])
    ax.set_xlabel(x)
    ax.set_ylabel(y)
    ax.set_title(title or f"{verdict}: {x} x {y}")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
