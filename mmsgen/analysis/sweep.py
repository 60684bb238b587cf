"""Design studies: a model's eigenvalues over a grid of parameters, or simulations from sampled
initial conditions, in parallel on dask.distributed.

The parameters are run-time inputs of the generated C, so a sweep never regenerates or recompiles:
the client ships the emitted C (not a path) and each worker process builds its module once, from its
own cache, then evaluates batches of points. Each task is a batch of points, so the scheduler's
overhead stays small; results are put back in the order of the grid index, and every sample's
random draws come from a generator seeded by (seed, point index, sample index). The table is
therefore the same, serial or distributed, whatever the number of workers or the order in which
tasks finish, and when a worker dies and Dask reruns its tasks.

Tasks are plain functions of picklable arguments (``ModelSpec``, lists of points), so any
executor runs them: ``run_serial`` in this process, ``run_dask`` on a LocalCluster or an existing
scheduler.
"""
from __future__ import annotations

import hashlib
import json
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from mmsgen import __version__
from mmsgen.core.errors import StatusError, UsageError

# -- what the workers receive ----------------------------------------------------------------------


@dataclass(frozen=True)
class ModelSpec:
    """Everything a worker needs to evaluate the model, with no shared file system: the model file's
    text (for initial states) and the emitted C with its description."""
    key: str            # sha256 of all the rest
    yaml_name: str
    yaml_text: str
    prefix: str
    meta_json: str
    c_text: str
    h_text: str

    @staticmethod
    def of(cm) -> "ModelSpec":
        src = Path(cm.model.source)
        d, prefix = cm.gen.directory, cm.prefix
        parts = dict(yaml_name=src.name, yaml_text=src.read_text(), prefix=prefix,
                     meta_json=json.dumps(cm.meta, sort_keys=True),
                     c_text=(d / f"{prefix}.c").read_text(), h_text=(d / f"{prefix}.h").read_text())
        key = hashlib.sha256(json.dumps(parts, sort_keys=True).encode()).hexdigest()[:20]
        return ModelSpec(key=key, **parts)


_MODULES: dict = {}      # per process: ModelSpec.key -> CompiledModel
BUILDS = {"count": 0}    # modules made in this process (a worker makes one per model)


def compiled(spec: ModelSpec):
    """The compiled model of ``spec`` in this process, made on first use."""
    cm = _MODULES.get(spec.key)
    if cm is None:
        from mmsgen.codegen.generate import Generated
        from mmsgen.runtime.compiled import CompiledModel
        from mmsgen.runtime.build import build, cache_dir
        from mmsgen.model.loader import load_model
        from mmsgen.core.files import atomic_write, private_directory
        directory = private_directory(cache_dir("sweep") / spec.key)
        for name, text in ((spec.yaml_name, spec.yaml_text), (f"{spec.prefix}.c", spec.c_text),
                           (f"{spec.prefix}.h", spec.h_text)):
            path = directory / name
            if path.is_symlink() or not path.exists() or path.read_text() != text:
                atomic_write(path, text.encode())
        meta = json.loads(spec.meta_json)
        model = load_model(directory / spec.yaml_name)
        cm = CompiledModel(Generated(directory, spec.prefix, meta), build(directory, meta), model)
        _MODULES[spec.key] = cm
        BUILDS["count"] += 1
    return cm


# -- the study --------------------------------------------------------------------------------------


