"""Benchmark of railwear.distributed: sweep speed-up on LocalCluster and file-protocol overhead.

1. A simulation set of 48 short benchmark cases (drive moments -225 ... -600 N m, 1024
   nodes, Heun dT = 0.05, T = 0 ... 0.4, about 0.13 s each) run serially in this process
   (the plain-Python reference), on a LocalCluster with 1 worker and with 2 workers.
   Cluster start and warm-up are timed separately; the figure is the speed-up 1 -> 2
   workers (target >= 1.8 on 2 cores), printed next to the machine's momentary 2-process
   ceiling (other load on a shared machine takes cores away).
2. The file-exchange protocol's overhead per outer step: a co-simulation with the vehicle
   in a second process; overhead = driver's wall time per exchange - the vehicle's
   compute time, as a fraction of the compute time (the benchmark at 1024 nodes).
"""

from __future__ import annotations

import logging
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from railwear.distributed.sweep import _warm_up, _worker_warm_up, build_sweep, local_cluster, run_on_client, run_serial

CASES = 48
TARGET_SPEEDUP = 1.8


def sweep_spec():
    moments = list(np.linspace(-225.0, -600.0, CASES))
    return build_sweep({"sweep": {"name": "bench", "seed": 1},
                        "base": {"surface": {"nodes": 1024}, "outer": {"scheme": "heun", "step": 0.05, "final_time": 0.4}},
                        "grid": {"model.moment": moments}}, source="bench sweep")


def results_of(outcome):
    return [(c.index, None if c.result is None else c.result["radius"].tobytes()) for c in outcome.cases]


def _burn(n: int) -> float:
    total = 0.0
    for i in range(n):
        total += (i % 7) * 0.5
    return total


def machine_parallelism(tasks: int = 8, n: int = 3_000_000) -> float:
    """Speed-up of a plain-Python CPU loop on 2 processes against 1, measured now.

    Other work on the machine takes cores away; this is the ceiling any 2-worker speed-up
    can reach at the moment of the benchmark.
    """
    from multiprocessing import get_context

    times = {}
    for processes in (1, 2):
        with get_context("spawn").Pool(processes) as pool:
            pool.map(_burn, [1000] * processes)
            started = time.perf_counter()
            pool.map(_burn, [n] * tasks, chunksize=1)
            times[processes] = time.perf_counter() - started
    return times[1] / times[2]


def pool_times(spec) -> dict:
    """The same cases on a plain multiprocessing Pool of 1 and 2 processes (no Dask) [s]."""
    from multiprocessing import get_context

    from railwear.distributed.sweep import run_case

    arguments = [(case.config.to_toml(), case.seed) for case in spec.cases]
    times = {}
    for processes in (1, 2):
        with get_context("spawn").Pool(processes, initializer=_warm_up) as pool:
            pool.map(_burn, [1000] * processes)  # wait until every process has warmed up
            started = time.perf_counter()
            pool.starmap(run_case, arguments, chunksize=1)
            times[processes] = time.perf_counter() - started
    return times


def bench_sweep() -> None:
    from distributed import Client

    spec = sweep_spec()
    _warm_up()
    serial = run_serial(spec)
    print(f"sweep: {CASES} cases serial in this process (reference): {serial.wall_time:.2f} s")
    times = {}
    for workers in (1, 2):
        started = time.perf_counter()
        with local_cluster(workers) as cluster, Client(cluster) as client:
            client.run(_worker_warm_up)
            ready = time.perf_counter() - started
            outcome = run_on_client(spec, client)
        times[workers] = outcome.wall_time
        identical = results_of(outcome) == results_of(serial)
        failed = sum(1 for c in outcome.cases if c.error)
        print(f"sweep: {CASES} cases on {workers} LocalCluster worker(s): {outcome.wall_time:.2f} s "
              f"(+ {ready:.1f} s cluster start and warm-up), failed {failed}, identical to serial: {identical}")
    speedup = times[1] / times[2]
    ceiling = machine_parallelism()
    pool = pool_times(spec)
    print(f"  the same cases on a plain multiprocessing Pool (no Dask): 1 process {pool[1]:.2f} s, "
          f"2 processes {pool[2]:.2f} s, speed-up {pool[1] / pool[2]:.2f}")
    print(f"sweep speed-up 1 -> 2 workers: {speedup:.2f} (target >= {TARGET_SPEEDUP}, cores {os.cpu_count()}); "
          f"2 workers vs serial reference: {serial.wall_time / times[2]:.2f}x; ratio to target {speedup / TARGET_SPEEDUP:.2f}")
    print(f"  machine's 2-process speed-up for a plain-Python CPU loop right now: {ceiling:.2f} "
          f"(other load lowers it below 2); sweep speed-up / that ceiling: {speedup / ceiling:.2f}")


def cosim_once(config, records: str):
    from railwear.distributed.transport import drive

    work = Path(tempfile.mkdtemp(prefix="railwear-bench-cosim-"))
    try:
        exchange = work / "exchange"
        vehicle = subprocess.Popen([sys.executable, "-m", "railwear.cli", "cosim", "vehicle", "--exchange", str(exchange),
                                    "--idle-timeout", "120"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            started = time.perf_counter()
            outcome, collector = drive(config, exchange, work / "run", records=records, log=lambda message: None)
            elapsed = time.perf_counter() - started
            vehicle.wait(timeout=60)
        finally:
            if vehicle.poll() is None:
                vehicle.kill()
                vehicle.wait()
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return outcome, collector, elapsed


def bench_protocol() -> None:
    from railwear.evolution.driver import Driver, build_simulation
    from railwear.io.config import build_config

    config = build_config({"outer": {"scheme": "heun", "step": 0.05, "final_time": 0.5}})
    started = time.perf_counter()
    reference = Driver(build_simulation(config)).run()
    in_process = time.perf_counter() - started
    collections = sum(int(r["collections"]) for r in reference.rows)
    print(f"file protocol: benchmark case, 1024 nodes, T = 0 ... 0.5: {collections} collections, "
          f"in-process run {in_process:.2f} s")
    for records in ("full", "minimal"):
        outcome, collector, elapsed = cosim_once(config, records)
        wall = np.array(collector.timing.wall[1:])  # the first includes the vehicle's start-up
        compute = np.array(collector.timing.compute[1:])
        overhead = wall - compute
        fraction = overhead / compute
        same = all(np.array_equal(a["radius"], b["radius"]) for a, b in zip(reference.rows, outcome.rows))
        print(f"file protocol overhead per exchange (records={records}): median {1e3 * statistics.median(overhead):.1f} ms "
              f"on a median collection of {1e3 * statistics.median(compute):.1f} ms = "
              f"{statistics.median(fraction):.2f} of the collection time; two-process run {elapsed:.2f} s "
              f"(incl. vehicle start); radii identical to in-process: {same}")
    print("  (per outer step the same fraction: a Heun step is two exchanges and two collections)")


if __name__ == "__main__":
    logging.getLogger("distributed").setLevel(logging.ERROR)
    bench_sweep()
    bench_protocol()
