"""Command-line interface: ``railwear COMMAND ...``.

Each stage package that offers commands has a ``commands.py`` with ``register(app)``;
they are listed in ``_COMMAND_MODULES`` so that one ``railwear`` entry point serves all.
"""

from __future__ import annotations

import importlib

import typer

app = typer.Typer(
    name="railwear",
    help="Two-scale wear simulation of railway wheels and rails.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_show_locals=False,
)

# One line per stage package with commands; each module defines register(app: typer.Typer).
_COMMAND_MODULES = [
    "railwear.evolution.commands",  # run, plot
    "railwear.contact.commands",  # creep, creep-figures
    "railwear.distributed.commands",  # sweep, cosim vehicle/driver
    "railwear.geometry.commands",  # geometry, conicity, geometry-figures
    "railwear.studies.commands",  # study fourier, growth-spectrum, polygonisation-map, ...
]


def _register_all() -> None:
    for name in _COMMAND_MODULES:
        importlib.import_module(name).register(app)


_register_all()


def main() -> None:
    app()


if __name__ == "__main__":
    main()
