"""The ``tslp`` command line: the group, its built-in commands, then the plugins' commands."""

from __future__ import annotations

import signal
import sys
from types import FrameType

from tslp_core.cli import bandit, benchmark, explore, plugins, world  # noqa: F401  (each module adds its commands)
from tslp_core.cli.base import cli, registry

registry.hook.tslp_register_commands(cli=cli)


TERMINATED = 128 + signal.SIGTERM
"""Exit status after SIGTERM, as a shell reports a process that SIGTERM ended."""


def _exit_on_sigterm(signum: int, frame: FrameType | None) -> None:
    """SIGTERM (what ``timeout`` and schedulers send) unwinds like Ctrl-C, so that recordings are
    closed with their footer and results written so far stay readable."""
    sys.exit(TERMINATED)


def main() -> None:
    """Console-script entry point."""
    signal.signal(signal.SIGTERM, _exit_on_sigterm)
    cli.main(prog_name="tslp")


__all__ = ["cli", "main"]
