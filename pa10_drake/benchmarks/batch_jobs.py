"""The project's batch jobs timed as a user runs them: the paper study, the verdict's
Monte-Carlo, and the tuning's throughput (runs per hour on 2 workers), before and after.

- `study`: `scripts/reproduce_paper.py --no-meshcat` (every run, figure and the report;
  --quick: `--quick --only fig3c`), wall and CPU (the child's user + sys); target < 60 s.
- `montecarlo`: `scripts/sweep.py diagrams/sweeps/montecarlo.yaml --workers 2` (192 runs;
  --quick: 1 sample of 0.2 s); target < 180 s.
- `throughput`: the tuning's scenario pair (`diagrams/tuning/tune.yaml`: Fig 4 and Fig 7 1 N,
  5 s, each controller's `fixed` overrides, the nominal truth), `pairs` pairs per worker on 2
  worker processes at once, alternating the two controllers; pairs per hour = all pairs / wall.
  Measured for this code and for `before` (a commit, default 0703175 — main when issue 25 was
  measured, the "before" of its table and of docs/benchmarks.md's ticks — unpacked with
  `git archive` and run with PYTHONPATH on the copy), one
  after the other in the same session; each worker reports which package it imported.
"""

from __future__ import annotations

import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

from pa10_drake.benchmarks.common import REPO, Options, _Err

STUDY_TARGET_S = 60.0
MONTECARLO_TARGET_S = 180.0
BEFORE_COMMIT = "0703175"
WORKERS = 2


def _Timed(cmd: list[str], env: dict | None = None, cwd: Path = REPO) -> dict:
    """Runs a command; its wall time and CPU time (the children's user + sys)."""
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    out = {"command": " ".join(cmd[1:]), "wall_s": wall, "cpu_s": cpu,
           "returncode": proc.returncode, "load_average": list(os.getloadavg())}
    if proc.returncode != 0:
        out["error"] = (proc.stderr.strip().splitlines() or [""])[-1][:400]
    return out


def _Env(pythonpath: Path | None = None) -> dict:
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
    if pythonpath is not None:
        env["PYTHONPATH"] = str(pythonpath)
    return env


def _Package() -> Path:
    import pa10_drake

    return Path(pa10_drake.__file__).resolve().parent.parent


def Study(opts: Options, log) -> dict:
    out_dir = Path(tempfile.mkdtemp(prefix="pa10_benchmark_study_"))
    args = ["--quick", "--only", "fig3c"] if opts.quick else []
    try:
        # the runs on the Monte-Carlo's 2 workers, the longest first (reproduce_paper.py
        # --workers; before it the study ran one run after the other: 163 s quiet)
        r = _Timed([sys.executable, str(REPO / "scripts" / "reproduce_paper.py"), "--no-meshcat",
                    "--workers", str(WORKERS), "--out", str(out_dir), *args],
                   _Env(_Package()))
        study = out_dir / "study.json"
        if study.exists():
            runs = json.loads(study.read_text()).get("runs", {})
            r["runs"] = len(runs) if hasattr(runs, "__len__") else None
    finally:
        shutil.rmtree(out_dir, ignore_errors=True)
    r.update(target_s=STUDY_TARGET_S, quick=opts.quick, workers=WORKERS,
             met=bool(r["returncode"] == 0 and not opts.quick and r["wall_s"] < STUDY_TARGET_S))
    log(f"study: {r['wall_s']:.1f} s wall, {r['cpu_s']:.1f} s CPU ({r.get('error', 'ok')})")
    return r


def MonteCarlo(opts: Options, log) -> dict:
    out_dir = Path(tempfile.mkdtemp(prefix="pa10_benchmark_montecarlo_"))
    args = ["--samples", "1", "--duration", "0.2"] if opts.quick else []
    try:
        r = _Timed([sys.executable, str(REPO / "scripts" / "sweep.py"),
                    str(REPO / "diagrams" / "sweeps" / "montecarlo.yaml"), "--workers",
                    str(WORKERS), "--out", str(out_dir), *args], _Env(_Package()))
        results = out_dir / "results.jsonl"
        if results.exists():
            rows = [json.loads(line) for line in results.read_text().splitlines() if line]
            r["runs"] = len(rows)
            statuses = {}
            for row in rows:
                s = str(row.get("status", "?"))
                statuses[s] = statuses.get(s, 0) + 1
            r["statuses"] = statuses
    finally:
        shutil.rmtree(out_dir, ignore_errors=True)
    r.update(target_s=MONTECARLO_TARGET_S, workers=WORKERS, quick=opts.quick,
             met=bool(r["returncode"] == 0 and not opts.quick
                      and r["wall_s"] < MONTECARLO_TARGET_S))
    log(f"Monte-Carlo: {r.get('runs')} runs in {r['wall_s']:.1f} s wall on {WORKERS} workers "
        f"({r.get('error', 'ok')})")
    return r


