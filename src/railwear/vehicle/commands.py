"""CLI: the ``railwear vehicle`` group.

``vehicle_app`` is the Typer group; its commands (stability, simulate, bifurcation, curving)
are the shared analysis commands of :mod:`railwear.analysis.commands` with the vehicle's
adapter :data:`railwear.vehicle.analysis_adapter.VEHICLE`, so they take the options of the
``railwear wheelset`` commands.
"""

from __future__ import annotations

import typer

vehicle_app = typer.Typer(
    name="vehicle",
    help="The rail vehicle model (bogies and a car body): stability, time simulation, hunting, curving.",
    no_args_is_help=True,
    add_completion=False,
)


def register(app: typer.Typer) -> None:
    """Register the ``vehicle`` group with its analysis commands on ``app``."""
    from railwear.analysis.commands import add_analysis_commands
    from railwear.vehicle.analysis_adapter import VEHICLE

    add_analysis_commands(vehicle_app, VEHICLE)
    if not any(info.typer_instance is vehicle_app for info in app.registered_groups):
        app.add_typer(vehicle_app, name="vehicle")
