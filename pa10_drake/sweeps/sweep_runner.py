"""Sweeps on Dask: every cell × scenario of a spec runs the project's `Run` in a worker.

    RunSweep(spec_path=..., out_dir=..., workers=None, scheduler=None, resume=False,
             keep_runs=False) -> SweepOutcome

The spec (`sweep_spec.py`) is loaded and its plan (`sweep_plan.py`: the scenarios loaded,
every field path checked, the samples drawn) made before anything runs. The runs then go to
dask.distributed: a `LocalCluster` of `workers` processes with one thread each (default: the
core count), or an existing cluster at `scheduler` (`tcp://HOST:PORT`, started with
`dask scheduler` and `dask worker`; docs/sweeps.md). A worker loads the cell's scenario
(`LoadScenario` with the cell's values as overrides) and runs it; a scenario the loader
refuses (e.g. a gain that fails a Jury test) is recorded with status "refused", a run that
stops on a safety bound or diverges with its own status, one that raises with "error"; none
stops the sweep.

Results stream to `out_dir/results.jsonl` (the record: one JSON row per cell × scenario)
and `out_dir/results.csv` (`cell`, `scenario`, each swept column, `status`, `message`, each
metric, `wall_s` = the worker's time for the row [s]: load, build and simulate), appended
and flushed as runs finish (`sweep_results.py`). `out_dir/sweep.json` holds the spec and a
fingerprint of every scenario; `resume` checks them and runs only the cells missing from
results.jsonl. Then the pictures and `report.md` (`sweep_report.py`).

One sweep owns `out_dir` at a time (`results_folder.ResultsFolder`'s lock, taken after the
plan and before results.jsonl is looked at). A signal (`common/interrupts.py`) while the
cluster starts ends the start at once; while the runs go it is acted on at the next poll
(0.2 s), between rows. Either way the LocalCluster's worker processes are killed (`_Close`),
results.jsonl keeps every finished run, and `Interrupted` reaches the script (`--resume`
runs the rest).
"""

from __future__ import annotations

import dataclasses
import math
import os
import sys
import time
from pathlib import Path
from typing import TextIO

from pa10_drake.common import interrupts
from pa10_drake.common.config_check import ConfigError
from pa10_drake.common.jsonable import DumpJson, Jsonable
from pa10_drake.scenario.scenario_files import DumpYaml
from pa10_drake.sweeps.cluster import (  # noqa: F401  (the cluster: importable from here too)
    SINGLE_THREAD_ENV,
    WORKER_WAIT,
    _Client,
    _Close,
    _FirstLine,
    _WarmUp,
)
from pa10_drake.sweeps.sweep_plan import AppliedValues, Overrides, PlanSweep, RunsIn, SweepPlan
from pa10_drake.sweeps.sweep_results import ReadRecorded, ResultsWriter, SweepState
from pa10_drake.sweeps.sweep_spec import LoadSweepSpec

OK = "ok"
REFUSED = "refused"  # the loader refused the cell's scenario (a Jury test, a bound, ...)
ERROR = "error"  # the run raised, or its worker died


@dataclasses.dataclass
class SweepOutcome:
    out_dir: Path
    rows: list[dict]  # every row of results.jsonl, sorted by (cell, scenario)
    ran: int  # runs made by this call
    total_cells: int
    files: list[str]  # the report's files (report.md, PNGs)
    start_s: float = 0.0  # [s] wall time to start (or reach) the cluster and warm its workers
    run_s: float = 0.0  # [s] wall time from the first submission to the last row


def MetricValue(summary: dict, key: str):
    """`summary[a][b]` for the dotted key `a.b` (None if absent)."""
    node = summary
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node


def _WorkerName() -> str:
    """The dask worker's address and process id (which worker ran a row)."""
    try:
        from distributed import get_worker

        address = get_worker().address
    except (ImportError, ValueError):  # not in a worker
        address = "local"
    return f"{address} pid {os.getpid()}"


