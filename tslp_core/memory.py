"""How much memory a run will need, checked before any work starts.

A run too large for the machine (K = 10^6 arms, 10^9 runs or steps) must fail at once with the
estimate and the limit, not be killed by the kernel minutes later. The estimates count the
arrays the engine holds, with a margin for numpy's temporaries; they are upper bounds, not
measurements.
"""

from __future__ import annotations

import os

from tslp_core.errors import InputError

USABLE_SHARE = 0.8
"""Share of the memory available now that a run may plan to use."""

FLOAT, INT = 8, 4
STATE_ARRAYS = 96
"""(R, K) float arrays alive at once while a policy learns: posterior parameters, Beta draws,
a block of scheduled steps, the tail envelopes and numpy's temporaries. Measured: K = 20,000,
R = 20, 100 steps peaked 290 MB above the interpreter's own; this count estimates 350 MB."""


def available_bytes() -> int:
    """Memory available to new work: MemAvailable from /proc/meminfo, else physical memory."""
    try:
        with open("/proc/meminfo") as handle:
            for line in handle:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")


def rollout_bytes(n_rows: int, n_arms: int, steps: int, n_evals: int, eval_samples: int, *, history: bool) -> int:
    """Working set of one unit of work (one policy on ``n_rows`` runs) while it runs."""
    learning = STATE_ARRAYS * n_rows * n_arms * FLOAT + n_rows * steps * (FLOAT + INT)
    evaluation = 4 * n_rows * eval_samples * FLOAT + n_rows * n_evals * FLOAT
    return learning + evaluation + result_bytes(n_rows, n_arms, steps, n_evals, history=history)


def result_bytes(n_rows: int, n_arms: int, steps: int, n_evals: int, *, history: bool) -> int:
    """What one unit's result keeps: curves, pulls, final estimates and, if asked, the history."""
    kept = n_rows * (n_evals * FLOAT + steps * INT + n_arms * FLOAT)
    return kept + (n_evals * n_rows * n_arms * INT if history else 0)


def check_memory(need: int, what: str, advice: str) -> None:
    """Refuse work that would not fit: a one-line error with the estimate and the limit."""
    limit = int(available_bytes() * USABLE_SHARE)
    if need > limit:
        raise InputError(
            f"{what} needs about {_size(need)} of memory, more than the {_size(limit)} this machine can give it now; "
            f"{advice}"
        )


def _size(n: int) -> str:
    for unit, scale in (("PB", 1e15), ("TB", 1e12), ("GB", 1e9), ("MB", 1e6)):
        if n >= scale:
            return f"{n / scale:.3g} {unit}"
    return f"{n / 1e3:.3g} kB"
