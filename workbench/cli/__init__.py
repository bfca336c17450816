"""Command-line interface: ``workbench COMMAND ...`` (also ``python -m workbench``).

The CLI is the only layer that touches argv, stdout and exit codes. Each command lives in a
small module of this package, parses its arguments, calls one library function and prints.
Heavy imports happen inside the commands so ``--help`` is instant. Every
:class:`~workbench.errors.InputError` becomes one line per problem on stderr and exit status 2,
with no traceback.
"""

from __future__ import annotations

import sys

from workbench.cli.group import cli

# Each command module registers its commands on ``cli`` when imported (click is all they import
# at module level, so ``--help`` stays fast).
from workbench.cli import animate, bench, fuzzy, grade, init, mpc, report, run, sweep, tune  # noqa: E402,F401

__all__ = ["cli", "main"]


def main(argv: list[str] | None = None) -> None:
    """Entry point of the ``workbench`` console script."""
    cli.main(args=argv, prog_name="workbench")


if __name__ == "__main__":
    main(sys.argv[1:])
