"""
``biped sweep SPEC``: the adaptation envelope of paper V-B, mapped case by case.

The paper observes that the biped stops following its leader when the leader is much slower
or much faster than the gait, or turns sharply, and that in 3D the conditions cannot be
derived analytically. A sweep measures them: a spec (YAML, see ``config/sweeps/``) lays
grids or Latin hypercubes over the leader's parameters (its final speed as a multiple of the
gait's, a turn's angle and radius, its stiffness K_L and damping N_L, a push on the hand, at
once or rising). Every case is a scenario built by ``scenario_from_dict``, so it is checked
like a user's file, and walked by the in-process loop (``in_process.walk_scenario``, equal to
the DDS run). Cases run in parallel on Dask: an embedded ``LocalCluster`` on this machine's
cores, or an existing cluster (``--scheduler``).

Each finished case is appended at once to ``cases.csv`` in the output directory, one line
per case, so a sweep that is interrupted, or whose machine dies, resumes where it stopped:
the cases already in the file are skipped. A case that raises is recorded as ``crashed``; a
case whose worker dies is run again on another worker by the scheduler, and recorded as
``worker_died`` only if its workers keep dying. At the end the rows are also written as
``results.parquet`` (typed, with units), with the envelope figures and a text summary.
"""
from __future__ import annotations

import csv
from dataclasses import dataclass, field
import io
import math
import os
from pathlib import Path
import sys
import time

from biped_bringup.sweep.case import (case_payload, COLUMN_NAMES, COLUMNS, lost_case_row,
                                      outcome_class, run_case)
from biped_bringup.sweep.spec import file_digest, load_spec, PARAMETERS, SweepSpec
from biped_record.exit_codes import CommandExit

#: How long [s] to wait for an existing scheduler to answer, and for its first worker.
CONNECT_TIMEOUT = 5.0
WORKER_TIMEOUT = 30.0


class SweepError(RuntimeError):
    """The sweep cannot run (its results directory, the cluster); the message says why."""


# -- the results ------------------------------------------------------------------------------

_KINDS = {column.name: column.kind for column in COLUMNS}


def _to_text(kind: str, value) -> str:
    if kind == "float":
        return "" if value is None or math.isnan(value) else repr(float(value))
    if kind == "bool":
        return "true" if value else "false"
    return str(value)


def _from_text(kind: str, text: str):
    if kind == "float":
        return math.nan if text == "" else float(text)
    if kind == "int":
        return int(text) if text else 0
    if kind == "bool":
        if text not in ("true", "false"):
            raise ValueError(f"expected true or false, got {text!r}")
        return text == "true"
    return text


class Journal:
    """
    ``cases.csv``: one line per finished case, appended and flushed to disk as it finishes.

    Nothing finished is thus lost when the sweep stops, however it stops.

    A line is written with a single ``write`` of the whole line; a power cut can still
    leave the last one cut short, and opening the journal drops such a tail.
    """

    def __init__(self, path: Path):
        self.path = path
        self.rows = {}
        header = ",".join(COLUMN_NAMES) + "\n"
        if not path.exists() or path.stat().st_size == 0:
            path.write_text(header)
        else:
            self._read(header)
        self._file = open(path, "a", encoding="utf-8", newline="")

    def _read(self, header: str) -> None:
        content = self.path.read_text(encoding="utf-8")
        if not content.startswith(header):
            raise SweepError(f"{self.path}: its columns are not this version's "
                             f"({content.splitlines()[0][:80]}...); choose another --out")
        complete = content[:content.rfind("\n") + 1]
        if len(complete) != len(content):
            with open(self.path, "r+", encoding="utf-8") as file:
                file.truncate(len(complete.encode("utf-8")))
        for number, values in enumerate(csv.reader(io.StringIO(complete[len(header):])), 2):
            if len(values) != len(COLUMN_NAMES):
                raise SweepError(f"{self.path}: line {number} has {len(values)} fields, not "
                                 f"{len(COLUMN_NAMES)}; move the file away to start again")
            try:
                row = {name: _from_text(_KINDS[name], text)
                       for name, text in zip(COLUMN_NAMES, values)}
            except ValueError as err:
                raise SweepError(f"{self.path}: line {number}: {err}") from None
            self.rows[row["case_id"]] = row

    def append(self, row: dict) -> None:
        buffer = io.StringIO()
        csv.writer(buffer, lineterminator="\n").writerow(
            [_to_text(_KINDS[name], row[name]) for name in COLUMN_NAMES])
        self._file.write(buffer.getvalue())
        self._file.flush()
        os.fsync(self._file.fileno())
        self.rows[row["case_id"]] = row

    def close(self) -> None:
        self._file.close()


