"""Fixtures shared by the integration tests that run real processes."""

from __future__ import annotations

import os
import signal
import subprocess
from pathlib import Path

import pytest


@pytest.fixture
def start_process():
    """start(command, log) -> Popen with stderr to ``log``; every one still alive is killed at teardown."""
    started: list[subprocess.Popen] = []

    def start(command: list[str], log: Path) -> subprocess.Popen:
        with open(log, "w") as handle:
            proc = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=handle, start_new_session=True)
        started.append(proc)
        return proc

    yield start
    for proc in started:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=30)
