"""CLI: ``railwear MODEL stability | simulate | bifurcation | curving`` for every model.

The four analyses are written once here and registered on a model's typer group by
:func:`add_analysis_commands` (``railwear wheelset ...`` in :mod:`railwear.wheelset.commands`,
``railwear vehicle ...`` in :mod:`railwear.vehicle.commands`). What differs per model sits
behind the model's adapter, which lives with the model
(:data:`railwear.wheelset.analysis_adapter.WHEELSET`,
:data:`railwear.vehicle.analysis_adapter.VEHICLE`): how a config becomes a run config and a
model, what ``summary.json`` records of the run, the textbook reference or the critical mode's
body of the stability scan, the bifurcation sweep, the curving rows, the figures. An adapter
has the attributes and methods of :class:`Analyses`.

Every command checks everything it is given before it writes anything: a mistake is one line
on stderr naming the option, file, key or value and what is allowed, exit code 2, nothing
written. A result that is not valid (a run that fails or covers no time, or, for a model whose
adapter says so, stops on an event; a linearisation that is not finite; a hunting run off the
contact tables or too short to classify; a curve radius not converged or off the tables) is one
line on stderr, exit code 4, the results kept (and listed on stdout, as after a valid run).
Files are written to a temporary name and renamed, so an earlier result is never left half
overwritten.
"""

from __future__ import annotations

import csv
import io
import json
import math
import time
from pathlib import Path
from typing import Callable, Optional, Protocol

import numpy as np
import typer

RESULT_NOT_VALID = 4  # exit code: the files are written, but the result is not valid (README, "Mistakes")
MIN_RADIUS = 50.0  # [m]: tighter than any running line's curve (tram loops aside)
MAX_CANT = 0.2  # [m]
OUT_HELP = "output directory (created; files of the same name are replaced)"
AMPLITUDE_HELP = ("finite-difference step of the linearisation (m; lateral displacement; angles use the same "
                  "number in rad, rates ten times it per s)")
LINEARISATION_HELP = ("secant (central differences over +-amplitude) or harmonic (describing function of a "
                      "harmonic motion of that amplitude)")
SCHEDULER_HELP = "address of a running Dask scheduler, e.g. tcp://HOST:8786 (default: a LocalCluster on this machine)"
WORKERS_HELP = "LocalCluster worker processes (count; default: one per core; 0: serial in this process)"
INVALID_MEANING = {"off_table": "beyond the contact tables", "stopped": "the integration ended early",
                   "too_short": "too few samples, raise --duration"}


class Analyses(Protocol):
    """What a model offers the analysis commands (its adapter, beside the model)."""

    name: str  # the typer group and the first word of every message: "wheelset", "vehicle"
    example_config: str  # a shipped config, named in the messages: "configs/wheelset_textbook.toml"
    config_help: str  # the CONFIG argument's help
    set_example: str  # a --set example: "wheelset.yaw_stiffness=2e6"
    max_speed: float  # [m/s] the largest speed the commands take
    disturbed: str  # what an initial lateral displacement shifts: "the wheelset", "every wheelset"
    default_radii: str | None  # curving's default --radius (None: the option is required)
    curving_speed_bounded: bool  # curving refuses a speed beyond the unbalanced-acceleration bound in its tightest radius
    help: dict  # the help text of each command: {"stability": ..., "simulate": ..., ...}
    event_stop_not_valid: bool  # simulate: a run stopped by a model event (Nadal, Y/Q, off_table) exits 4

    def check(self, data: dict, config: Path, command: str) -> None: ...  # the file is this model's (ConfigError)

    def run_config(self, data: dict, config: Path): ...  # the --set overrides applied; ConfigError naming key/value

    def model(self, run_config, speed: float | None = None, events: bool | None = None): ...

    def record(self, config: Path, run_config, overrides: list[str]) -> dict: ...  # for summary.json

    def initial_state(self, model, lateral: float) -> np.ndarray: ...

    def simulation_figures(self, ds, model, directory: Path) -> object: ...

    def stability(self, model, result, speeds, amplitude: float, method: str) -> tuple[dict, Callable]: ...

    def sweep(self, model, speeds, settings=None, **kwargs): ...  # a BifurcationResult

    bifurcation_columns: tuple  # extra bifurcation.csv columns: (column, start, key of the run)
    bifurcation_entries: dict  # extra summary.json entries of bifurcation

    def plot_bifurcation(self, result, path: Path, title: str, linear_critical_speed) -> object: ...

    def curving(self, model, radii, *, cant: float, speed: float, progress) -> tuple: ...
    # (curving.csv's columns, its rows, summary.json's entries, draw(path, title) for curving.png,
    #  [(radius [m], what is wrong) for every radius without a valid steady state])