def write_parquet(rows: list, path: Path) -> None:
    """Write the rows as a typed Parquet table, each column's unit and meaning in its metadata."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    types = {"str": pa.string(), "float": pa.float64(), "int": pa.int64(),
             "bool": pa.bool_()}
    schema = pa.schema([pa.field(c.name, types[c.kind], metadata={
        "unit": c.unit, "meaning": c.meaning}) for c in COLUMNS])
    table = pa.Table.from_pylist(rows, schema=schema)
    temporary = path.with_suffix(".parquet.partial")
    pq.write_table(table, temporary)
    temporary.replace(path)


def read_results(out: str | Path) -> list:
    """Read the rows of a sweep's results directory (its journal, which is always complete)."""
    journal_path = Path(out) / "cases.csv"
    if not journal_path.exists():
        raise SweepError(f"{out}: no cases.csv (not a sweep's results directory)")
    journal = Journal(journal_path)
    journal.close()
    return list(journal.rows.values())


# -- progress ---------------------------------------------------------------------------------

def _duration_text(seconds: float) -> str:
    seconds = int(round(seconds))
    return f"{seconds // 60}m{seconds % 60:02d}s" if seconds >= 60 else f"{seconds}s"


class Progress:
    """
    A progress line on stderr: cases done, failures so far, elapsed time and time left.

    On a terminal it redraws one line; otherwise it prints a line every 5% or 30 s.
    """

    def __init__(self, total: int, skipped: int, stream=None, enabled: bool = True):
        self.total, self.done, self.failed, self.not_followed = total, 0, 0, 0
        self.skipped = skipped
        self.stream = stream or sys.stderr
        self.enabled = enabled
        self.tty = enabled and hasattr(self.stream, "isatty") and self.stream.isatty()
        self.started = time.monotonic()
        self._printed_at, self._printed_done = 0.0, -1

    def add(self, row: dict) -> None:
        self.done += 1
        self.failed += row["outcome"] != "completed"
        self.not_followed += not row["followed"]
        self.show()

    def text(self) -> str:
        elapsed = time.monotonic() - self.started
        left = (f"about {_duration_text(elapsed / self.done * (self.total - self.done))} "
                "left" if self.done else "time left: after the first case")
        width = 24
        filled = width * self.done // max(self.total, 1)
        return (f"biped sweep: [{'#' * filled}{'.' * (width - filled)}] {self.done}/"
                f"{self.total} cases, {self.failed} failed, {self.not_followed} not "
                f"followed, {_duration_text(elapsed)} elapsed, {left}")

    def show(self, force: bool = False) -> None:
        if not self.enabled:
            return
        now = time.monotonic()
        if self.tty:
            if force or now - self._printed_at >= 0.5 or self.done != self._printed_done:
                self.stream.write("\r" + self.text() + "\033[K")
                self.stream.flush()
                self._printed_at, self._printed_done = now, self.done
            return
        step = max(1, self.total // 20)
        if self.done != self._printed_done and (force or self.done % step == 0
                                                or self.done == self.total
                                                or now - self._printed_at >= 30.0):
            print(self.text(), file=self.stream, flush=True)
            self._printed_at, self._printed_done = now, self.done

    def close(self) -> None:
        if self.enabled and self.tty:
            self.stream.write("\n")
            self.stream.flush()


# -- running ----------------------------------------------------------------------------------

def _say(text: str, quiet: bool = False) -> None:
    if not quiet:
        print(text, file=sys.stderr, flush=True)


def _run_serial(payloads, record) -> None:
    for payload in payloads:
        record(run_case(payload))


def _probe_worker() -> dict:
    """Probe what a worker can run: import the sweep's code and find the default gait."""
    from biped_controller.gait_file import default_gait_file

    return {"python": sys.version.split()[0], "gait_digest": file_digest(
        str(default_gait_file()))}


def _run_on_dask(client, payloads, record, progress, quiet: bool) -> None:
    from distributed import wait
    from distributed.client import FutureCancelledError

    futures = {}
    for payload in payloads:
        future = client.submit(run_case, payload, key=f"biped-case-{payload['case_id']}",
                               pure=False)
        futures[future] = payload
    pending = set(futures)
    quiet_since = None
    while pending:
        try:
            finished, pending = wait(pending, timeout=1.0, return_when="FIRST_COMPLETED")
        except TimeoutError:
            finished = set()
        for future in finished:
            payload = futures.pop(future)
            if future.status == "finished":
                record(future.result())
                continue
            try:
                error = future.exception()
            except FutureCancelledError as err:
                raise SweepError(f"the cluster cancelled case {payload['case_id']} (lost "
                                 f"the scheduler?): {err}") from None
            if type(error).__name__ == "KilledWorker":
                record(lost_case_row(payload, "worker_died", str(error)))
            else:
                record(lost_case_row(payload, "crashed", f"{type(error).__name__}: {error}"))
        progress.show()
        workers = len(client.nthreads()) if pending else 1
        if workers == 0:
            quiet_since = quiet_since or time.monotonic()
            if time.monotonic() - quiet_since > WORKER_TIMEOUT:
                raise SweepError(f"the cluster has had no worker for {WORKER_TIMEOUT:g} s; "
                                 "start some (`dask worker ADDRESS --nthreads 1`) and run "
                                 "the same command again to resume")
        else:
            quiet_since = None


def connect(scheduler: str, timeout: float = CONNECT_TIMEOUT):
    """
    Connect a client to the scheduler at ``scheduler``.

    The scheduler must answer within ``timeout`` [s] and have a worker that runs this
    project's code within WORKER_TIMEOUT.
    """
    from distributed import Client

    address = scheduler if "://" in scheduler else f"tcp://{scheduler}"
    try:
        client = Client(address, timeout=timeout)
    except (OSError, TimeoutError) as err:
        raise SweepError(f"--scheduler {scheduler}: no Dask scheduler answered within "
                         f"{timeout:g} s ({' '.join(str(err).split())}); start one with "
                         "`dask scheduler`, or leave out --scheduler to run on this "
                         "machine's cores") from None
    except ValueError as err:
        raise SweepError(f"--scheduler {scheduler}: not an address ({err}); expected "
                         "tcp://HOST:PORT") from None
    try:
        client.wait_for_workers(1, timeout=WORKER_TIMEOUT)
    except TimeoutError:
        client.close()
        raise SweepError(f"--scheduler {scheduler}: the scheduler answers but has no worker "
                         f"after {WORKER_TIMEOUT:g} s; start some with `dask worker "
                         f"{address} --nthreads 1`") from None
    return client


def local_cluster(workers: int):
    """
    Start an embedded cluster on this machine, on loopback only, without a dashboard.

    It has ``workers`` processes of one thread each (the walk is pure Python, so threads
    would only take turns).
    """
    import logging

    from distributed import Client, LocalCluster

    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                           host="127.0.0.1", dashboard_address=None,
                           silence_logs=logging.ERROR)
    return cluster, Client(cluster)