@dataclass
class Study:
    """One sweep: a parameter grid (possibly empty: the defaults), and either speeds (eigenvalue
    mode) or sampled initial conditions (sample mode)."""
    grid: list                          # [(parameter, [values])], the last varying fastest
    params: dict = field(default_factory=dict)      # parameters held fixed (the grid overrides them)
    speeds: list = field(default_factory=list)
    init: list = field(default_factory=list)        # [(initial value name, Distribution)]
    fixed: dict = field(default_factory=dict)       # initial values held fixed in sample mode
    samples: int = 0
    seed: int = 0
    duration: float = 5.0
    step: float = 0.005
    stepper: str = "rk4"
    bound: float = 1.0                  # |bound_output| above this is a fall
    bound_output: str = "roll"

    @property
    def mode(self) -> str:
        return "samples" if self.init else "eig"

    def points(self) -> list:
        """(index, {parameter: value}) for every grid point, in grid-index order."""
        return [(i, self.point(i)) for i in range(self.n_points())]

    def n_points(self) -> int:
        return math.prod(len(values) for _, values in self.grid)

    def point(self, index: int) -> dict:
        """The parameters of grid point ``index`` (the last axis varying fastest), made on demand."""
        pars, rest = {}, index
        for name, values in reversed(self.grid):
            rest, k = divmod(rest, len(values))
            pars[name] = values[k]
        return {**self.params, **dict(reversed(list(pars.items())))}

    def n_tasks(self) -> int:
        return self.n_points() * (1 if self.mode == "eig" else self.samples)

    def task(self, j: int) -> tuple:
        """Unit of work ``j``: a grid point (eig) or a (grid point, sample) pair, in table order."""
        if self.mode == "eig":
            return (j, self.point(j), None)
        i, k = divmod(j, self.samples)
        return (i, self.point(i), k)

    def tasks(self, start: int = 0, stop: int | None = None) -> list:
        """The units of work ``start`` to ``stop`` (default: all), made on demand."""
        return [self.task(j) for j in range(start, self.n_tasks() if stop is None else stop)]

    def describe(self) -> dict:
        return {"mode": self.mode, "grid": [[n, list(v)] for n, v in self.grid], "params": self.params,
                "speeds": list(self.speeds),
                "init": [[n, str(d)] for n, d in self.init], "fixed": self.fixed, "samples": self.samples,
                "seed": self.seed, "duration": self.duration, "step": self.step, "stepper": self.stepper,
                "bound": self.bound, "bound_output": self.bound_output}


MAX_ROWS = 1_000_000   # rows of one sweep's table (written as they come: TableStream; a spill of ~1 kB a row)


def check_size(study: Study) -> None:
    """Refuse, before anything is computed or allocated, a study whose table would exceed MAX_ROWS:
    the grid's points (the product of its axes, counted exactly) times the speeds or the samples."""
    points = study.n_points()
    per, what = (len(study.speeds), "speeds") if study.mode == "eig" else (study.samples, "samples")
    rows = points * max(per, 1)
    if rows > MAX_ROWS:
        axes = " x ".join(f"{len(v):,}" for _, v in study.grid) or "1"
        raise UsageError(f"the sweep would have {rows:,} rows ({axes} grid points x {max(per, 1):,} {what}), more "
                         f"than the {MAX_ROWS:,} one sweep may have: coarsen the grid or split the study")


def check(study: Study, cm) -> None:
    """Refuse a study the model cannot run, before any work is sent anywhere."""
    for name in study.params:
        if name not in cm.param_names:
            raise UsageError(f"-p: unknown parameter '{name}' (parameters: {', '.join(cm.param_names)})")
    for name, values in study.grid:
        if name not in cm.param_names:
            raise UsageError(f"--grid: unknown parameter '{name}' (parameters: {', '.join(cm.param_names)})")
        if not values:
            raise UsageError(f"--grid {name}: no values")
    names = [n for n, _ in study.grid]
    if len(set(names)) != len(names):
        raise UsageError("--grid: a parameter is swept twice")
    if study.mode == "eig":
        if cm.interface.speed is None:
            raise UsageError("the model declares no 'speed' velocity, so it has no eigenvalues against speed")
        if not study.speeds:
            raise UsageError("--speed is needed without --initial-dist")
        return
    allowed = cm.initial_names()
    for name in [n for n, _ in study.init] + list(study.fixed):
        if name not in allowed:
            raise UsageError(f"--initial-dist/--initial: unknown initial value '{name}' (allowed: {', '.join(sorted(allowed))})")
    if study.samples < 1:
        raise UsageError("--samples must be at least 1 with --initial-dist")
    if study.bound_output not in cm.outputs:
        raise UsageError(f"--bound-output: unknown output '{study.bound_output}' (outputs: {', '.join(cm.outputs)})")
    if not (study.duration > 0 and study.step > 0 and study.duration / study.step <= 1e7):
        raise UsageError("--duration and --dt must be positive, with at most 1e7 steps")
    if not study.bound > 0:
        raise UsageError("--bound must be positive")


