"""``railwear sweep`` (simulation sets on Dask) and ``railwear cosim`` (file-exchange coupling)."""

from __future__ import annotations

import contextlib

import logging
import time
from pathlib import Path
from typing import Optional

import typer

cosim_app = typer.Typer(
    name="cosim",
    help="Couple the wear collector (vehicle) and the outer loop (driver) through files (paper sec. 4.2).",
    no_args_is_help=True,
)


def _fail(message: str, code: int = 2) -> None:
    typer.secho(f"error: {message}", fg=typer.colors.RED, err=True)
    raise typer.Exit(code=code)


def _load_run_config(target: str):
    from railwear.io.config import ConfigError, benchmark_config, load_config

    try:
        if target == "benchmark":
            return benchmark_config()
        if not Path(target).exists():
            _fail(f"config file {target!r} not found (or say 'benchmark')")
        return load_config(target)
    except ConfigError as exc:
        _fail(str(exc))


@cosim_app.command("vehicle")
def cosim_vehicle(
    exchange: Path = typer.Option(..., "--exchange", help="exchange directory shared with the driver"),
    idle_timeout: Optional[float] = typer.Option(None, "--idle-timeout", help="exit (code 3) after this many seconds without work"),
    keep_serving: bool = typer.Option(False, "--keep-serving", help="after a run finishes, wait for the next one"),
    throttle: float = typer.Option(0.0, "--throttle", help="pause [s] after each answer (to watch a slow partner)"),
) -> None:
    """Serve wear collections: answer every geometry file in DIR with a wear-intensity file."""
    from railwear.distributed.file_exchange import CosimTimeout
    from railwear.distributed.transport import serve_vehicle

    if throttle < 0:
        _fail(f"--throttle {throttle}: must be >= 0 s")
    exchange.mkdir(parents=True, exist_ok=True)
    try:
        stats = serve_vehicle(exchange, idle_timeout=idle_timeout, keep_serving=keep_serving, throttle=throttle)
    except CosimTimeout as exc:
        _fail(str(exc), code=3)
        return
    typer.echo(f"answered {stats.answered} geometry files, rejected {stats.rejected}")


@cosim_app.command("driver")
def cosim_driver(
    target: Optional[str] = typer.Argument(None, help="'benchmark' or a CONFIG.toml file (not with --resume)"),
    exchange: Optional[Path] = typer.Option(None, "--exchange", help="exchange directory shared with the vehicle"),
    scheduler: Optional[str] = typer.Option(None, "--scheduler", help="instead of files: Dask scheduler tcp://HOST:PORT"),
    worker: Optional[str] = typer.Option(None, "--worker", help="with --scheduler: name or address of the vehicle's worker"),
    resource: Optional[str] = typer.Option(None, "--resource", help="with --scheduler: a worker resource, e.g. vehicle=1"),
    out: Optional[Path] = typer.Option(None, "--out", help="run directory (default runs/cosim-<name>)"),
    resume: Optional[Path] = typer.Option(None, "--resume", help="continue the co-simulation stored in this directory"),
    timeout: float = typer.Option(600.0, "--timeout", help="seconds to wait for each wear-intensity file"),
    records: str = typer.Option("full", "--records", help="'full' (rows as in-process) or 'minimal' (no trace, running means)"),
    quiet: bool = typer.Option(False, "--quiet", help="no progress bar"),
) -> None:
    """Run the outer loop (geometry updating) with the wear collections made by the vehicle.

    With --exchange the vehicle is 'railwear cosim vehicle' (or any program speaking the
    file protocol); with --scheduler it is a Dask worker chosen by --worker or --resource.
    """
    import tomllib

    from railwear.distributed.file_exchange import CosimTimeout
    from railwear.distributed.transport import drive
    from railwear.evolution.commands import _progress_bar
    from railwear.evolution.driver import summary
    from railwear.io.config import ConfigError, build_config
    from railwear.io.results import ResultsStore

    if timeout <= 0:
        _fail(f"--timeout {timeout}: must be > 0 s")
    if (exchange is None) == (scheduler is None):
        _fail("give either --exchange DIR (file protocol) or --scheduler ADDR (Dask), not both or neither")
    resources = None
    if scheduler is not None:
        if (worker is None) == (resource is None):
            _fail("with --scheduler give the vehicle's --worker NAME or a --resource NAME=AMOUNT (one of them)")
        if resource is not None:
            name, equals, amount = resource.partition("=")
            try:
                resources = {name.strip(): float(amount)}
            except ValueError:
                resources = None
            if not equals or not name.strip() or resources is None:
                _fail(f"--resource {resource!r}: write NAME=AMOUNT, e.g. vehicle=1")
    if records not in ("full", "minimal"):
        _fail(f"--records {records!r}: allowed are 'full' and 'minimal'")
    if resume is not None:
        if target is not None:
            _fail("give either CONFIG or --resume DIR, not both")
        store = ResultsStore(resume)
        if not store.exists():
            _fail(f"--resume {resume}: no run journal there to continue from")
        try:
            config = build_config(tomllib.loads(store.load().attrs["config_toml"]), source=str(store.run_file))
        except ConfigError as exc:
            _fail(str(exc))
            return
        out_dir = resume
    elif target is None:
        _fail("give 'benchmark' or a CONFIG.toml file (or --resume DIR)")
        return
    else:
        config = _load_run_config(target)
        out_dir = out or Path("runs") / f"cosim-{Path(target).stem}"
    progress, update = _progress_bar(config.outer.final_time)
    started = time.perf_counter()
    if scheduler is not None:
        from railwear.distributed.dask_collector import drive_on_dask

        logging.getLogger("distributed").setLevel(logging.ERROR)
        try:
            with progress if not quiet else contextlib.nullcontext():
                outcome = drive_on_dask(config, scheduler, out_dir, worker=worker, resources=resources,
                                        resume=resume is not None, timeout=timeout,
                                        progress=None if quiet else update)
        except (FileExistsError, OSError, TimeoutError) as exc:
            _fail(str(exc))
            return
        figures = summary(outcome, wall_time=time.perf_counter() - started)
        typer.echo(f"wrote {Path(out_dir) / 'results.nc'} and summary.json (collections on Dask at {scheduler})")
        for key, value in figures.items():
            typer.echo(f"  {key:24s} {value}")
        return
    try:
        with progress if not quiet else contextlib.nullcontext():
            outcome, collector = drive(config, exchange, out_dir, resume=resume is not None, timeout=timeout,
                                       records=records, progress=None if quiet else update)
    except (FileExistsError, FileNotFoundError) as exc:
        _fail(str(exc))
        return
    except CosimTimeout as exc:
        _fail(f"{exc}; continue later with: railwear cosim driver --exchange {exchange} --resume {out_dir}", code=3)
        return
    figures = summary(outcome, wall_time=time.perf_counter() - started)
    typer.echo(f"wrote {Path(out_dir) / 'results.nc'} and summary.json ({collector.next_exchange} exchanges)")
    for key, value in figures.items():
        typer.echo(f"  {key:24s} {value}")


