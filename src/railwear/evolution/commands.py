"""``railwear run`` and ``railwear plot``: the two-scale wear run and its figures."""

from __future__ import annotations

import contextlib
import time
from pathlib import Path
from typing import Optional

import typer

from railwear.io.config import ConfigError, benchmark_config, build_config, load_config


def _fail(message: str) -> None:
    typer.secho(f"error: {message}", fg=typer.colors.RED, err=True)
    raise typer.Exit(code=2)


def _progress_bar(final_time: float):
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    progress = Progress(
        TextColumn("outer step {task.fields[step]:>4}"),
        TextColumn("T = {task.completed:7.3f} / {task.total:.3f}"),
        TextColumn("order {task.fields[order]:>2}"),
        BarColumn(),
        TimeElapsedColumn(),
        TextColumn("ETA"),
        TimeRemainingColumn(),
        transient=False,
    )
    task = progress.add_task("run", total=final_time, step=0, order="-")

    def update(step: int, slow_time: float, order: int, _final: float) -> None:
        progress.update(task, completed=min(slow_time, final_time), step=step, order=str(order))

    return progress, update


def _execute(config, out: Path, resume: bool, quiet: bool) -> dict:
    from railwear.evolution.driver import Driver, build_simulation, summary
    from railwear.io.results import ResultsStore

    store = ResultsStore(out)
    simulation = build_simulation(config)
    started = time.perf_counter()
    progress, update = _progress_bar(config.outer.final_time)
    with progress if not quiet else contextlib.nullcontext():
        callback = None if quiet else update
        driver = Driver.resume(simulation, store, callback) if resume else Driver(simulation, store, callback)
        outcome = driver.run()
    figures = summary(outcome, wall_time=time.perf_counter() - started)
    store.write_summary(figures)
    return figures


def run(
    target: Optional[str] = typer.Argument(None, help="'benchmark' or a CONFIG.toml file"),
    moment: Optional[float] = typer.Option(None, "--moment", help="benchmark: driving moment M [N m] (spec: -225)"),
    final_time: Optional[float] = typer.Option(
        None, "--final-time", help="final slow time T [1e6 s] (benchmark: until lift-off, capped at 20)"),
    out: Optional[Path] = typer.Option(None, "--out", help="run directory (default runs/<name>)"),
    resume: Optional[Path] = typer.Option(None, "--resume", help="continue the run stored in this directory"),
    quiet: bool = typer.Option(False, "--quiet", help="no progress bar"),
) -> None:
    """Run the two-scale wear loop and write results.nc and summary.json into the run directory."""
    from railwear.io.results import ResultsStore

    try:
        if resume is not None:
            store = ResultsStore(resume)
            if not store.exists():
                _fail(f"--resume {resume}: no {store.path.name} there to continue from")
            with store.open() as dataset:
                import tomllib

                config = build_config(tomllib.loads(dataset.attrs["config_toml"]), source=str(store.path))
            out_dir = resume
        elif target is None:
            _fail("give 'benchmark' or a CONFIG.toml file (or --resume DIR)")
            return
        elif target == "benchmark":
            config = benchmark_config(moment=moment, final_time=final_time)
            out_dir = out or Path("runs/benchmark")
        else:
            path = Path(target)
            if not path.exists():
                _fail(f"config file {target!r} not found (or say 'benchmark')")
            config = load_config(path)
            overrides = {}
            if moment is not None:
                overrides.setdefault("model", {})["moment"] = moment
            if final_time is not None:
                overrides.setdefault("outer", {})["final_time"] = final_time
            if overrides:
                data = config.model_dump()
                for section, values in overrides.items():
                    data[section].update(values)
                config = build_config(data, source=f"{path} with command-line options")
            out_dir = out or Path("runs") / path.stem
    except ConfigError as exc:
        _fail(str(exc))
        return
    if resume is None and ResultsStore(out_dir).exists():
        _fail(f"{out_dir} already holds a run; continue it with --resume {out_dir} or choose another --out")
    figures = _execute(config, Path(out_dir), resume is not None, quiet)
    typer.echo(f"wrote {Path(out_dir) / 'results.nc'} and summary.json")
    for key, value in figures.items():
        typer.echo(f"  {key:24s} {value}")


def plot(
    directory: Path = typer.Argument(..., help="run directory with results.nc"),
    times: Optional[str] = typer.Option(None, "--times", help="slow times for the P_bar plot, e.g. 0,2,4"),
) -> None:
    """Write the run's figures (PNG) into DIR/figures."""
    from railwear.plots.benchmark import plot_run

    if not (directory / "results.nc").exists():
        _fail(f"{directory}: no results.nc (run 'railwear run' first)")
    selected = None
    if times:
        try:
            selected = [float(t) for t in times.split(",")]
        except ValueError:
            _fail(f"--times {times!r}: give comma-separated numbers, e.g. 0,2,4")
    for path in plot_run(directory, times=selected):
        typer.echo(f"wrote {path}")


def register(app: typer.Typer) -> None:
    app.command("run")(run)
    app.command("plot")(plot)