def draw(study: Study, index: int, sample: int) -> dict:
    """The initial values of one sample: fixed ones, then one draw of each distribution from a
    generator seeded by (seed, point, sample), so a sample never depends on where it runs."""
    rng = np.random.default_rng([study.seed, index, sample])
    values = dict(study.fixed)
    for name, dist in study.init:
        values[name] = float(dist.sample(rng, 1)[0])
    return values


# -- the work of one task ---------------------------------------------------------------------------


def eig_point(cm, index, pars, speeds) -> dict:
    from mmsgen.analysis import linear
    p = cm.parameters(pars)
    start = cm.evaluations
    try:
        evs, _bounds, ranges, _ = linear.stability(cm, speeds, p)
        error = ""
    except (StatusError, ValueError, np.linalg.LinAlgError) as exc:
        evs, ranges, error = [], [], " ".join(str(exc).split())
    return {"index": index, "params": pars, "eigenvalues": [[(float(e.real), float(e.imag)) for e in ev] for ev in evs],
            "ranges": ranges, "error": error, "evaluations": cm.evaluations - start}


SAMPLE_CHUNK = 250       # steps integrated in C between two checks of the bound


def simulate_sample(cm, study: Study, index, pars, sample) -> dict:
    """A run from a sampled initial state, stopped at the first fall (|bound_output| > bound)."""
    p = cm.parameters(pars)
    values = draw(study, index, sample)
    start = cm.evaluations
    y_at = cm.outputs.index(study.bound_output)
    speed = cm.interface.speed
    out = {"index": index, "sample": sample, "params": pars, "values": values, "fall_time": None,
           "max_abs": 0.0, "final_speed": None, "steps": 0, "error": ""}
    try:
        x = cm.initial_state(values, p)
        steps = int(round(study.duration / study.step))
        run, pw = cm.integrator(study.stepper, p), cm.workspace(p)
        states, base, status = x[None, :], 0, 0       # states[i]: the state after base + i steps
        while True:
            # check each new state in order, as a step-by-step loop would: its status, then the bound
            n_ok = len(states)
            if n_ok:
                (y,), st = cm.batch("outputs", [states], pw)
                bad = np.flatnonzero(st)
                n_ok = int(bad[0]) if len(bad) else n_ok
                y = np.abs(y[:n_ok, y_at])
                fall = np.flatnonzero(y > study.bound)
                seen = int(fall[0]) + 1 if len(fall) else n_ok
                if seen:
                    out["max_abs"] = max(out["max_abs"], float(np.max(y[:seen])))
                if len(fall):
                    out["fall_time"] = (base + int(fall[0])) * study.step
                    out["steps"] = base + int(fall[0])
                    x = states[fall[0]]
                    break
                if n_ok < len(states):
                    out["steps"] = base + n_ok
                    raise StatusError("outputs", int(st[n_ok]))
                x = states[-1]
            if status:                                # the step from x failed
                raise StatusError(f"{study.stepper}_step", status)
            last = base + len(states) - 1
            if last == steps:
                break
            new, status = run(x, min(SAMPLE_CHUNK, steps - last), study.step)
            out["steps"] = last + len(new) - 1
            states, base = new[1:], last + 1
        if speed is not None:
            out["final_speed"] = float(x[cm.states.index(speed)]) * cm.speed_scale(p)
    except (StatusError, UsageError) as exc:
        out["error"] = " ".join(str(exc).split())
    out["evaluations"] = cm.evaluations - start
    return out


def run_batch(spec: ModelSpec, study: Study, batch) -> list:
    """A task: the points (or samples) of ``batch`` (a list of tasks, or a range of their indices,
    so that a million-point study ships no million-entry list) on this process's module."""
    cm = compiled(spec)
    if isinstance(batch, range):
        batch = [study.task(j) for j in batch]
    if study.mode == "eig":
        return [eig_point(cm, i, pars, study.speeds) for i, pars, _ in batch]
    return [simulate_sample(cm, study, i, pars, k) for i, pars, k in batch]


