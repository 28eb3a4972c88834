"""SIGINT and SIGTERM end every phase of the scripts promptly (`pa10_drake/common/interrupts.py`):
exit 130 / 143, one line, no traceback, results kept as far as they exist.

Every test runs a script as a user does (a subprocess), waits for the phase it means — the
handler installed (read from /proc), or a phase line on stderr (`building the diagram`,
`writing the results`, `Meshcat is serving`, a sweep's progress line) — sends the signal, and
checks the exit code and what is on disk. "Promptly" is checked only as "ends within
`PROMPT` seconds", a bound no loaded machine reaches (the measured times are in
docs/reliability.md).
"""

import json
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from pa10_drake.simulation.results_folder import LOCK_NAME

REPO = Path(__file__).resolve().parents[1]
SCRIPTS = REPO / "scripts"
FIG4 = REPO / "diagrams" / "fig4_line.yaml"
FIG7 = REPO / "diagrams" / "fig7_force.yaml"
PROMPT = 20.0  # [s] generous: the scripts end within ~0.1–0.7 s of a signal


class Script:
    """A script run as a subprocess, its stdout and stderr read as they come."""

    def __init__(self, name: str, *args, stdin=subprocess.DEVNULL):
        self.proc = subprocess.Popen([sys.executable, str(SCRIPTS / name), *map(str, args)],
                                     cwd=REPO, stdin=stdin, stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, text=True)
        self.out: list[str] = []
        self.err: list[str] = []
        self._readers = [threading.Thread(target=lambda s=s, d=d: d.extend(s), daemon=True)
                         for s, d in ((self.proc.stdout, self.out), (self.proc.stderr, self.err))]
        for r in self._readers:
            r.start()

    def WaitFor(self, marker: str, timeout: float = 240.0) -> None:
        """Until a stderr line holds `marker` (fails if the script ends first)."""
        t0 = time.monotonic()
        while not any(marker in line for line in list(self.err)):
            assert self.proc.poll() is None, (f"ended ({self.proc.returncode}) before "
                                              f"{marker!r}:\n" + "".join(self.err)[-3000:])
            assert time.monotonic() - t0 < timeout, f"no {marker!r} in:\n" + "".join(self.err)
            time.sleep(0.02)

    def WaitForHandler(self, signum: int, timeout: float = 60.0) -> None:
        """Until the process catches `signum` (its SigCgt mask in /proc/PID/status; Linux)."""
        t0 = time.monotonic()
        while True:
            status = Path(f"/proc/{self.proc.pid}/status").read_text()
            mask = int(next(x for x in status.splitlines() if x.startswith("SigCgt:"))
                       .split()[1], 16)
            if mask & (1 << (signum - 1)):
                return
            assert time.monotonic() - t0 < timeout
            time.sleep(0.005)

    def Signal(self, signum: int) -> tuple[int, str, str]:
        """Sends `signum`; (exit code, stdout, stderr) once the script ended (within PROMPT)."""
        self.proc.send_signal(signum)
        try:
            code = self.proc.wait(timeout=PROMPT)
        finally:
            self.Kill()
        for r in self._readers:
            r.join(timeout=10)
        return code, "".join(self.out), "".join(self.err)

    def Kill(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()


@pytest.fixture
def script():
    """Starts scripts; kills any still running when the test ends."""
    started = []

    def Start(name, *args, **kwargs):
        started.append(Script(name, *args, **kwargs))
        return started[-1]

    yield Start
    for s in started:
        s.Kill()


def _Clean(folder: Path) -> None:
    """No lock and no temporary is left in the folder."""
    assert not (folder / LOCK_NAME).exists()
    assert not [p.name for p in folder.iterdir() if p.name.startswith(".")]


# ---------------------------------------------------------------------------------------
# simulate.py: loading, building, writing, serving Meshcat, the Enter prompt


@pytest.mark.parametrize("sig, code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_signal_while_loading_ends_at_once(script, tmp_path, sig, code):
    s = script("simulate.py", FIG4, "--scenario-name", "multirate", "--out", tmp_path / "out")
    # Caught from the script's first lines (Python catches SIGINT itself from its start:
    # SIGTERM, installed with it, is the sign); the imports and the loading follow (~1–3 s).
    s.WaitForHandler(signal.SIGTERM)
    rc, out, err = s.Signal(sig)
    assert rc == code, err
    assert err.strip().splitlines()[-1] == f"interrupted by {signal.Signals(sig).name}", err
    assert "Traceback" not in err
    assert not (tmp_path / "out").exists()  # nothing was written


def test_a_signal_while_building_ends_with_nothing_simulated(script, tmp_path):
    out = tmp_path / "out"
    s = script("simulate.py", FIG4, "--scenario-name", "multirate", "--duration", "1e9",
               "--out", out)
    s.WaitFor("building the diagram")
    rc, _, err = s.Signal(signal.SIGTERM)
    assert rc == 143, err
    assert "Traceback" not in err
    if "nothing was simulated" not in err:  # the build (~1 s) ended first: the run stopped
        assert json.loads((out / "summary.json").read_text())["status"] == "interrupted"
    _Clean(out)


def test_a_signal_while_writing_keeps_the_summary_and_skips_the_rest(script, tmp_path):
    out = tmp_path / "out"
    s = script("simulate.py", FIG7, "--scenario-name", "multirate_1N", "--duration", "1.5",
               "--out", out)
    s.WaitFor("writing the results")
    rc, stdout, err = s.Signal(signal.SIGTERM)
    assert rc == 143, err
    assert "Traceback" not in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "ok" and summary["simulated_s"] == pytest.approx(1.5)
    assert summary["interrupted"].startswith("by SIGTERM after the simulation"), summary
    assert (out / "scenario.yaml").exists()
    assert not (out / "replay.html").exists()  # skipped
    assert "interrupted by SIGTERM after the simulation" in stdout
    _Clean(out)


def test_sigterm_while_meshcat_serves_with_wait_ends_it(script, tmp_path):
    out = tmp_path / "out"
    s = script("simulate.py", FIG4, "--scenario-name", "multirate", "--duration", "0.05",
               "--meshcat", "--wait", "300", "--out", out)
    s.WaitFor("Meshcat is serving for 300 s")
    t0 = time.monotonic()
    rc, stdout, err = s.Signal(signal.SIGTERM)  # within PROMPT, not after the 300 s
    assert time.monotonic() - t0 < PROMPT
    assert rc == 143, err
    assert "Traceback" not in err and err.strip().endswith("interrupted by SIGTERM")
    assert json.loads((out / "summary.json").read_text())["status"] == "ok"
    assert (out / "replay.html").exists()
    _Clean(out)


def test_sigint_at_the_enter_prompt_ends_it(script, tmp_path):
    out = tmp_path / "out"
    s = script("simulate.py", FIG4, "--scenario-name", "multirate", "--duration", "0.05",
               "--meshcat", "--out", out, stdin=subprocess.PIPE)  # stdin open: no EOF
    s.WaitFor("press Enter to quit")
    rc, _, err = s.Signal(signal.SIGINT)
    assert rc == 130, err
    assert "Traceback" not in err and err.strip().endswith("interrupted by SIGINT")
    _Clean(out)


# ---------------------------------------------------------------------------------------
# sweep.py and tune.py: the workers stopped, the finished rows kept, one owner per folder


def test_sigterm_ends_a_sweep_and_a_second_sweep_is_refused(script, tmp_path):
    spec = tmp_path / "long.yaml"
    spec.write_text(f"scenario_file: {FIG7}\nscenarios: [conventional_1N]\nduration: 1000.0\n"
                    "grid:\n  - {field: robot.wall.stiffness, values: [2.0e4, 1.0e5]}\n"
                    "metrics: [position_error_mm.rms]\n")
    out = tmp_path / "out"
    first = script("sweep.py", spec, "--workers", "1", "--out", out)
    first.WaitFor("sweep: 0/2 cells")  # the cluster is up, the runs go
    second = subprocess.run([sys.executable, str(SCRIPTS / "sweep.py"), str(spec), "--resume",
                             "--workers", "1", "--out", str(out)], cwd=REPO,
                            capture_output=True, text=True, timeout=120)
    assert second.returncode == 2, second.stderr
    lines = [x for x in second.stderr.strip().splitlines() if not x.startswith("INFO")]
    assert len(lines) == 1 and "another run is writing there" in lines[0], second.stderr
    assert f"pid {first.proc.pid}" in lines[0]
    rc, _, err = first.Signal(signal.SIGTERM)
    assert rc == 143, err
    assert "Traceback" not in err
    assert "interrupted by SIGTERM" in err and "--resume runs the rest" in err
    assert (out / "results.jsonl").exists() and (out / "sweep.json").exists()
    assert not (out / LOCK_NAME).exists()


def _LongTuning(tmp_path: Path) -> Path:
    """A tuning spec whose first trial runs for hours (1000 s simulated per scenario)."""
    spec = tmp_path / "tune.yaml"
    spec.write_text(f"""
truths: {{samples: 1, seed: 1}}
search: {{candidates: 2, min_trials: 2, batch: 1, seed: 0}}
controllers:
  - name: conventional
    scenarios:
      - {{scenario: {FIG4}#conventional, duration: 1000.0}}
      - {{scenario: {FIG7}#conventional_1N, duration: 1000.0}}
    parameters: [{{name: kp, distribution: loguniform, low: 1000.0, high: 4000.0}}]
    apply: [{{field: controller.gains.kp_motion, rule: set, source: kp}}]
""")
    return spec


# The signal inside an Optuna journal call (a deterministic form of what CI met once: the
# signal landed in `study.ask()` just after the journal's lock file was made, so the lock was
# never removed and the `finally` that records the wall time waited out Optuna's 30 s grace
# period). The driver runs scripts/tune.py with the lock's `acquire` sending SIGINT to its own
# process right after it made the lock file, the first time inside `Study.ask`.
_SIGNAL_IN_JOURNAL = """
import os, runpy, signal, sys, time
from optuna.storages.journal import JournalFileOpenLock
import optuna.study
acquire, ask, state = JournalFileOpenLock.acquire, optuna.study.Study.ask, {"ask": 0, "sent": 0}
def Acquire(self):
    got = acquire(self)
    if state["ask"] and not state["sent"]:
        state["sent"] = 1
        print(f"signal sent at {time.monotonic()!r}", file=sys.stderr, flush=True)
        os.kill(os.getpid(), signal.SIGINT)  # the handler runs here, the lock file made
    return got
def Ask(self, *a, **k):
    state["ask"] += 1
    try:
        return ask(self, *a, **k)
    finally:
        state["ask"] -= 1
JournalFileOpenLock.acquire, optuna.study.Study.ask = Acquire, Ask
sys.argv = sys.argv[1:]
runpy.run_path(sys.argv[0], run_name="__main__")
"""


def test_a_signal_inside_a_journal_call_leaves_no_lock_and_ends_promptly(tmp_path):
    spec = _LongTuning(tmp_path)
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-c", _SIGNAL_IN_JOURNAL, str(SCRIPTS / "tune.py"),
                        str(spec), "--workers", "1", "--out", str(out)], cwd=REPO,
                       capture_output=True, text=True, timeout=240)
    ended = time.monotonic()  # the system's monotonic clock: the driver's too
    assert r.returncode == 130, r.stderr
    sent = float(r.stderr.split("signal sent at ")[1].split()[0])
    assert ended - sent < PROMPT, f"ended {ended - sent:.1f} s after the signal:\n{r.stderr}"
    assert "Traceback" not in r.stderr and "interrupted by SIGINT" in r.stderr, r.stderr
    assert "lock file" not in r.stderr, r.stderr  # Optuna waited for none
    assert "conventional: trial" not in r.stderr  # it ended before any trial ran
    assert not (out / LOCK_NAME).exists()
    assert not (out / "study.journal.lock").exists()  # the journal is free for --resume
    # the wall time was recorded (the finally's journal write did not wait out the lock)
    assert "wall_s" in (out / "study.journal").read_text()


def test_sigint_ends_a_tuning(script, tmp_path):
    spec = _LongTuning(tmp_path)
    out = tmp_path / "out"
    s = script("tune.py", spec, "--workers", "1", "--out", out)
    s.WaitFor("conventional: study 'conventional', 0 of 2 trials done")
    assert (out / LOCK_NAME).exists()  # the tuning owns its folder
    rc, _, err = s.Signal(signal.SIGINT)
    assert rc == 130, err
    assert "Traceback" not in err and "interrupted by SIGINT" in err
    assert not (out / LOCK_NAME).exists()