class _UserError(Exception):
    """A user mistake: printed as one line, exit 2."""


def _say(group: str, command: str, message: str, code: int) -> None:
    typer.echo(f"railwear {group} {command}: {' '.join(str(message).split())}", err=True)
    raise typer.Exit(code=code)


def _progress(total: int, label: str, enabled: bool = True):
    """A rich progress bar (context manager yielding an ``advance()`` callable), or a no-op."""
    from contextlib import contextmanager

    @contextmanager
    def bar():
        if not enabled:
            yield lambda: None
            return
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

        with Progress(TextColumn(label), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(), transient=True) as p:
            task = p.add_task(label, total=total)
            yield lambda: p.update(task, advance=1)

    return bar()


# ---------------------------------------------------------------------------------------
# checks shared by the commands (each raises _UserError naming the value)


def _kmh_hint(value: float, limit: float, example: str) -> str:
    from railwear.track.curves import KMH

    return f" (it looks like km/h: the unit is m/s, e.g. {example})" if value / KMH <= limit else ""


def parse_speeds(text: str, limit: float, option: str = "--speeds") -> np.ndarray:
    """--speeds in m/s (:func:`railwear.analysis.stability.parse_range`), at most ``limit``; a
    sweep beyond it that fits in km/h is said to look like km/h."""
    from railwear.analysis.stability import StabilityError, parse_range
    from railwear.track.curves import KMH

    try:
        values = parse_range(text, option)
    except StabilityError as exc:
        raise _UserError(str(exc)) from None
    top = float(values[-1])
    if top > limit:
        if ":" in text:
            start, stop, step = (float(p) for p in text.split(":"))
            example = f"{start / KMH:.4g}:{stop / KMH:.4g}:{step / KMH:.4g}"
        else:
            example = ",".join(f"{v / KMH:.4g}" for v in values)
        raise _UserError(f"{option} {text!r}: speeds must be at most {limit:g} m/s (got {top:g})"
                         f"{_kmh_hint(top, limit, example)}")
    return values


def check_speed(value: float, limit: float, option: str = "--speed") -> float:
    """A forward speed in m/s: finite, > 0, at most ``limit`` (a km/h value named as such)."""
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise _UserError(f"{option} = {value!r} is not allowed: a positive number of m/s")
    if value > limit:
        from railwear.track.curves import KMH

        raise _UserError(f"{option} = {value!r} is not allowed: at most {limit:g} m/s"
                         f"{_kmh_hint(value, limit, f'{value / KMH:.4g}')}")
    return float(value)


def parse_overrides(items: list[str] | None) -> dict:
    """['wheelset.mass=1250', ...] -> {'wheelset': {'mass': 1250.0}}; _UserError naming the item."""
    import tomllib

    nested: dict = {}
    for item in items or []:
        key, sep, text = item.partition("=")
        parts = key.strip().split(".")
        if not sep or len(parts) != 2 or not all(p.strip() for p in parts):
            raise _UserError(f"--set {item!r}: give SECTION.KEY=VALUE, e.g. wheelset.yaw_stiffness=2e6")
        try:
            value = tomllib.loads(f"v = {text.strip()}")["v"]
        except tomllib.TOMLDecodeError:
            value = text.strip()  # a bare word: a string (e.g. creep.law=polach)
        nested.setdefault(parts[0].strip(), {})[parts[1].strip()] = value
    return nested


def load_run_config(adapter: Analyses, config: Path, overrides: list[str] | None, command: str):
    """The model's run config of a config file with the ``--set`` overrides applied;
    _UserError naming the file/key/value."""
    from railwear.io.config import ConfigError, read_toml

    if not config.is_file():
        raise _UserError(f"CONFIG {str(config)!r}: no such file (give a {adapter.name} TOML config, e.g. "
                         f"{adapter.example_config})")
    nested = parse_overrides(overrides)
    try:
        data = read_toml(config)
        adapter.check(data, config, command)
        for section, table in nested.items():
            current = data.setdefault(section, {})
            if not isinstance(current, dict):
                raise _UserError(f"--set {section}.*: {section!r} is not a section of {config}")
            current.update(table)
        return adapter.run_config(data, config)
    except ConfigError as exc:  # already names the file, key and value
        raise _UserError(str(exc)) from None