# -- executors --------------------------------------------------------------------------------------


def batches(items, size: int) -> list:
    """``items`` (a list, or a range of task indices) in consecutive slices of ``size``."""
    return [items[k:k + size] for k in range(0, len(items), size)]


MAX_BATCH = 2000         # tasks in one batch at most: a batch's results are what one process holds


def default_batch_size(n_items: int, workers: int) -> int:
    """Enough tasks to balance the load (8 per worker), and no more, nor more than MAX_BATCH."""
    return max(1, min(MAX_BATCH, math.ceil(n_items / (8 * max(workers, 1)))))


@dataclass
class Outcome:
    results: list             # one dict per point or sample, in grid-index order
    seconds: float
    workers: int
    evaluations: int          # rhs rows evaluated (the linearisation stencils, the steppers' stages)


def _ordered(results):
    return sorted(results, key=lambda r: (r["index"], r.get("sample") or 0))


def run_serial(spec: ModelSpec, study: Study, batch_size=None, progress=None, sink=None) -> Outcome:
    """The study in this process. With ``sink`` (a callable of (batch number, results)), each
    batch's results go to it as they are made and the Outcome holds none of them."""
    t0 = time.perf_counter()
    items = range(study.n_tasks())
    done, results, evaluations = 0, [], 0
    for k, b in enumerate(batches(items, batch_size or default_batch_size(len(items), 1))):
        part = run_batch(spec, study, b)
        evaluations += sum(r["evaluations"] for r in part)
        if sink is None:
            results += part
        else:
            sink(k, part)
        done += len(b)
        if progress:
            progress(done, len(items))
    return Outcome(_ordered(results), time.perf_counter() - t0, 1, evaluations)


def connect(scheduler=None, workers=None, timeout=10.0, tls: dict | None = None, dashboard: str | None = None):
    """A dask.distributed Client: to the scheduler at ``scheduler``, or to a new LocalCluster of
    ``workers`` single-threaded processes (default: one per core).

    A LocalCluster listens on the loopback only, speaks TLS with a key pair made for it alone
    (Dask's ``Security.temporary()``, kept in memory), so another user of the machine can neither
    connect to it nor read its traffic, and serves no dashboard unless ``dashboard`` gives its
    address (Dask's scheduler always opens an HTTP listener: without a dashboard it is on a
    random loopback port with no route at all). A remote ``scheduler`` is reached with Dask's TLS
    options, ``tls`` = {"ca_file", "cert", "key"} (docs/threat-model.md)."""
    try:
        import logging
        import dask
        from distributed import Client, LocalCluster
        from distributed.security import Security
    except ImportError:
        raise UsageError("mmsgen sweep needs dask.distributed: pip install 'mmsgen[sweep]'") from None
    if scheduler:
        security = None
        if tls:
            security = Security(tls_ca_file=tls.get("ca_file"), tls_client_cert=tls.get("cert"),
                                tls_client_key=tls.get("key"), require_encryption=True)
        try:
            return Client(scheduler, timeout=f"{timeout}s", security=security)
        except Exception as exc:  # distributed raises OSError, TimeoutError or ValueError by address
            raise UsageError(f"--scheduler: cannot reach '{scheduler}' ({type(exc).__name__}: "
                             f"{' '.join(str(exc).split())[:200]})") from None
    try:
        security = Security.temporary()
    except ImportError:
        raise UsageError("mmsgen sweep's local cluster needs cryptography (TLS): pip install 'mmsgen[sweep]'") from None
    n = workers or os.cpu_count() or 1
    routes: dict = {} if dashboard else {"distributed.scheduler.http.routes": []}
    with dask.config.set(routes):
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                               protocol="tls", security=security,
                               dashboard_address=dashboard or "127.0.0.1:0", silence_logs=logging.ERROR,
                               scheduler_kwargs=None if dashboard else {"dashboard": False})
    return Client(cluster, security=security)