def RunTask(task: dict) -> dict:
    """One cell × scenario, in a worker: load with the cell's overrides, run, pick the
    metrics. Never raises: a refusal or an exception is the row's status and message."""
    for k, v in SINGLE_THREAD_ENV.items():
        os.environ.setdefault(k, v)
    t0 = time.perf_counter()
    row = {k: task[k] for k in ("cell", "scenario", "columns", "values")}
    row.update(status=OK, message="", metrics={m: None for m in task["metrics"]},
               contact_loss_fraction=None, simulated_s=None, run_dir=task["run_dir"],
               worker=_WorkerName())
    try:
        from pa10_drake.scenario.scenario import LoadScenario

        if task["refused"]:
            raise ConfigError(task["refused"])
        scenario = LoadScenario(filename=task["filename"], scenario_name=task["name"],
                                scenario_text=task["overrides"])
    except (ValueError, RuntimeError) as e:  # ConfigError is a ValueError
        prefix = f"{task['filename']} [{task['name']}]: "
        row.update(status=REFUSED, message=str(e).removeprefix(prefix))
    except Exception as e:  # not a refusal: the loader itself failed
        row.update(status=ERROR, message=_FirstLine(e))
    else:
        try:
            from pa10_drake.simulation.runner import Run

            result = Run(scenario=scenario, out_dir=task["run_dir"], label=task["scenario"],
                         duration=task["duration"])
            s = result.summary
            message = s["message"] + (f" (metrics: {s['metrics_error']})"
                                      if "metrics_error" in s else "")
            row.update(status=s["status"], message=message, simulated_s=s["simulated_s"],
                       contact_loss_fraction=MetricValue(s, "force_error_N.contact_loss_fraction"),
                       metrics={m: MetricValue(s, m) for m in task["metrics"]})
        except Exception as e:  # a cell that raises is recorded, never stops the sweep
            row.update(status=ERROR, message=_FirstLine(e))
    row["wall_s"] = time.perf_counter() - t0
    return Jsonable(row)


def _SafeName(label: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in label)


def MakeTasks(plan: SweepPlan, cells: list[int], out_dir: Path, keep_runs: bool) -> list[dict]:
    """The worker tasks (plain data) of the given cells, every scenario each."""
    tasks = []
    for index in cells:
        cell = plan.cells[index]
        for ref in plan.refs:
            if not RunsIn(plan, ref, cell):
                continue
            refused, values, overrides = "", {}, "{}"
            try:
                values = AppliedValues(plan, ref, cell.grid, cell.draws)
                overrides = DumpYaml(Jsonable(Overrides(values, ref.lists)))
            except ConfigError as e:
                refused = str(e)
            run_dir = (str(out_dir / "runs" / f"cell_{index:05d}" / _SafeName(ref.label))
                       if keep_runs else None)
            tasks.append(Jsonable({
                "cell": index, "scenario": ref.label, "filename": str(ref.filename),
                "name": ref.name, "columns": {**cell.grid, **cell.draws}, "values": values,
                "overrides": overrides, "refused": refused, "duration": plan.spec.duration,
                "metrics": plan.spec.metrics, "run_dir": run_dir}))
    return tasks