def build_model(adapter: Analyses, config: Path, run_config, speed: float | None = None,
                events: bool | None = None):
    from railwear.io.config import ConfigError

    try:
        return adapter.model(run_config, speed=speed, events=events)
    except ConfigError as exc:
        raise _UserError(str(exc)) from None
    except (ValueError, OSError) as exc:  # ModelError, missing profile files, ...
        raise _UserError(f"{config}: {exc}") from None


def check_out(out: Path) -> Path:
    if out.exists() and not out.is_dir():
        raise _UserError(f"--out {str(out)!r} is a file, not a directory")
    parent = out
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise _UserError(f"--out {str(out)!r}: {parent} is a file, not a directory")
    return out


def hold_out(out: Path, group: str, command: str) -> list[Path]:
    """Create ``out`` and hold it for ``railwear GROUP COMMAND`` until the command ends
    (railwear.io.run_directory: locked; another command's run or other files in it are refused);
    the directories created, for :func:`release_out`."""
    from railwear.io.results import RunStoreError
    from railwear.io.run_directory import hold_run_directory

    try:
        return hold_run_directory(out, f"{group} {command}")
    except RunStoreError as exc:
        raise _UserError(str(exc)) from None


def release_out(created: list[Path]) -> None:
    from railwear.io.results import remove_if_unused

    remove_if_unused(created)


# ---------------------------------------------------------------------------------------
# writing


def _clean(value):
    """JSON-ready: NaN and inf as null, numpy scalars as Python numbers, recursively."""
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    return value