def run_dask(spec: ModelSpec, study: Study, client, batch_size=None, progress=None, sink=None,
             timeout: float | None = None) -> Outcome:
    """The study on a dask.distributed Client: one task per batch (a range of task indices); the
    spec is sent once to every worker. A task lost with its worker is rerun by the scheduler; the
    results are ordered by grid index, so the table does not depend on which worker ran what.
    With ``sink``, each batch's results go to it as the batch completes, with its number;
    ``timeout`` (seconds, default none) bounds the whole study."""
    from distributed import as_completed
    n_workers = max(len(client.scheduler_info().get("workers", {})), 1)
    items = range(study.n_tasks())
    t0 = time.perf_counter()
    spec_f = client.scatter(spec, broadcast=True, hash=False)
    parts = batches(items, batch_size or default_batch_size(len(items), n_workers))
    futures = [client.submit(run_batch, spec_f, study, b, pure=False) for b in parts]
    number = {f.key: k for k, f in enumerate(futures)}
    done, results, evaluations, counted, seen = 0, [], 0, 0, set()
    for fut in as_completed(futures, timeout=timeout):
        part = fut.result()
        k = number[fut.key]
        if k in seen or len(part) != len(parts[k]):
            raise RuntimeError(f"sweep lost or duplicated work in batch {k}")
        seen.add(k)
        evaluations += sum(r["evaluations"] for r in part)
        counted += len(part)
        futures[k] = None               # the last reference: Dask forgets the batch's result on its worker
        if sink is None:
            results += part
        else:
            sink(k, part)
        done += len(parts[k])
        if progress:
            progress(done, len(items))
    if counted != len(items):
        raise RuntimeError(f"sweep lost or duplicated work: {counted} results for {len(items)} items")
    return Outcome(_ordered(results), time.perf_counter() - t0, n_workers, evaluations)


# -- the table --------------------------------------------------------------------------------------


def execute(spec: ModelSpec, study: Study, batch_size=None, progress=None, sink=None, *, serial=False,
            scheduler=None, workers=None, connect_timeout=10.0, tls: dict | None = None,
            dashboard: str | None = None) -> Outcome:
    """The study run as ``mmsgen sweep`` asks: in this process (``serial``), or on Dask, the cluster
    at ``scheduler`` or a LocalCluster of ``workers`` made for it (:func:`connect`) and closed after
    it; the client is closed either way."""
    if serial:
        return run_serial(spec, study, batch_size, progress, sink=sink)
    client = connect(scheduler, workers, connect_timeout, tls=tls, dashboard=dashboard)
    try:
        return run_dask(spec, study, client, batch_size, progress, sink=sink)
    finally:
        cluster = client.cluster
        client.close()
        if cluster is not None and not scheduler:
            cluster.close()


def n_eigenvalues(results) -> int:
    return max((len(ev) for r in results for ev in r["eigenvalues"]), default=0)


