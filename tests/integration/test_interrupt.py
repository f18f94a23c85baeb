"""Ctrl-C in a profile-wear run: one line with the command that resumes, exit 130, no traceback.

A terminal's Ctrl-C sends SIGINT to the whole foreground process group; the test does the same
(``os.killpg``) to a run on a 2-worker LocalCluster once its first outer step is journaled.
Before, each Dask worker printed a KeyboardInterrupt traceback and the client's shutdown its
cancelled gathers (67 lines, 4 tracebacks, no resume hint). The printed resume command is then
run as printed and completes the run.
"""

from __future__ import annotations

import json
import os
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from profile_wear_example import short_example

SHORT = {"warm_up": 0.5, "chunk": 0.25, "min_window": 0.5, "max_window": 0.5, "output_step": 0.01}
EXIT_INTERRUPTED = 130  # 128 + SIGINT: the shell's code for a command stopped by Ctrl-C


def _config(tmp_path: Path, steps: int) -> Path:
    from railwear.profile_wear.config import build_profile_wear_config

    data = short_example(SHORT)
    data["outer"].update(max_steps=steps, final_mileage_km=1e6)
    path = tmp_path / "short.toml"
    path.write_text(build_profile_wear_config(data).to_toml())
    return path


def _interrupt_when(args: list[str], ready, wait: float, settle: float = 0.0, poll: float = 0.05,
                    check=None, answer: float = 120.0) -> tuple[int, str]:
    """(exit code, output) of ``railwear ARGS`` sent SIGINT once ``ready()`` holds (within
    ``wait`` seconds) and ``settle`` seconds later, which must end it within ``answer`` seconds;
    ``check()`` runs just before the signal. The process group is killed on the way out
    whatever happened."""
    proc = subprocess.Popen([sys.executable, "-m", "railwear.cli", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, start_new_session=True)
    try:
        deadline = time.monotonic() + wait
        while not ready():
            assert proc.poll() is None and time.monotonic() < deadline, "the run ended before it could be interrupted"
            time.sleep(poll)
        time.sleep(settle)
        if check is not None:
            check()
        os.killpg(proc.pid, signal.SIGINT)
        output, _ = proc.communicate(timeout=answer)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=30)
    return proc.returncode, output


def _interrupt_after_first_step(args: list[str], out: Path) -> tuple[int, str]:
    # 0.3 s after the first journal entry: inside the second step's collections
    return _interrupt_when(args, lambda: (out / "journal" / "step_000001.json").exists(), wait=300, settle=0.3)


# the serial run marked slow (8 s): the Dask run, whose workers printed the tracebacks, stays in the fast set
@pytest.mark.parametrize("workers", ["2", pytest.param("0", marks=pytest.mark.slow)])
def test_ctrl_c_is_one_line_with_the_resume_command_and_the_resume_completes(tmp_path, workers):
    cfg = _config(tmp_path, steps=3)
    out = tmp_path / "run"
    code, output = _interrupt_after_first_step(["profile-wear", str(cfg), "--out", str(out), "--workers", workers,
                                                "--no-figures"], out)
    lines = [line for line in output.splitlines() if line.strip()]
    assert code == EXIT_INTERRUPTED, output
    assert "Traceback" not in output and "KeyboardInterrupt" not in output, output
    # the progress line of step 1 (no terminal: one plain line per step) and the interruption's line
    assert len(lines) <= 2, output
    last = lines[-1]
    assert last.startswith("railwear profile-wear: interrupted at step 2 (1 outer steps journaled"), output
    assert f"resume with: railwear profile-wear {cfg} --out {out} --resume --workers {workers}" in last, output
    assert not (out / "summary.json").exists()

    resume = shlex.split(last.split("resume with: ", 1)[1])
    assert resume[0] == "railwear"
    done = subprocess.run([sys.executable, "-m", "railwear.cli", *resume[1:], "--no-figures"], capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert json.loads((out / "summary.json").read_text())["outer_steps"] == 3


def test_interrupted_before_the_first_step_leaves_nothing(tmp_path):
    """SIGINT while the run starts (the journal has no entry yet): nothing is kept, one line."""
    cfg = _config(tmp_path, steps=3)
    out = tmp_path / "run"

    def not_too_late():
        assert not (out / "journal" / "step_000000.json").exists(), "too late: the first entry is written"

    code, output = _interrupt_when(["profile-wear", str(cfg), "--out", str(out), "--workers", "0", "--no-figures"],
                                   lambda: (out / "run.json").exists(), wait=120, poll=0.01, check=not_too_late,
                                   answer=60)
    assert code == EXIT_INTERRUPTED, output
    assert output.strip() == "railwear profile-wear: interrupted before the first step; nothing was kept", output
    assert not out.exists() or not any(out.iterdir()), sorted(out.rglob("*"))


def _sigint_handler_name() -> str:
    handler = signal.getsignal(signal.SIGINT)
    return getattr(handler, "name", None) or getattr(handler, "__name__", repr(handler))


def test_the_local_clusters_workers_ignore_sigint():
    """Whether a worker's traceback reaches the console after a Ctrl-C depends on timing (the
    cluster's shutdown may kill the worker first); the cause is certain: a worker that does not
    ignore SIGINT turns it into KeyboardInterrupt in its event loop."""
    from distributed import Client

    from railwear.distributed.sweep import local_cluster

    before = signal.getsignal(signal.SIGINT)
    with local_cluster(1) as cluster, Client(cluster) as client:
        assert set(client.run(_sigint_handler_name).values()) == {"SIG_IGN"}
    assert signal.getsignal(signal.SIGINT) is before  # this process's own handler is back