def atomic(path: Path, write: Callable[[Path], object]) -> Path:
    """``write(tmp)`` then rename tmp to ``path`` (the temporary keeps the suffix for matplotlib)."""
    tmp = path.with_name(f".{path.stem}.partial{path.suffix}")
    try:
        write(tmp)
        tmp.replace(path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def write_text(path: Path, text: str) -> Path:
    return atomic(path, lambda tmp: tmp.write_text(text))


def write_json(path: Path, data: dict) -> Path:
    return write_text(path, json.dumps(_clean(data), indent=2) + "\n")


def write_csv(path: Path, header, rows) -> Path:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(header)
    writer.writerows(rows)
    return write_text(path, buffer.getvalue())


def number(value) -> str:
    """A CSV cell: integers and flags as integers, every other number to 10 significant digits."""
    if isinstance(value, (bool, np.bool_)):
        return str(int(value))
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    return f"{float(value):.10g}"


# ---------------------------------------------------------------------------------------
# stability


def write_stability(adapter: Analyses, model, speeds: np.ndarray, out: Path, amplitude: float,
                    method: str = "secant", progress: bool = False, title: str = "model",
                    record: dict | None = None) -> list[Path]:
    """stability.csv, summary.json (with the model's own entries: the textbook reference, the
    critical mode's body) and root_locus.png; StabilityError if the linearisation is not finite."""
    from railwear.analysis.stability import model_scan

    started = time.perf_counter()
    with _progress(len(speeds), "eigenvalues", progress) as advance:
        result = model_scan(model, speeds, amplitude=amplitude, method=method, progress=advance)
    entries, draw = adapter.stability(model, result, speeds, amplitude, method)
    entries = dict(entries)
    summary = result.summary()
    summary["linearisation_amplitude_m"] = amplitude
    summary["linearisation"] = method
    summary["units"] = {"linear_critical_speed_m_s": "m/s", "hunting_frequency_hz": "Hz",
                        "linearisation_amplitude_m": "m", **entries.pop("units", {})}
    summary.update(entries)
    summary["wall_time_s"] = time.perf_counter() - started
    summary.update(record or {})
    out.mkdir(parents=True, exist_ok=True)
    rows = [[number(v), number(re), number(f)] for v, re, f in zip(result.speeds, result.max_real_part, result.frequency)]
    paths = [write_csv(out / "stability.csv", ["speed_m_s", "max_real_part_1_s", "frequency_hz"], rows),
             write_json(out / "summary.json", summary)]
    paths.append(atomic(out / "root_locus.png", lambda tmp: draw(tmp, title)))
    return paths


def _stability_command(adapter: Analyses):
    group = adapter.name

    def stability(
        config: Path = typer.Argument(..., help=adapter.config_help, show_default=False),
        speeds: str = typer.Option("5:150:1", "--speeds", help=_speeds_help(adapter)),
        amplitude: float = typer.Option(1e-5, "--amplitude", help=AMPLITUDE_HELP),
        linearisation: str = typer.Option("secant", "--linearisation", help=LINEARISATION_HELP),
        overrides: Optional[list[str]] = typer.Option(None, "--set", help=_set_help(adapter)),
        out: Path = typer.Option(Path(f"runs/{group}-stability"), "--out", help=OUT_HELP),
        progress: bool = typer.Option(True, "--progress/--no-progress", help="show a progress bar"),
    ) -> None:
        try:
            values = parse_speeds(speeds, adapter.max_speed)
            if not (math.isfinite(amplitude) and 0 < amplitude <= 0.01):
                raise _UserError(f"--amplitude {amplitude!r}: must be in (0, 0.01] m")
            if linearisation not in ("secant", "harmonic"):
                raise _UserError(f"--linearisation {linearisation!r}: choose secant or harmonic")
            check_out(out)
            run_config = load_run_config(adapter, config, overrides, "stability")
            model = build_model(adapter, config, run_config, speed=float(values[0]))
            created = hold_out(out, group, "stability")
        except _UserError as exc:
            _say(group, "stability", str(exc), 2)
            return
        from railwear.analysis.stability import StabilityError

        try:
            paths = write_stability(adapter, model, values, out, amplitude, linearisation, progress, title=config.stem,
                                    record=adapter.record(config, run_config, list(overrides or [])))
        except StabilityError as exc:
            release_out(created)
            _say(group, "stability", f"{exc}; nothing written", RESULT_NOT_VALID)
            return
        for path in paths:
            typer.echo(f"wrote {path}")
        summary = json.loads((out / "summary.json").read_text())
        vc, fh = summary["linear_critical_speed_m_s"], summary["hunting_frequency_hz"]
        if vc is None:
            typer.echo(f"stable over {values[0]:g} ... {values[-1]:g} m/s"
                       + (" (already unstable at the lowest speed)" if summary["unstable_at_lowest_speed"] else ""))
        else:
            body = summary.get("critical_mode_body")
            typer.echo(f"linear critical speed {vc:.3f} m/s, hunting frequency {fh:.3f} Hz"
                       + (f", critical mode mostly {body}" if body else ""))

    return stability


# ---------------------------------------------------------------------------------------
# simulate


def _simulate_command(adapter: Analyses):
    group = adapter.name

    def simulate(
        config: Path = typer.Argument(..., help=adapter.config_help, show_default=False),
        speed: Optional[float] = typer.Option(None, "--speed", help=f"forward speed V (m/s; default: simulation.speed; "
                                                                     f"at most {adapter.max_speed:g})"),
        duration: Optional[float] = typer.Option(None, "--duration",
                                                 help="simulated time (s; default: simulation.duration)"),
        initial_lateral: Optional[float] = typer.Option(
            None, "--initial-lateral",
            help=f"initial lateral displacement of {adapter.disturbed} (m; default: simulation.initial_lateral)"),
        output_step: Optional[float] = typer.Option(None, "--output-step",
                                                    help="time between output samples (s; default: simulation.output_step)"),
        no_events: bool = typer.Option(False, "--no-events",
                                       help="do not stop on wheel unloading, Nadal or Y/Q events (off_table still stops)"),
        overrides: Optional[list[str]] = typer.Option(None, "--set", help=_set_help(adapter)),
        out: Path = typer.Option(Path(f"runs/{group}-simulate"), "--out", help=OUT_HELP + " (results.nc, figures/)"),
        figures: bool = typer.Option(True, "--figures/--no-figures", help="write the figures"),
    ) -> None:
        try:
            check_out(out)
            run_config = load_run_config(adapter, config, overrides, "simulate")
            sim = run_config.simulation
            speed_given = speed is not None
            v = check_speed(sim.speed if speed is None else speed, adapter.max_speed,
                            "--speed" if speed_given else "simulation.speed")
            duration = sim.duration if duration is None else duration
            output_step = sim.output_step if output_step is None else output_step
            initial = sim.initial_lateral if initial_lateral is None else initial_lateral
            for option, value in (("--duration", duration), ("--output-step", output_step)):
                if not (math.isfinite(value) and value > 0):
                    raise _UserError(f"{option} = {value!r} is not allowed: a positive number of s")
            if output_step > duration:  # one sample at t = 0: nothing simulated ("0 s simulated, outcome completed")
                raise _UserError(f"--output-step = {output_step!r} s is longer than --duration = {duration!r} s: no "
                                 "sample after t = 0; give an output step at most the duration")
            if duration / output_step > 2e6:
                raise _UserError(f"--duration / --output-step = {duration / output_step:.3g} samples is too many "
                                 "(at most 2e6)")
            limit = run_config.profiles.shift_limit
            if not (math.isfinite(initial) and abs(initial) <= limit):
                mm = (f" (it looks like mm: the unit is m, e.g. {initial / 1e3:g})"
                      if math.isfinite(initial) and abs(initial / 1e3) <= limit else "")
                raise _UserError(f"--initial-lateral = {initial!r} is not allowed: a lateral displacement in m within "
                                 f"+-profiles.shift_limit = {limit:g} m{mm}")
            if run_config.track.kind == "curve":
                from railwear.track.curves import curve_speed_problem

                problem = curve_speed_problem(v, run_config.track.radius, run_config.track.cant,
                                              run_config.track.cant_base)
                if problem:
                    raise _UserError(f"{config}: [track] and {'--speed' if speed_given else 'simulation.speed'}: "
                                     f"{problem}")
            model = build_model(adapter, config, run_config, speed=v, events=False if no_events else None)
            hold_out(out, group, "simulate")
        except _UserError as exc:
            _say(group, "simulate", str(exc), 2)
            return
        import warnings

        with warnings.catch_warnings():
            # the integrator's outcome says what went wrong; numpy's overflow warnings of a diverging
            # state would only repeat it as several lines
            warnings.simplefilter("ignore", RuntimeWarning)
            ds = model.simulate(duration, adapter.initial_state(model, initial), output_step)
        record = adapter.record(config, run_config, list(overrides or []))
        ds.attrs["overrides"] = json.dumps(record["overrides"])
        ds.attrs["config_file"] = str(config)
        path = atomic(out / "results.nc", lambda tmp: ds.to_netcdf(tmp))
        simulated = float(ds["time"].values[-1])
        summary_path = out / "summary.json"
        outcome = ds.attrs["outcome"]
        if outcome not in ("completed", "event"):
            summary_path.unlink(missing_ok=True)  # an earlier run's summary would describe another result
            _say(group, "simulate", f"the integration failed at t = {simulated:.4g} s of {duration:g} s "
                 f"({ds.attrs['message']}); the samples before it are in {path} (no summary.json), not a valid result",
                 RESULT_NOT_VALID)
        if figures:
            adapter.simulation_figures(ds, model, out / "figures")
        amplitude = float(np.nanmax(np.abs(ds["lateral_displacement"].values)))
        event = bool(ds.attrs["event_code"])
        summary = {"outcome": outcome, "message": ds.attrs["message"], "speed_m_s": v,
                   "duration_s": duration, "simulated_s": simulated, "output_step_s": output_step,
                   "initial_lateral_m": initial, "events": not no_events,
                   "event_name": ds.attrs["event_name"] or None,
                   "event_time_s": ds.attrs["event_time_s"] if event else None,
                   "max_abs_lateral_displacement_m": amplitude, **record}
        write_json(summary_path, summary)
        if outcome == "event" and adapter.event_stop_not_valid:
            _say(group, "simulate", f"stopped by the event {ds.attrs['message'] or ds.attrs['event_name']}, before "
                 f"the end at {duration:g} s; results kept in {path}", RESULT_NOT_VALID)
        if ds["time"].size < 2 or not simulated > 0:
            _say(group, "simulate", f"the run covers no time ({ds.attrs['message']}); results kept in {path}",
                 RESULT_NOT_VALID)
        typer.echo(f"{group} simulate: V = {v:g} m/s, {simulated:g} s simulated, outcome {outcome}"
                   + (f" ({ds.attrs['event_name']} at t = {ds.attrs['event_time_s']:.4g} s)" if event else "")
                   + f", max |y| = {amplitude * 1e3:.3f} mm -> {path}")

    return simulate


# ---------------------------------------------------------------------------------------
# bifurcation


def run_on_client(model, speeds, client, settings=None, progress: bool = False, sweep=None):
    """The bifurcation sweep with every speed one pure task on ``client``'s cluster.

    The model goes to every worker once (``client.scatter(..., broadcast=True)``); the tasks
    carry its key only and are keyed by index and content (``distributed.studies.dask_map``).
    ``sweep``: the model's sweep function, ``sweep(model, speeds, settings, mapper=, model_ref=,
    workers=)`` (default :func:`railwear.analysis.bifurcation.run_bifurcation`, the wheelset's;
    an adapter passes its own).
    """
    from railwear.analysis.bifurcation import BifurcationSettings, run_bifurcation, warm_up
    from railwear.distributed.studies import dask_mapper

    settings = settings or BifurcationSettings()
    sweep = sweep or run_bifurcation
    client.run(warm_up, model)
    shared = client.scatter(model, broadcast=True, hash=True)
    workers = len(client.scheduler_info().get("workers", {}))
    return sweep(model, speeds, settings, mapper=dask_mapper(client, progress), model_ref=shared, workers=workers)


def run_on_dask(model, speeds, settings=None, *, scheduler: str | None = None, workers: int | None = None,
                progress: bool = False, sweep=None):
    """The sweep on a new LocalCluster (``workers`` processes, default one per core), on the
    cluster at ``scheduler``, or serially in this process (``workers=0``); ``sweep`` as in
    :func:`run_on_client` (the default sweep's speeds and states are checked before a cluster starts)."""
    from railwear.analysis.bifurcation import check_speeds, run_bifurcation, warm_up

    if sweep is None:
        sweep = run_bifurcation
        speeds = check_speeds(model, speeds)
    if workers == 0:
        return sweep(model, speeds, settings)
    from distributed import Client

    from railwear.distributed.sweep import local_cluster

    warm_up(model)  # compile into the on-disk cache once, so the workers load it
    if scheduler is not None:
        with Client(scheduler, timeout="30s") as client:
            return run_on_client(model, speeds, client, settings, progress, sweep)
    with local_cluster(workers) as cluster, Client(cluster) as client:
        return run_on_client(model, speeds, client, settings, progress, sweep)


BIFURCATION_COLUMNS = ("speed_m_s", "amplitude_large_disturbance_m", "amplitude_small_disturbance_m",
                       "state_large_disturbance", "state_small_disturbance", "ratio_large", "ratio_small")


def write_bifurcation(adapter: Analyses, result, out: Path, *, title: str = "model",
                      linear_critical_speed: float | None = None, record: dict | None = None) -> list[Path]:
    """bifurcation.csv, summary.json and bifurcation.png of a sweep's result."""
    rows = []
    for case in result.cases:
        large, small = case["large"], case["small"]
        rows.append([number(case["speed"]), number(large["amplitude"]), number(small["amplitude"]),
                     large["state"], small["state"], f"{large['ratio']:.6g}", f"{small['ratio']:.6g}",
                     *(number(case[start][key]) for _, start, key in adapter.bifurcation_columns)])
    summary = result.summary()
    summary["linear_critical_speed_m_s"] = linear_critical_speed
    summary.update(adapter.bifurcation_entries)
    summary["units"] = {"nonlinear_critical_speed_m_s": "m/s", "amplitudes": "m (half peak-to-peak of y)"}
    summary.update(record or {})
    out.mkdir(parents=True, exist_ok=True)
    header = BIFURCATION_COLUMNS + tuple(column for column, _, _ in adapter.bifurcation_columns)
    paths = [write_csv(out / "bifurcation.csv", header, rows), write_json(out / "summary.json", summary)]
    paths.append(atomic(out / "bifurcation.png", lambda tmp: adapter.plot_bifurcation(
        result, tmp, title=title, linear_critical_speed=linear_critical_speed)))
    return paths


def _bifurcation_command(adapter: Analyses):
    group = adapter.name

    def bifurcation(
        config: Path = typer.Argument(..., help=adapter.config_help, show_default=False),
        speeds: str = typer.Option(..., "--speeds", help=_speeds_help(adapter), show_default=False),
        scheduler: Optional[str] = typer.Option(None, "--scheduler", help=SCHEDULER_HELP),
        workers: Optional[int] = typer.Option(None, "--workers", help=WORKERS_HELP),
        duration: float = typer.Option(5.0, "--duration", help="simulated time per run (s)"),
        large: float = typer.Option(8e-3, "--large-disturbance",
                                    help=f"initial lateral displacement of {adapter.disturbed}, large start (m)"),
        small: float = typer.Option(0.5e-3, "--small-disturbance",
                                    help=f"initial lateral displacement of {adapter.disturbed}, small start (m)"),
        threshold: float = typer.Option(0.05e-3, "--threshold", help="amplitude below which a motion has decayed (m)"),
        overrides: Optional[list[str]] = typer.Option(None, "--set", help=_set_help(adapter)),
        out: Path = typer.Option(Path(f"runs/{group}-bifurcation"), "--out", help=OUT_HELP),
        progress: bool = typer.Option(True, "--progress/--no-progress", help="show a progress bar"),
    ) -> None:
        from railwear.analysis.bifurcation import BifurcationError, BifurcationSettings

        try:
            values = parse_speeds(speeds, adapter.max_speed)
            if workers is not None and workers < 0:
                raise _UserError(f"--workers {workers}: must be >= 0 (0 runs serially in this process)")
            if scheduler is not None and workers is not None:
                raise _UserError("--scheduler and --workers exclude each other (the scheduler's cluster has its workers)")
            if scheduler is not None and not scheduler.strip():
                raise _UserError("--scheduler '': give an address like tcp://HOST:8786")
            if scheduler is not None:
                from railwear.distributed.sweep import check_scheduler

                try:
                    check_scheduler(scheduler)  # 'foo' or nothing listening: one line now, not dask's traceback
                except ValueError as exc:
                    raise _UserError(str(exc)) from None
            if not (math.isfinite(large) and math.isfinite(small) and large > small > 0):
                raise _UserError(f"--large-disturbance {large!r} and --small-disturbance {small!r}: need large > "
                                 "small > 0 m")
            try:
                settings = BifurcationSettings(large_disturbance=large, small_disturbance=small, duration=duration,
                                               threshold=threshold)
            except BifurcationError as exc:
                raise _UserError(f"{exc} (--duration in s, --threshold in m)") from None
            check_out(out)
            run_config = load_run_config(adapter, config, overrides, "bifurcation")
            limit = run_config.profiles.shift_limit
            if large >= limit:
                raise _UserError(f"--large-disturbance {large:g}: must be below profiles.shift_limit = {limit:g} m "
                                 "(the contact tables' range)")
            model = build_model(adapter, config, run_config, speed=float(values[0]))
            hold_out(out, group, "bifurcation")
        except _UserError as exc:
            _say(group, "bifurcation", str(exc), 2)
            return
        from railwear.analysis.stability import StabilityError, model_scan

        try:
            linear = model_scan(model, values).critical_speed  # for the summary and the figure (cheap)
        except StabilityError:
            linear = None
        try:
            result = run_on_dask(model, values, settings, scheduler=scheduler, workers=workers, progress=progress,
                                 sweep=adapter.sweep)
        except OSError as exc:  # e.g. no scheduler at that address
            _say(group, "bifurcation", f"--scheduler {scheduler!r}: {exc}" if scheduler else str(exc), 2)
            return
        except (BifurcationError, StabilityError) as exc:
            _say(group, "bifurcation", str(exc), 2)
            return
        paths = write_bifurcation(adapter, result, out, title=config.stem, linear_critical_speed=linear,
                                  record=adapter.record(config, run_config, list(overrides or [])))
        for path in paths:
            typer.echo(f"wrote {path}")
        vnl = result.nonlinear_critical_speed
        typer.echo("no sustained limit cycle over the range" if vnl is None else f"nonlinear critical speed {vnl:.3f} m/s")
        invalid = result.invalid_runs
        if invalid:
            first = invalid[0]
            states = "; ".join(f"{state}: {INVALID_MEANING[state]}" for state in sorted({r["state"] for r in invalid}))
            _say(group, "bifurcation", f"{len(invalid)} of {2 * len(values)} runs measured no motion of the model "
                 f"({states}; first at {first['speed_m_s']:g} m/s from the {first['start']} disturbance); "
                 f"results in {out}, not valid", RESULT_NOT_VALID)

    return bifurcation


# ---------------------------------------------------------------------------------------
# curving


def write_curving(curving: tuple, out: Path, *, title: str, record: dict | None = None) -> list[Path]:
    """curving.csv (the model's rows), summary.json and curving.png of an adapter's curving result."""
    columns, rows, summary, draw, _ = curving
    summary = {**summary, **(record or {})}
    out.mkdir(parents=True, exist_ok=True)
    rows = [[number(value) for value in row] for row in rows]
    paths = [write_csv(out / "curving.csv", columns, rows), write_json(out / "summary.json", summary)]
    paths.append(atomic(out / "curving.png", lambda tmp: draw(tmp, title)))
    return paths


def _curving_command(adapter: Analyses):
    group = adapter.name
    required = adapter.default_radii is None

    def curving(
        config: Path = typer.Argument(..., help=adapter.config_help, show_default=False),
        radius: str = typer.Option(... if required else adapter.default_radii, "--radius", show_default=not required,
                                   help=f"curve radii (m): START:STOP:STEP or comma-separated, each >= {MIN_RADIUS:g}"),
        speed: Optional[float] = typer.Option(None, "--speed", help=f"forward speed (m/s; default: simulation.speed; "
                                                                     f"at most {adapter.max_speed:g})"),
        cant: float = typer.Option(0.0, "--cant", help=f"cant, the superelevation of the outer rail (m; 0..{MAX_CANT:g})"),
        overrides: Optional[list[str]] = typer.Option(None, "--set", help=_set_help(adapter)),
        out: Path = typer.Option(Path(f"runs/{group}-curving"), "--out", help=OUT_HELP),
        progress: bool = typer.Option(True, "--progress/--no-progress", help="show a progress bar"),
    ) -> None:
        from railwear.analysis.stability import StabilityError, parse_range

        try:
            try:
                radii = parse_range(radius, "--radius")
            except StabilityError as exc:
                raise _UserError(str(exc)) from None
            if radii[0] < MIN_RADIUS:
                km = f" (it looks like km: the unit is m, e.g. {radii[0] * 1e3:g})" if radii[0] * 1e3 >= MIN_RADIUS else ""
                raise _UserError(f"--radius {radius!r}: radii must be >= {MIN_RADIUS:g} m (got {radii[0]:g}){km}")
            if not (math.isfinite(cant) and 0 <= cant <= MAX_CANT):
                mm = f" (it looks like mm: the unit is m, e.g. {cant / 1e3:g})" if 0 <= cant / 1e3 <= MAX_CANT else ""
                raise _UserError(f"--cant {cant!r}: must be in [0, {MAX_CANT:g}] m{mm}")
            check_out(out)
            run_config = load_run_config(adapter, config, overrides, "curving")
            speed_given = speed is not None
            v = check_speed(run_config.simulation.speed if speed is None else speed, adapter.max_speed,
                            "--speed" if speed_given else "simulation.speed")
            from railwear.track.curves import curve_speed_problem

            problem = curve_speed_problem(v, float(radii[0]), cant, run_config.track.cant_base)
            if problem and adapter.curving_speed_bounded:
                raise _UserError(f"--radius {radii[0]:g} with {'--speed' if speed_given else 'simulation.speed'} "
                                 f"and --cant: {problem}")
            model = build_model(adapter, config, run_config, speed=v)
            hold_out(out, group, "curving")
        except _UserError as exc:
            _say(group, "curving", str(exc), 2)
            return
        from railwear.analysis.curving import CurvingError

        try:
            with _progress(len(radii), "curves", progress) as advance:
                result = adapter.curving(model, radii, cant=cant, speed=v, progress=advance)
        except (CurvingError, StabilityError) as exc:
            _say(group, "curving", str(exc), 2)
            return
        paths = write_curving(result, out, title=f"{config.stem}, V = {v:g} m/s, cant {1e3 * cant:g} mm",
                              record=adapter.record(config, run_config, list(overrides or [])))
        for path in paths:
            typer.echo(f"wrote {path}")
        invalid = result[4]
        if invalid:
            r, problem = invalid[0]
            _say(group, "curving", f"{len(invalid)} of {len(radii)} radii have no valid steady state (first "
                 f"R = {r:g} m: {problem}); results in {out}, not valid", RESULT_NOT_VALID)

    return curving


# ---------------------------------------------------------------------------------------


def _speeds_help(adapter: Analyses) -> str:
    return (f"speeds (m/s): START:STOP:STEP (inclusive) or comma-separated values, each at most "
            f"{adapter.max_speed:g}")


def _set_help(adapter: Analyses) -> str:
    return (f"override a config value: SECTION.KEY=VALUE (TOML value, SI units: m, s, kg, N), e.g. "
            f"{adapter.set_example}; repeatable")


COMMANDS = {"stability": _stability_command, "simulate": _simulate_command, "bifurcation": _bifurcation_command,
            "curving": _curving_command}


def add_analysis_commands(group: typer.Typer, adapter: Analyses) -> None:
    """Register stability, simulate, bifurcation and curving of ``adapter``'s model on ``group``
    (once: a group that has them already is left as it is)."""
    names = {command.name for command in group.registered_commands}
    for name, make in COMMANDS.items():
        if name not in names:
            group.command(name, help=adapter.help[name])(make(adapter))
