"""Progress bars on long work: shown on an interactive terminal, silent otherwise."""

from __future__ import annotations

import sys

from tqdm import tqdm


def progress_bar(total: int, unit: str, *, enabled: bool = True) -> tqdm:
    """A tqdm bar on stderr, only when ``enabled`` and stderr is a terminal (never in CI logs)."""
    return tqdm(total=total, unit=unit, leave=False, file=sys.stderr, disable=not (enabled and sys.stderr.isatty()))
