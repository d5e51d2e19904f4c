"""Entity paths of a tslp recording, in one place for the writer, the blueprint and the reader.

Everything that belongs to one arm set lives under ``arm_sets/<i>/``: each set has its own
observation and arms, and a subtree per set keeps the ``step`` timeline free for learning (one
curve per policy and set, never several sets interleaved on one entity).
"""

from __future__ import annotations

import rerun as rr

SUMMARY = "summary"
LOG = "log"
POLICIES = "policies"
PROPERTY_EXPERIMENT = "experiment"
PROPERTY_PLUGINS = "plugins"
PROPERTY_SUMMARY = "summary"
STEP_TIMELINE = "step"


def mean_curve(policy: str) -> str:
    """The learning curve of a policy averaged over every arm set and run (the paper's Fig. 4)."""
    return f"{POLICIES}/{_safe(policy)}/curve"


def arm_set(index: int) -> str:
    return f"arm_sets/{index}"


def prior_bars(index: int) -> str:
    return f"{arm_set(index)}/prior"


def truth_bars(index: int) -> str:
    return f"{arm_set(index)}/truth"


def world(index: int) -> str:
    return f"{arm_set(index)}/world"


def object_mesh(index: int) -> str:
    return f"{world(index)}/object"


def table(index: int) -> str:
    return f"{world(index)}/table"


def camera(index: int) -> str:
    return f"{world(index)}/camera"


def depth(index: int) -> str:
    return f"{camera(index)}/depth"


def arms_3d(index: int, coloured_by: str) -> str:
    """World whiskers coloured by ``"prior"`` or ``"truth"``."""
    return f"{world(index)}/arms/{coloured_by}"


def arms_2d(index: int, coloured_by: str) -> str:
    """Whiskers over the depth image coloured by ``"prior"`` or ``"truth"``."""
    return f"{depth(index)}/arms_{coloured_by}"


def best_arms_2d(index: int) -> str:
    """Marks over the depth image on the best arm by p and the one of highest q."""
    return f"{depth(index)}/best"


def posterior_best_2d(index: int, policy: str) -> str:
    """A mark over the depth image on the arm a policy finally believes best."""
    return f"{depth(index)}/posterior_best/{_safe(policy)}"


def legend(index: int) -> str:
    """What the whiskers' colours and marks mean, as text beside the image."""
    return f"{arm_set(index)}/legend"


def posterior_arms_3d(index: int, policy: str) -> str:
    return f"{world(index)}/arms/posterior/{_safe(policy)}"


def posterior_arms_2d(index: int, policy: str) -> str:
    return f"{depth(index)}/posterior/{_safe(policy)}"


def policy(index: int, name: str) -> str:
    return f"{arm_set(index)}/{POLICIES}/{_safe(name)}"


def policy_curve(index: int, name: str) -> str:
    return f"{policy(index, name)}/curve"


def policy_posterior(index: int, name: str) -> str:
    return f"{policy(index, name)}/posterior"


# A benchmark's recording (tslp_rerun.benchmark)
MISMATCH_HISTOGRAM = "mismatch/histogram"
POSE_MISMATCH = "poses/mismatch"
POSE_TABLE = "poses/table"


def pose_score(policy: str) -> str:
    """A policy's mean score on every pose of a benchmark, poses ordered by M."""
    return f"poses/score/{_safe(policy)}"


def bin_score(policy: str) -> str:
    """A policy's mean score per prior-mismatch bin of a benchmark (Fig. 3b)."""
    return f"by_mismatch/{_safe(policy)}"


def _safe(name: str) -> str:
    """A policy reference as one path part, escaped the way rerun stores it (``ts\\:S\\=20``), so
    that the reader finds the entity again from the policy name."""
    return rr.escape_entity_path_part(name)