def default_workers() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") \
        else os.cpu_count() or 1


@dataclass
class SweepReport:
    """
    What a sweep did.

    Cases in the spec, found done, run now; the rows in spec order; the files written; the
    wall time [s] of the run.
    """

    total: int
    skipped: int
    ran: int
    rows: list
    files: list
    wall_time: float
    envelope: list = field(default_factory=list)


def run_sweep(spec: SweepSpec, out: str | Path, *, workers: int | None = None,
              scheduler: str | None = None, serial: bool = False, client=None,
              retry_crashed: bool = False, figures: bool = True, quiet: bool = False,
              on_row=None) -> SweepReport:
    """
    Run the cases of ``spec`` not yet in ``out/cases.csv`` and write the results.

    serial: in this process, one after another, without Dask; client: an existing
    ``distributed.Client`` to use (else ``scheduler``'s, else an embedded cluster of
    ``workers`` processes, one per core by default); retry_crashed: run again the cases
    recorded as crashed or worker_died; on_row(row): called after each case is recorded.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    if spec.text and not (out / "spec.yaml").exists():
        (out / "spec.yaml").write_text(spec.text)
    journal = Journal(out / "cases.csv")
    started = time.perf_counter()
    try:
        redo = ("crashed", "worker_died") if retry_crashed else ()
        todo = [case for case in spec.cases if case.case_id not in journal.rows
                or journal.rows[case.case_id]["outcome"] in redo]
        skipped = len(spec.cases) - len(todo)
        progress = Progress(len(todo), skipped, enabled=not quiet)

        def record(row):
            journal.append(row)
            progress.add(row)
            if on_row is not None:
                on_row(row)

        payloads = [case_payload(spec, case) for case in todo]
        if skipped:
            _say(f"biped sweep: {skipped} of {len(spec.cases)} cases already in "
                 f"{journal.path}; running the other {len(todo)}", quiet)
        if payloads and serial:
            _say(f"biped sweep: {len(payloads)} cases, one after another in this process",
                 quiet)
            _run_serial(payloads, record)
        elif payloads:
            cluster = None
            if client is not None:
                own_client = False
            elif scheduler:
                client, own_client = connect(scheduler), True
            else:
                count = workers or default_workers()
                _say(f"biped sweep: starting a local Dask cluster of {count} worker "
                     f"process{'es' if count > 1 else ''} on 127.0.0.1", quiet)
                cluster, client = local_cluster(count)
                own_client = True
            try:
                probes = client.run(_probe_worker)
                digest = _probe_worker()["gait_digest"]
                if spec.gait == "default" and any(
                        probe["gait_digest"] != digest for probe in probes.values()):
                    raise SweepError("the workers' default gait differs from this "
                                     "machine's; install the same commit on every host")
                _say(f"biped sweep: {len(payloads)} cases on {len(probes)} workers "
                     f"({client.scheduler.address})", quiet)
                _run_on_dask(client, payloads, record, progress, quiet)
            finally:
                if own_client:
                    client.close()
                if cluster is not None:
                    cluster.close()
        progress.show(force=True)
        progress.close()
    finally:
        journal.close()
    wall = time.perf_counter() - started
    rows = [journal.rows[case.case_id] for case in spec.cases if case.case_id in journal.rows]
    files = [out / "cases.csv"]
    write_parquet(rows, out / "results.parquet")
    files.append(out / "results.parquet")
    envelope = describe_envelope(spec, rows)
    (out / "envelope.txt").write_text("\n".join(envelope) + "\n")
    files.append(out / "envelope.txt")
    if figures:
        from biped_bringup.sweep.figures import make_sweep_figures

        files += make_sweep_figures(spec, rows, out)
    return SweepReport(len(spec.cases), skipped, len(todo), rows, files, wall, envelope)


# -- what the results say ---------------------------------------------------------------------

def describe_envelope(spec: SweepSpec, rows: list) -> list:
    """
    Describe the envelope of every grid of ``spec`` in lines of text.

    Each grid gets a heading (its axes, its fixed parameters, how many cases ended each
    way), then:

    - one axis: the band of values followed, and what ended the cases just outside it;
    - two axes of a full grid: that band along one axis (speed_ratio if swept, else the
      first) at each value of the other;
    - more axes, or a Latin hypercube: the range of each axis over the followed cases.
    """
    by_id = {row["case_id"]: row for row in rows}
    lines = []
    for grid in spec.grids:
        cells = [(spec.by_id[i].parameters, by_id.get(i)) for i in grid.case_ids]
        ran = [(p, row) for p, row in cells if row is not None]
        lines.append(_grid_heading(grid, cells, ran))
        if not ran:
            continue
        if grid.kind == "grid" and len(grid.axes) == 1:
            lines.append("  " + _band(spec, grid.axes[0], ran))
        elif grid.kind == "grid" and len(grid.axes) == 2:
            line_axis = "speed_ratio" if "speed_ratio" in grid.axes else grid.axes[0]
            other = grid.axes[1] if grid.axes[0] == line_axis else grid.axes[0]
            for value in sorted({p[other] for p, _ in ran}):
                lines.append(f"  {other} = {_value(other, value)}: " + _band(
                    spec, line_axis, [(p, row) for p, row in ran if p[other] == value]))
        else:
            followed = [p for p, row in ran if row["followed"]]
            for axis in grid.axes:
                lines.append(f"  {axis}: " + (
                    f"followed from {_value(axis, min(p[axis] for p in followed))} to "
                    f"{_value(axis, max(p[axis] for p in followed))} (sampled "
                    f"{_value(axis, min(p[axis] for p, _ in ran))} to "
                    f"{_value(axis, max(p[axis] for p, _ in ran))})"
                    if followed else "followed nowhere"))
    return lines


def _value(axis: str, value: float) -> str:
    unit = PARAMETERS[axis].unit
    return f"{value:g}" if unit == "-" else f"{value:g} {unit}"


def _grid_heading(grid, cells: list, ran: list) -> str:
    counts = {}
    for _, row in ran:
        counts[outcome_class(row)] = counts.get(outcome_class(row), 0) + 1
    fixed = "".join(f", {name} = {_value(name, value)}" for name, value in grid.fixed.items())
    kind = "" if grid.kind == "grid" else f"{grid.kind}, "
    outcomes = ", ".join(f"{count} {name}" for name, count in
                         sorted(counts.items(), key=lambda kv: (-kv[1], kv[0])))
    missing = len(cells) - len(ran)
    return (f"{grid.name}: {' x '.join(grid.axes)} ({kind}{len(cells)} cases{fixed}): "
            + (outcomes or "none run") + (f"; {missing} not run" if missing and ran else ""))


def _band(spec: SweepSpec, axis: str, cells: list) -> str:
    """
    Return the band of ``axis`` over which ``cells`` (parameters, row) were followed.

    With what ended the cases just below and above it and any inside it that were not.
    """
    line = sorted(((p[axis], row) for p, row in cells), key=lambda cell: cell[0])
    followed = [value for value, row in line if row["followed"]]
    if not followed:
        return f"followed at no {axis} (" + ", ".join(
            f"{value:g}: {outcome_class(row)}" for value, row in line) + ")"
    low, high = min(followed), max(followed)
    if low < high:
        text = f"followed for {axis} {_value(axis, low)} to {_value(axis, high)}"
        if axis == "speed_ratio":
            text += f" ({low * spec.gait_speed:.3f} to {high * spec.gait_speed:.3f} m/s)"
    else:
        text = f"followed at {axis} {_value(axis, low)} only"
    below = [(value, row) for value, row in line if value < low]
    above = [(value, row) for value, row in line if value > high]
    gaps = [value for value, row in line if low < value < high and not row["followed"]]
    if below:
        text += f"; below, {_edge(*below[-1])}"
    if above:
        text += f"; above, {_edge(*above[0])}"
    if gaps:
        text += f"; not followed inside the band at {', '.join(f'{v:g}' for v in gaps)}"
    return text


def _edge(value: float, row: dict) -> str:
    what = outcome_class(row)
    if row["outcome"] == "failed":
        where = row["failure_message"].split(" torque")[0] if what == "torque_limit" else ""
        return (f"{value:g}: {what}{f' ({where})' if where else ''} at "
                f"{row['failure_time']:.2f} s")
    return f"{value:g}: {what}"


# -- the command ------------------------------------------------------------------------------

def sweep_command(args) -> int:
    """``biped sweep``: check the spec, run what is left of it, write the results."""
    import signal

    if args.workers is not None and args.workers < 1:
        print(f"biped sweep: --workers must be at least 1, got {args.workers}",
              file=sys.stderr)
        return CommandExit.REFUSED
    if args.serial and (args.scheduler or args.workers):
        print("biped sweep: --serial runs in this process; --scheduler and --workers do "
              "not apply", file=sys.stderr)
        return CommandExit.REFUSED
    spec = load_spec(args.spec, args.gait)   # refused here, before any case starts
    out = Path(args.out) if args.out else Path("sweeps") / spec.name
    _say(f"biped sweep: {spec.name}: {len(spec.cases)} cases of {spec.duration:g} s "
         f"({len(spec.grids)} grid{'s' if len(spec.grids) > 1 else ''}), results in {out}")

    def stop(*_):
        raise KeyboardInterrupt
    signal.signal(signal.SIGTERM, stop)
    try:
        report = run_sweep(spec, out, workers=args.workers, scheduler=args.scheduler,
                           serial=args.serial, retry_crashed=args.retry_crashed,
                           figures=not args.no_figures)
    except KeyboardInterrupt:
        print(f"\nbiped sweep: interrupted; the finished cases are in {out / 'cases.csv'}; "
              "run the same command again to go on", file=sys.stderr)
        return CommandExit.INTERRUPTED
    except SweepError as err:
        print(f"biped sweep: {err}", file=sys.stderr)
        return CommandExit.REFUSED
    rows = report.rows
    counts = {}
    for row in rows:
        counts[outcome_class(row)] = counts.get(outcome_class(row), 0) + 1
    rate = f", {60.0 * report.ran / report.wall_time:.1f} cases/min" if report.ran else ""
    _say(f"biped sweep: {report.ran} cases run in {report.wall_time:.0f} s{rate}, "
         f"{report.skipped} found done; " + ", ".join(
             f"{count} {name}" for name, count in sorted(counts.items(),
                                                         key=lambda kv: -kv[1])))
    for line in report.envelope:
        print(line)
    _say("biped sweep: wrote " + ", ".join(str(path) for path in report.files))
    return CommandExit.SUCCESS
