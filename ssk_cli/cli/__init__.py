"""The ``ssk`` command line: a thin typer layer over the core (one module per stage group)."""

from .common import app

# Each module registers its commands on ``app`` when imported. They import the core lazily,
# inside the command functions, so ``ssk --help`` stays instant.
from . import drawing, surface, mapping, robot, plan, sim, localize, tools, view  # noqa: E402,F401


def main() -> None:
    app()


__all__ = ["app", "main"]