def _Duration(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "?"
    seconds = int(round(seconds))
    h, m, s = seconds // 3600, seconds // 60 % 60, seconds % 60
    return f"{h}h{m:02d}m{s:02d}s" if h else f"{m}m{s:02d}s" if m else f"{s}s"


class Progress:
    """Cells done / total, failed runs, elapsed and time left, on `stream` (a TTY: one line
    redrawn every second; else a line per finished run and every 30 s)."""

    def __init__(self, stream: TextIO, tasks: list[dict]):
        self._stream, self._tty = stream, stream.isatty()
        self._left: dict[int, int] = {}
        for t in tasks:
            self._left[t["cell"]] = self._left.get(t["cell"], 0) + 1
        self._cells, self._done_runs, self._failed = len(self._left), 0, 0
        self._total_runs = len(tasks)
        self._t0 = self._last = time.perf_counter()

    def Add(self, row: dict) -> None:
        self._left[row["cell"]] -= 1
        self._done_runs += 1
        self._failed += row["status"] != OK
        if not self._tty:
            self.Show(force=True)

    def Line(self) -> str:
        elapsed = time.perf_counter() - self._t0
        done = sum(1 for v in self._left.values() if v == 0)
        left = (elapsed / self._done_runs * (self._total_runs - self._done_runs)
                if self._done_runs else float("nan"))
        return (f"sweep: {done}/{self._cells} cells ({self._done_runs}/{self._total_runs} runs)"
                f" · {self._failed} failed · {_Duration(elapsed)} elapsed · "
                f"~{_Duration(left)} left")

    def Show(self, force: bool = False) -> None:
        now = time.perf_counter()
        if not force and now - self._last < (1.0 if self._tty else 30.0):
            return
        self._last = now
        end = "" if self._tty else "\n"
        print(("\r" if self._tty else "") + self.Line() + ("  " if self._tty else ""),
              end=end, file=self._stream, flush=True)

    def Finish(self) -> None:
        if self._tty:  # elsewhere the last finished run printed the final line
            self.Show(force=True)
            print(file=self._stream, flush=True)


def Execute(tasks: list[dict], client, on_row, progress: Progress, run=None) -> None:
    """Submits the tasks (each to `run`, default `RunTask`) and calls `on_row(row)` as each
    finishes (a task whose worker died becomes a row with status "error"). A signal
    (`common/interrupts.py`) is acted on at the next poll: `Interrupted` is raised between
    rows, never inside dask."""
    with interrupts.Deferred():
        _Execute(tasks, client, on_row, progress, run or RunTask)


def _Execute(tasks: list[dict], client, on_row, progress: Progress, run) -> None:
    futures = {client.submit(run, t, pure=False, key=f"pa10-sweep-{t['cell']}-"
                             f"{_SafeName(t['scenario'])}-{os.urandom(4).hex()}"): t
               for t in tasks}
    pending = set(futures)
    while pending:
        interrupts.Check()  # a signal ends the wait here, between rows
        done = {f for f in pending if f.done()}
        for f in sorted(done, key=lambda f: (futures[f]["cell"], futures[f]["scenario"])):
            t = futures[f]
            try:
                row = f.result()
            except Exception as e:  # the worker itself failed (e.g. killed)
                row = Jsonable({"cell": t["cell"], "scenario": t["scenario"],
                                "columns": t["columns"], "values": t["values"],
                                "status": ERROR, "message": _FirstLine(e),
                                "metrics": {m: None for m in t["metrics"]},
                                "contact_loss_fraction": None, "simulated_s": None,
                                "run_dir": None, "worker": None, "wall_s": None})
            f.release()
            on_row(row)
            progress.Add(row)
        pending -= done
        progress.Show()
        if pending and not done:
            time.sleep(0.2)


def _CheckOptions(workers, scheduler, samples, duration, limit) -> None:
    """RunSweep's options, refused with the option's name (nothing has run)."""
    if workers is not None and scheduler:
        raise ConfigError("--workers: the cluster at --scheduler has its own workers; "
                          "give one of --workers and --scheduler")
    if workers is not None and workers < 1:
        raise ConfigError(f"--workers: {workers} must be >= 1")
    if limit is not None and limit < 1:
        raise ConfigError(f"--limit: {limit} must be >= 1")
    if samples is not None and samples < 0:
        raise ConfigError(f"--samples: {samples} must be >= 0")
    if duration is not None and not (math.isfinite(duration) and duration > 0):
        raise ConfigError(f"--duration: {duration} must be a finite number of seconds > 0 "
                          f"(or left out: the spec's, else each scenario's own)")


def _RecordedRows(plan: SweepPlan, out: Path, resume: bool, log: TextIO) -> list[dict]:
    """The rows already in `out` (with `resume`); a folder with results refused without."""
    if resume:
        return ReadRecorded(plan, out, log)
    if (out / "results.jsonl").exists():
        raise ConfigError(f"--out: {out} already holds results.jsonl; pass --resume to "
                          f"run its missing cells, or choose another --out")
    return []


def _RunTasks(plan: SweepPlan, tasks: list[dict], rows: list[dict], out: Path,
              workers: int | None, scheduler: str | None, log: TextIO) -> tuple[float, float]:
    """Writes sweep.json, runs `tasks` on the cluster appending each row to `rows` and to
    the results files as it comes; returns (the cluster's start-up, the runs) [s, wall].
    A signal while the cluster starts kills its processes (`_Close`); while the runs go,
    it is acted on at the next poll (`interrupts.Deferred`)."""
    t0 = time.perf_counter()
    client = cluster = None
    start_s = run_s = 0.0
    try:
        if tasks:
            client, cluster = _Client(workers, scheduler)
            client.run(_WarmUp)
        with interrupts.Deferred():
            (out / "sweep.json").write_text(DumpJson(SweepState(plan)))
            writer = ResultsWriter(plan, out, rows)
            try:
                if tasks:
                    t1 = time.perf_counter()
                    start_s = t1 - t0
                    progress = Progress(log, tasks)
                    progress.Show(force=True)

                    def OnRow(row):
                        rows.append(row)
                        writer.Append(row)

                    Execute(tasks, client, OnRow, progress)
                    run_s = time.perf_counter() - t1
                    progress.Finish()
            finally:
                writer.Close()
    finally:
        with interrupts.Deferred():
            _Close(client, cluster, kill=interrupts.Received() is not None)
    return start_s, run_s


def RunSweep(
    *,
    spec_path: str | Path,
    out_dir: str | Path,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    keep_runs: bool = False,
    samples: int | None = None,
    duration: float | None = None,
    limit: int | None = None,
    log: TextIO = sys.stderr,
) -> SweepOutcome:
    """Runs a sweep (module docstring) and writes its results and report into `out_dir`.

    Args:
        spec_path: the sweep spec (YAML, `sweep_spec.SweepSpec`).
        out_dir: the results folder.
        workers: LocalCluster processes (default: the core count); not with `scheduler`.
        scheduler: `tcp://HOST:PORT` of an existing dask cluster.
        resume: run only the cells missing from out_dir/results.jsonl.
        keep_runs: keep every run's folder (summary, log, plots) under out_dir/runs/.
        samples: overrides `random.samples`; duration: overrides `duration` [s].
        limit: run only cells with an index below `limit` (a quick look; resume later).
        log: where the progress line goes.

    Raises:
        ConfigError: a bad spec, option or results folder (nothing has run).
        interrupts.Interrupted: a signal (after `interrupts.Install`); results.jsonl holds
            the finished runs.
    """
    _CheckOptions(workers, scheduler, samples, duration, limit)
    spec_path, out = Path(spec_path), Path(out_dir)
    spec = LoadSweepSpec(spec_path, samples=samples, duration=duration)
    try:
        plan = PlanSweep(spec)
    except ConfigError as e:
        raise ConfigError(f"{spec_path}: {e}") from None
    import dask.distributed  # noqa: F401  (imported before a signal may raise: Arm)

    from pa10_drake.simulation.results_folder import ResultsFolder

    interrupts.Arm()  # from here a signal raises Interrupted (the folder is released)
    folder = ResultsFolder(out)
    try:
        folder.Acquire(f"sweep {spec_path}", clear=False)  # one sweep per folder
        return _RunPlan(plan, spec_path, out, workers, scheduler, resume, keep_runs, limit,
                        log)
    finally:
        folder.Release()


def _RunPlan(plan: SweepPlan, spec_path: Path, out: Path, workers, scheduler, resume: bool,
             keep_runs: bool, limit, log: TextIO) -> SweepOutcome:
    """`RunSweep` once the plan is made and the folder taken."""
    from pa10_drake.sweeps.sweep_report import WriteReport

    rows = _RecordedRows(plan, out, resume, log)
    recorded = {(r["cell"], r["scenario"]) for r in rows}
    n_cells = min(len(plan.cells), limit) if limit else len(plan.cells)
    cells = [c for c in range(n_cells)
             if any((c, ref.label) not in recorded for ref in plan.refs)]
    to_run = sum((c, ref.label) not in recorded for c in cells for ref in plan.refs)
    print(f"sweep: {spec_path}: {len(plan.cells)} cells × {len(plan.refs)} scenarios; "
          f"{len(rows)} runs recorded, {to_run} to run", file=log, flush=True)
    tasks = [t for t in MakeTasks(plan, cells, out, keep_runs)
             if (t["cell"], t["scenario"]) not in recorded]
    start_s, run_s = _RunTasks(plan, tasks, rows, out, workers, scheduler, log)
    labels = [ref.label for ref in plan.refs]
    rows.sort(key=lambda r: (r["cell"], labels.index(r["scenario"])))
    files = WriteReport(plan, rows, out, spec_path)
    return SweepOutcome(out, rows, len(tasks), len(plan.cells), files, start_s, run_s)
