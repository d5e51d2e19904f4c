"""Seeds and child random streams.

Every random number in tslp comes from a :class:`numpy.random.Generator` built here from a
user's integer seed and a *key* naming the unit of work (for example: arm set 3, policy
"tslp-5"). The stream depends only on (seed, key), never on how many processes ran, nor on
which other units ran before, which is what makes results bit-identical across backends.
"""

from __future__ import annotations

import zlib

import numpy as np

from tslp_core.errors import InputError

Seed = int | np.random.SeedSequence


class Stream:
    """The second element of every stream key: what the stream is for (the first is the arm set)."""

    REWARDS = 0  # learning rewards, shared by every policy on an arm set (common random numbers)
    POLICY = 1  # a policy's own draws; followed by the policy name's key
    SAMPLER = 2  # the grasps of an arm set
    ORACLE = 3  # the perturbations of the quality oracle
    RENDER = 4  # depth-image noise
    SELECTION = 5  # which poses a benchmark draws from its selection (no arm set: key (SELECTION,))


def check_seed(seed: object) -> int:
    """A validated non-negative integer seed; anything else is an :class:`InputError`."""
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)):
        raise InputError(f"seed must be a non-negative integer, got {seed!r}")
    if seed < 0:
        raise InputError(f"seed must be a non-negative integer, got {seed}")
    return int(seed)


def name_key(name: str) -> int:
    """A stable 32-bit key for a name, so a policy's stream does not depend on list order."""
    return zlib.crc32(name.encode("utf-8"))


def seed_sequence(seed: Seed, *key: int) -> np.random.SeedSequence:
    """The seed sequence for the unit of work ``key`` under ``seed``."""
    if isinstance(seed, np.random.SeedSequence):
        return np.random.SeedSequence(seed.entropy, spawn_key=tuple(seed.spawn_key) + tuple(key))
    return np.random.SeedSequence(check_seed(seed), spawn_key=tuple(int(k) for k in key))


def generator(seed: Seed, *key: int) -> np.random.Generator:
    """A fresh generator for the unit of work ``key`` under ``seed``."""
    return np.random.Generator(np.random.PCG64(seed_sequence(seed, *key)))
