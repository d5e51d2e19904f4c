"""The ``tslp`` command line: the group, its built-in commands, then the plugins' commands."""

from __future__ import annotations

from tslp_core.cli import bandit, benchmark, explore, plugins, world  # noqa: F401  (each module adds its commands)
from tslp_core.cli.base import cli, registry

registry.hook.tslp_register_commands(cli=cli)


def main() -> None:
    """Console-script entry point."""
    cli.main(prog_name="tslp")


__all__ = ["cli", "main"]