def table(study: Study, outcome: Outcome, n_ev: int | None = None) -> dict:
    """Tidy columns: one row per grid point and speed (eig), or per sample; ``n_ev`` eigenvalue
    columns (default: as many as the results have)."""
    names = [n for n, _ in study.grid]
    cols: dict = {"point": []}
    for n in names:
        cols[n] = []
    if study.mode == "eig":
        n_ev = n_eigenvalues(outcome.results) if n_ev is None else n_ev
        extra = ["speed", "max_real", "stable"] + [f"ev{k}_{part}" for k in range(n_ev) for part in ("re", "im")]
        extra += ["stable_from", "stable_to", "stable_width", "n_stable_ranges", "error"]
        for c in extra:
            cols[c] = []
        for r in outcome.results:
            ranges = r["ranges"]
            for j, v in enumerate(study.speeds):
                cols["point"].append(r["index"])
                for n in names:
                    cols[n].append(r["params"][n])
                cols["speed"].append(v)
                ev = r["eigenvalues"][j] if r["eigenvalues"] else []
                cols["max_real"].append(max(e[0] for e in ev) if ev else None)
                cols["stable"].append(bool(ev) and max(e[0] for e in ev) < 0)
                for k in range(n_ev):
                    cols[f"ev{k}_re"].append(ev[k][0] if k < len(ev) else None)
                    cols[f"ev{k}_im"].append(ev[k][1] if k < len(ev) else None)
                cols["stable_from"].append(ranges[0][0] if ranges else None)
                cols["stable_to"].append(ranges[-1][1] if ranges else None)
                cols["stable_width"].append(float(sum(b - a for a, b in ranges)) if not r["error"] else None)
                cols["n_stable_ranges"].append(len(ranges))
                cols["error"].append(r["error"])
        return cols
    init_names = [n for n, _ in study.init]
    for c in ["sample"] + init_names + ["stayed_up", "fall_time", "max_abs_" + study.bound_output, "final_speed",
                                        "steps", "error"]:
        cols[c] = []
    for r in outcome.results:
        cols["point"].append(r["index"])
        for n in names:
            cols[n].append(r["params"][n])
        cols["sample"].append(r["sample"])
        for n in init_names:
            cols[n].append(r["values"][n])
        cols["stayed_up"].append(r["fall_time"] is None and not r["error"])
        cols["fall_time"].append(r["fall_time"])
        cols["max_abs_" + study.bound_output].append(r["max_abs"])
        cols["final_speed"].append(r["final_speed"])
        cols["steps"].append(r["steps"])
        cols["error"].append(r["error"])
    return cols


def metadata(cm, study: Study) -> dict:
    from mmsgen.codegen.generate import generator_fingerprint
    return {"mmsgen_version": __version__, "generator": generator_fingerprint(), "model": cm.interface.model,
            "model_sha256": cm.interface.source_hash, "study": json.dumps(study.describe(), sort_keys=True)}


def _format(path: Path, fmt=None) -> str:
    return fmt or ("csv" if path.suffix.lower() == ".csv" else "parquet")


def _writer(path: Path, fmt: str, sch):
    """A pyarrow writer of tables of schema ``sch`` into ``path``: Parquet, or CSV."""
    if fmt == "csv":
        import pyarrow.csv as pacsv
        return pacsv.CSVWriter(str(path), sch)
    import pyarrow.parquet as pq
    return pq.ParquetWriter(str(path), sch)


def _write_sidecar(path: Path, fmt: str, meta: dict) -> None:
    """CSV keeps the metadata in <name>.json beside it (Parquet has it in its schema)."""
    if fmt == "csv":
        path.with_suffix(".json").write_text(json.dumps(meta, indent=1, sort_keys=True) + "\n")


def write_table(cols: dict, meta: dict, path, fmt=None) -> Path:
    """Parquet (with ``meta`` in the schema's metadata) or, for .csv or fmt='csv', CSV with ``meta``
    in a sidecar <name>.json: the table of :func:`table` at once (``mmsgen sweep`` streams it with
    :class:`TableStream`)."""
    import pyarrow as pa
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fmt = _format(path, fmt)
    tbl = pa.table(cols).replace_schema_metadata({k: str(v) for k, v in meta.items()})
    writer = _writer(path, fmt, tbl.schema)
    try:
        writer.write_table(tbl)
    finally:
        writer.close()
    _write_sidecar(path, fmt, meta)
    return path


class PointValues:
    """One value per grid point for the figure, gathered table part by table part: the width of the
    stable speed range (eig), or the fraction of samples that stayed up (samples; a point's
    samples may span two parts)."""

    def __init__(self, study: Study):
        self.eig = study.mode == "eig"
        self._width: dict = {}
        self._ups: dict = {}            # point -> [runs that fell, runs that stayed up]

    def add(self, cols: dict) -> None:
        if self.eig:
            self._width.update(zip(cols["point"], cols["stable_width"]))
            return
        for pt, up in zip(cols["point"], cols["stayed_up"]):
            self._ups.setdefault(pt, [0, 0])[bool(up)] += 1

    def values(self) -> dict:
        if self.eig:
            return dict(self._width)
        return {pt: n_up / (n_down + n_up) for pt, (n_down, n_up) in self._ups.items()}


