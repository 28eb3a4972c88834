"""One owner per results folder (`pa10_drake/simulation/results_folder.py`): an exclusive
`flock` held for the owner's life, so a lock left by a dead process is taken over atomically
— racing processes never give two owners —; the temporaries a killed writer left are removed;
files are created with the user's umask. The scripts' own use of it (simulate, sweep, tune,
reproduce) is tested through them (tests/test_reliability.py, tests/test_signals.py and the
reproduction case below).
"""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from pa10_drake.common.config_check import ConfigError
from pa10_drake.simulation.results_folder import LOCK_NAME, ResultsFolder

REPO = Path(__file__).resolve().parents[1]
RACERS = 8
TRIALS = 4

# A racer: waits for the start signal (a file), tries to take the folder; an owner says so and
# holds it until the test has heard from every racer.
RACER = textwrap.dedent("""
    import sys, time
    from pathlib import Path
    from pa10_drake.common.config_check import ConfigError
    from pa10_drake.simulation.results_folder import ResultsFolder
    folder, me = Path(sys.argv[1]), sys.argv[2]
    (folder.parent / f"ready_{me}").touch()
    while not (folder.parent / "go").exists():
        time.sleep(0.001)
    try:
        ResultsFolder(folder).Acquire(f"racer {me}")
    except ConfigError:
        print("refused", flush=True)
        sys.exit(0)
    print("owner", flush=True)
    while not (folder.parent / "stop").exists():
        time.sleep(0.01)
""")


def test_racers_for_a_stale_lock_give_one_owner(tmp_path):
    """A lock file left by a dead process, and RACERS processes started together to take the
    folder over: exactly one owns it in every trial (the pid-file check-then-unlink gave two
    owners in 8 of 15 trials)."""
    for trial in range(TRIALS):
        root = tmp_path / f"trial{trial}"
        folder = root / "out"
        folder.mkdir(parents=True)
        (folder / LOCK_NAME).write_text(json.dumps({"pid": 2**22 + 999, "label": "dead"}))
        env = dict(os.environ, PYTHONPATH=str(REPO))
        procs = [subprocess.Popen([sys.executable, "-c", RACER, str(folder), str(i)], env=env,
                                  stdout=subprocess.PIPE, text=True) for i in range(RACERS)]
        try:
            t0 = time.monotonic()
            while len(list(root.glob("ready_*"))) < RACERS:
                assert time.monotonic() - t0 < 120 and all(p.poll() is None for p in procs)
                time.sleep(0.01)
            (root / "go").touch()
            answers = [p.stdout.readline().strip() for p in procs]
        finally:
            (root / "stop").touch()
            for p in procs:
                p.wait(timeout=60)
        assert sorted(answers) == ["owner"] + ["refused"] * (RACERS - 1), (trial, answers)


def test_a_second_owner_in_the_same_process_is_refused_and_release_frees(tmp_path):
    first, second = ResultsFolder(tmp_path), ResultsFolder(tmp_path)
    first.Acquire("sweep a", clear=False)
    with pytest.raises(ConfigError, match=rf"another run is writing there \(pid {os.getpid()}, "
                                          r"sweep a, started "):
        second.Acquire("sweep b", clear=False)
    first.Release()
    assert not (tmp_path / LOCK_NAME).exists()
    second.Acquire("sweep b", clear=False)
    assert json.loads((tmp_path / LOCK_NAME).read_text())["label"] == "sweep b"
    second.Release()


def test_a_killed_writers_temporaries_are_removed_and_nothing_else(tmp_path):
    stale = [".log-k2j4_x9a.npz", ".replay-abc_1234.html", ".summary-0a1b2c3d.tmp.json",
             ".task_errors-zz99yy88.png", ".write-test-q1w2e3r4", ".robot_log-0a1b2c3d.tmp.npz"]
    kept = [".notes.txt", "my-data-12345678.npz", "results.jsonl", "summary.json"]
    for name in stale + kept:
        (tmp_path / name).write_text("x")
    folder = ResultsFolder(tmp_path)
    folder.Acquire("a sweep", clear=False)  # a sweep's folder keeps its results
    folder.Release()
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(kept)
    folder.Acquire("a run")  # a run's folder: the previous run's results go too
    folder.Release()
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(kept[:3])


@pytest.mark.parametrize("umask, mode", [(0o022, 0o644), (0o027, 0o640), (0o002, 0o664)])
def test_results_are_written_with_the_users_umask(tmp_path, umask, mode):
    old = os.umask(umask)
    try:
        folder = ResultsFolder(tmp_path)
        folder.WriteText("summary.json", "{}")
        folder.WriteNpz("log.npz", {"t": [0.0]})
        with folder.Atomic("task_errors.png") as path:
            path.write_bytes(b"png")
    finally:
        os.umask(old)
    for name in ("summary.json", "log.npz", "task_errors.png"):
        assert (tmp_path / name).stat().st_mode & 0o777 == mode, name


def test_a_second_reproduction_into_the_same_folder_is_refused(tmp_path):
    out = tmp_path / "study"
    cmd = [sys.executable, str(REPO / "scripts" / "reproduce_paper.py"), "--quick",
           "--no-meshcat", "--only", "fig4_line", "--out", str(out)]
    first = subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True)
    try:
        t0 = time.monotonic()
        while not (out / LOCK_NAME).exists():
            assert first.poll() is None and time.monotonic() - t0 < 120, first.stderr.read()
            time.sleep(0.05)
        second = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=120)
        first.send_signal(signal.SIGTERM)
        _, err = first.communicate(timeout=30)
    finally:
        first.kill()
    assert second.returncode == 2, second.stderr
    lines = second.stderr.strip().splitlines()
    assert len(lines) == 1 and "another run is writing there" in lines[0], second.stderr
    assert f"pid {first.pid}, reproduce_paper" in lines[0]
    assert first.returncode == 143, err
    assert "Traceback" not in err and "interrupted by SIGTERM" in err
    assert not (out / LOCK_NAME).exists()