def sweep(
    config_path: Path = typer.Argument(..., help="sweep file (TOML): [sweep], [base], [[case]] and/or [grid]"),
    out: Path = typer.Option(..., "--out", help="output directory (sweep.nc, cases.json)"),
    scheduler: Optional[str] = typer.Option(None, "--scheduler", help="address of a running Dask scheduler, tcp://HOST:PORT"),
    workers: Optional[int] = typer.Option(None, "--workers", help="LocalCluster workers (default: one per core); 0 = serial, no Dask"),
    quiet: bool = typer.Option(False, "--quiet", help="no progress bar"),
) -> None:
    """Run a set of independent cases on Dask and gather them into one Dataset (dimension 'case')."""
    from railwear.distributed.sweep import SweepError, load_sweep, run_sweep, write_sweep

    if workers is not None and workers < 0:
        _fail(f"--workers {workers}: must be >= 0")
    if scheduler is not None and workers is not None:
        _fail("give --scheduler or --workers, not both")
    try:
        spec = load_sweep(config_path)
    except SweepError as exc:
        _fail(str(exc))
        return
    logging.getLogger("distributed").setLevel(logging.ERROR)
    outcome = run_sweep(spec, scheduler=scheduler, workers=workers, progress=not quiet)
    paths = write_sweep(outcome, out)
    failed = [c for c in outcome.cases if c.error]
    typer.echo(f"{len(outcome.cases) - len(failed)} of {len(outcome.cases)} cases finished in "
               f"{outcome.wall_time:.1f} s; wrote {', '.join(str(p) for p in paths)}")
    for case in failed:
        typer.secho(f"  case {case.index} ({case.label}) failed: {case.error}", fg=typer.colors.RED, err=True)
    if failed:
        raise typer.Exit(code=1)


def sweep_study(
    study: str = typer.Argument(..., help="polygonisation-map, high-speed or random-ground (the studies with a case map)"),
    out: Path = typer.Option(..., "--out", help="output directory (the study's files)"),
    scheduler: Optional[str] = typer.Option(None, "--scheduler", help="address of a running Dask scheduler, tcp://HOST:PORT"),
    workers: Optional[int] = typer.Option(None, "--workers", help="LocalCluster workers (default: one per core)"),
    moments: Optional[str] = typer.Option(None, "--moments", help="polygonisation-map: drive moments [N m], comma-separated"),
    quiet: bool = typer.Option(False, "--quiet", help="no progress bar"),
) -> None:
    """Run a study of 'railwear study' with its independent cases on Dask instead of a process pool."""
    from distributed import Client

    from railwear.distributed.studies import STUDIES, CaseError, run_study_on_dask
    from railwear.distributed.sweep import _warm_up, _worker_warm_up, local_cluster

    if study not in STUDIES:
        _fail(f"study {study!r}: choose one of {', '.join(STUDIES)}")
    if workers is not None and workers < 1:
        _fail(f"--workers {workers}: must be >= 1")
    if scheduler is not None and workers is not None:
        _fail("give --scheduler or --workers, not both")
    options = {}
    if moments is not None:
        if study != "polygonisation-map":
            _fail("--moments applies to polygonisation-map only")
        try:
            options["moments"] = [float(part) for part in moments.split(",")]
        except ValueError:
            _fail(f"--moments {moments!r}: give comma-separated numbers, e.g. -225,-500")
        bad = [m for m in options["moments"] if not m < 0]
        if bad:
            _fail(f"--moments: {bad[0]} N m; drive moments must be negative (forward rolling)")
    logging.getLogger("distributed").setLevel(logging.ERROR)
    _warm_up()
    started = time.perf_counter()
    try:
        if scheduler is not None:
            with Client(scheduler, timeout="30s") as client:
                client.run(_worker_warm_up)
                paths = run_study_on_dask(study, out, client, progress=not quiet, **options)
        else:
            with local_cluster(workers) as cluster, Client(cluster) as client:
                client.run(_worker_warm_up)
                paths = run_study_on_dask(study, out, client, progress=not quiet, **options)
    except CaseError as exc:
        _fail(str(exc), code=1)
        return
    typer.echo(f"{study} on Dask in {time.perf_counter() - started:.1f} s; wrote:")
    for path in paths:
        typer.echo(f"  {path}")


def register(app: typer.Typer) -> None:
    app.command("sweep")(sweep)
    app.command("sweep-study")(sweep_study)
    app.add_typer(cosim_app, name="cosim")
