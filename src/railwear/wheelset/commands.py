"""CLI: the ``railwear wheelset`` group.

``wheelset_app`` is the Typer group; its commands (stability, simulate, bifurcation, curving)
are the shared analysis commands of :mod:`railwear.analysis.commands` with the wheelset's
adapter :data:`railwear.wheelset.analysis_adapter.WHEELSET`.
"""

from __future__ import annotations

import typer

wheelset_app = typer.Typer(
    name="wheelset",
    help="The wheelset model on real or conical profiles: time simulation, stability, hunting, curving.",
    no_args_is_help=True,
    add_completion=False,
)


def register(app: typer.Typer) -> None:
    """Register the ``wheelset`` group with its analysis commands on ``app``."""
    from railwear.analysis.commands import add_analysis_commands
    from railwear.wheelset.analysis_adapter import WHEELSET

    add_analysis_commands(wheelset_app, WHEELSET)
    if not any(info.typer_instance is wheelset_app for info in app.registered_groups):
        app.add_typer(wheelset_app, name="wheelset")