def schema(study: Study, n_ev: int, meta: dict):
    """The table's column types, fixed before its first row is written (a batch whose column is all
    None would otherwise be typed null, and the next batch's doubles could not follow it)."""
    import pyarrow as pa
    ints = {"point", "n_stable_ranges", "sample", "steps"}
    bools = {"stable", "stayed_up"}
    names = list(table(study, Outcome([], 0.0, 1, 0), n_ev))
    fields = [pa.field(c, pa.int64() if c in ints else pa.bool_() if c in bools else
                       pa.string() if c == "error" else pa.float64()) for c in names]
    return pa.schema(fields, metadata={k: str(v) for k, v in meta.items()})


class TableStream:
    """The table written as the results come, in bounded memory: each batch of results is spilled
    to a file of its own (in a private temporary directory beside the table), then the table is
    written batch by batch in grid-index order, one row group each, with one schema
    (:func:`schema`) and published by one rename; ``per_point`` keeps one number per grid point
    for the figure. Parquet, or CSV (with ``meta`` in a .json beside it) for .csv or fmt='csv'."""

    def __init__(self, study: Study, path, meta: dict, fmt=None):
        import pickle
        import tempfile
        self._pickle = pickle
        self.study, self.path, self.meta = study, Path(path), meta
        self.fmt = _format(self.path, fmt)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._dir = Path(tempfile.mkdtemp(prefix=f".{self.path.name}.", dir=self.path.parent))
        self.batches: set = set()
        self.n_ev = 0
        self.rows = 0

    def add(self, k: int, results: list) -> None:
        self.n_ev = max(self.n_ev, n_eigenvalues(results)) if self.study.mode == "eig" else 0
        with open(self._dir / f"{k:09d}.pickle", "wb") as f:
            self._pickle.dump(results, f, protocol=self._pickle.HIGHEST_PROTOCOL)
        self.batches.add(k)

    def finish(self) -> tuple[Path, int, dict]:
        """Write the table; (its path, its rows, grid point -> the figure's value)."""
        import pyarrow as pa
        import shutil
        figure = PointValues(self.study)
        sch = schema(self.study, self.n_ev, self.meta)
        tmp = self._dir / ("table" + self.path.suffix)
        try:
            writer = _writer(tmp, self.fmt, sch)
            try:
                for k in sorted(self.batches):
                    with open(self._dir / f"{k:09d}.pickle", "rb") as f:
                        results = self._pickle.load(f)
                    cols = table(self.study, Outcome(results, 0.0, 1, 0), self.n_ev)
                    self.rows += len(cols["point"])
                    writer.write_table(pa.Table.from_pydict(cols, schema=sch))
                    figure.add(cols)
            finally:
                writer.close()
            _write_sidecar(self.path, self.fmt, self.meta)
            os.replace(tmp, self.path)
        finally:
            shutil.rmtree(self._dir, ignore_errors=True)
        return self.path, self.rows, figure.values()

    def discard(self) -> None:
        import shutil
        shutil.rmtree(self._dir, ignore_errors=True)


def read_table(path) -> tuple[dict, dict]:
    """(columns as lists, metadata) of a sweep table written by ``write_table``."""
    path = Path(path)
    if path.suffix.lower() == ".csv":
        import pyarrow.csv as pacsv
        tbl = pacsv.read_csv(path)
        side = path.with_suffix(".json")
        meta = json.loads(side.read_text()) if side.exists() else {}
    else:
        import pyarrow.parquet as pq
        tbl = pq.read_table(path)
        meta = {k.decode(): v.decode() for k, v in (tbl.schema.metadata or {}).items()}
    return tbl.to_pydict(), meta


def per_point(cols: dict, study: Study) -> tuple[list, dict]:
    """One value per grid point for the figure (:class:`PointValues`) of a whole table: (the points
    in order, point -> value)."""
    figure = PointValues(study)
    figure.add(cols)
    value = figure.values()
    return sorted(value), value