# The throughput worker: only the API both trees have (LoadScenario, Run; under experiments/
# before issue 24's split), so it runs on the `before` copy as on this code. argv: a JSON list
# of [file, scenario, text, duration].
_WORKER = r'''
import json, sys, time
import pa10_drake
try:
    from pa10_drake.scenario.scenario import LoadScenario
    from pa10_drake.simulation.runner import Run
except ImportError:  # the tree before issue 24 (0703175)
    from pa10_drake.experiments.scenario import LoadScenario
    from pa10_drake.experiments.run import Run
jobs = json.loads(sys.argv[1])
out = {"package": pa10_drake.__path__[0], "runs": []}
c0, w0 = time.process_time(), time.perf_counter()
for filename, name, text, duration in jobs:
    s = LoadScenario(filename=filename, scenario_name=name, scenario_text=text)
    t0 = time.perf_counter()
    r = Run(scenario=s, duration=duration)
    out["runs"].append({"scenario": name, "status": r.summary["status"],
                        "simulated_s": r.summary["simulated_s"],
                        "wall_s": time.perf_counter() - t0})
out["wall_s"], out["cpu_s"] = time.perf_counter() - w0, time.process_time() - c0
print(json.dumps(out))
'''


def TuningPair(controller: str, quick: bool, root: Path = REPO) -> list[list]:
    """The tuning's scenario pair of one controller (tune.yaml), as worker jobs."""
    spec = yaml.safe_load((REPO / "diagrams" / "tuning" / "tune.yaml").read_text())
    entry = next(c for c in spec["controllers"] if c["name"] == controller)
    jobs = []
    for s in entry["scenarios"]:
        path, name = s["scenario"].split("#")
        duration = 0.2 if quick else s.get("duration")
        jobs.append([str(root / path), name, entry.get("fixed", "{}"), duration])
    return jobs


def _Warm(tree: Path) -> None:
    """One 10 ms run of each controller's pair with the code of `tree`, untimed: numba's
    cache (`cache=True`) is written by the first run of a fresh copy, not inside the timing."""
    jobs = [[f, n, t, 0.01] for c in ("multirate", "conventional")
            for f, n, t, _ in TuningPair(c, True, tree)]
    subprocess.run([sys.executable, "-c", _WORKER, json.dumps(jobs)], cwd=tree, env=_Env(tree),
                   capture_output=True, check=True)


def _PairsPerHour(tree: Path, pairs: int, quick: bool) -> dict:
    """`pairs` tuning pairs per worker on `WORKERS` processes at once, code from `tree`."""
    _Warm(tree)
    procs = []
    t0 = time.perf_counter()
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    for w in range(WORKERS):
        jobs = []
        for k in range(pairs):
            jobs += TuningPair(("multirate", "conventional")[(w + k) % 2], quick, tree)
        procs.append(subprocess.Popen([sys.executable, "-c", _WORKER, json.dumps(jobs)],
                                      cwd=tree, env=_Env(tree), stdout=subprocess.PIPE,
                                      stderr=subprocess.PIPE, text=True))
    workers = []
    for p in procs:
        stdout, stderr = p.communicate()
        if p.returncode != 0:
            raise RuntimeError((stderr.strip().splitlines() or ["worker failed"])[-1][:400])
        workers.append(json.loads(stdout.strip().splitlines()[-1]))
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    total = WORKERS * pairs
    return {
        "tree": str(tree), "packages": sorted({w["package"] for w in workers}),
        "pairs": total, "wall_s": wall,
        "cpu_s": (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime),
        "pairs_per_hour": total / wall * 3600.0,
        "statuses": sorted({r["status"] for w in workers for r in w["runs"]}),
        "load_average": list(os.getloadavg()),
    }


def BeforeTree(commit: str) -> Path:
    """`commit` of this repository unpacked into a temporary folder (git archive)."""
    tree = Path(tempfile.mkdtemp(prefix=f"pa10_benchmark_{commit}_"))
    archive = subprocess.run(["git", "-C", str(REPO), "archive", commit], capture_output=True)
    if archive.returncode != 0:
        shutil.rmtree(tree, ignore_errors=True)
        raise RuntimeError(f"git archive {commit}: "
                           f"{archive.stderr.decode(errors='replace').strip()[:300]}")
    subprocess.run(["tar", "-x", "-C", str(tree)], input=archive.stdout, check=True)
    return tree


def Throughput(opts: Options, log, before: str = BEFORE_COMMIT) -> dict:
    out = {"what": "tuning pairs (Fig 4 + Fig 7 1 N 5 s, tune.yaml's fixed overrides, nominal "
                   "truth) per hour on 2 worker processes", "workers": WORKERS,
           "pairs_per_worker": opts.throughput_pairs, "before_commit": before}
    tree = None
    try:
        if opts.quick:  # a fresh copy compiles its numba kernels first: the full run only
            out["before"] = {"skipped": "--quick: the full run measures the before tree"}
        else:
            tree = BeforeTree(before)
            out["before"] = _PairsPerHour(tree, opts.throughput_pairs, opts.quick)
    except Exception as e:
        out["before"] = {"error": _Err(e)}
    finally:
        if tree is not None:
            shutil.rmtree(tree, ignore_errors=True)
    try:
        out["after"] = _PairsPerHour(_Package(), opts.throughput_pairs, opts.quick)
    except Exception as e:
        out["after"] = {"error": _Err(e)}
    b, a = out["before"].get("pairs_per_hour"), out["after"].get("pairs_per_hour")
    out["speedup"] = a / b if a and b else float("nan")
    log(f"throughput: before {b} pairs/h, after {a} pairs/h")
    return out
