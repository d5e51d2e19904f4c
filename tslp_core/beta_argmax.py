"""Exact Thompson-sampling actions and learning steps without drawing every arm's Beta sample.

At an evaluation, Thompson sampling takes ``n`` actions from a posterior that does not change:
each action is ``argmax_k X_k`` with independent ``X_k ~ Beta(alpha_k, beta_k)``. Drawing all K
values per action costs K Beta draws, yet most arms seldom come near the top. Per run this
sampler sets a threshold ``t`` and splits the arms:

* **full arms**, likely to exceed ``t``, are drawn in every action as usual;
* **tail arms** are represented only by the event ``X_k > t``. Proposals from an envelope of the
  Beta density on ``[t, 1]`` arrive as a Bernoulli process over the ``n`` actions and are
  accepted with probability density / envelope. An accepted proposal is exactly a draw of
  ``X_k`` given ``X_k > t``, and it happens with probability exactly ``P(X_k > t)``;
* an action in which nothing reaches ``t`` (made rare by the choice of ``t``) draws its tail
  arms from the Beta restricted to ``[0, t)``, by rejection.

So every action is distributed exactly as the argmax of K full draws; only the number of random
numbers spent changes. :class:`StepSchedule` applies the same split to learning steps, whose
posterior changes in one arm per run per step, a block of steps at a time. One pose of the
paper's protocol (`benchmarks/pose_bandit.py`, 7 policies, demo arms) took 8.0 s where learning
steps drew every arm and evaluations set ``t`` at the best arm's mean, and takes 4.7 s (median of
5 on a shared 2-core machine; the Thompson-sampling work alone about 2.5 times less CPU time).
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
from scipy.special import gammaln, xlogy

from tslp_core.types import FloatArray, IntArray

ACTION_Z = 1.5
"""Evaluations: t = max over arms of (posterior mean - ACTION_Z x posterior sd), a value the best
arms usually exceed. Any t gives exact results; this one keeps the work small."""

STEP_Z = 1.0
"""Learning steps (StepSchedule): the same rule with this z."""

FULL_MASS = 0.35
"""An arm whose envelope mass above t reaches this is cheaper to draw in full."""

FLOOR_HAZARD = 1e-3
"""Tail arms whose proposal rate is below this share one thinned process (see _bernoulli_slots)."""

_DRAWS_PER_BLOCK = 1 << 20
"""Full arms are drawn for blocks of runs of about this many values, to bound memory."""


def sample_beta_argmax(alpha: FloatArray, beta: FloatArray, n: int, rng: np.random.Generator) -> IntArray:
    """``n`` independent draws per row of ``argmax_k X_k``, ``X_k ~ Beta(alpha[r, k], beta[r, k])``.

    ``alpha`` and ``beta`` have shape (R, K) with positive entries. Returns shape (R, n).
    """
    alpha = np.asarray(alpha, dtype=float)
    beta = np.asarray(beta, dtype=float)
    split = _ArmSplit.of(alpha, beta, ACTION_Z)
    best_value, best_arm = _full_argmax(alpha, beta, split.full, n, rng)
    pair, slot, value = _tail_events(split.tail, n, rng)
    _merge_tail_events(split.tail_rows[pair] * n + slot, value, split.tail_arms[pair], best_value, best_arm)
    _resolve_low_actions(alpha, beta, split, best_value, best_arm, rng)
    return best_arm


@dataclass(frozen=True)
class _ArmSplit:
    """Per run, the threshold t and which arms are drawn in full; the other (tail) arms as flat
    (run, arm) pairs with their envelopes above t."""

    threshold: FloatArray  # (R,)
    full: FloatArray  # (R, K) bool
    tail_rows: IntArray
    tail_arms: IntArray
    tail: _TailEnvelope

    @classmethod
    def of(cls, alpha: FloatArray, beta: FloatArray, z: float) -> _ArmSplit:
        threshold, anchor = _thresholds(alpha, beta, z)
        envelope = _TailEnvelope.build(alpha, beta, threshold[:, None])
        full = ~(envelope.log_mass < np.log(FULL_MASS))  # NaN counts as full
        full[np.arange(len(alpha)), anchor] = True  # every run keeps at least one full arm
        tail_rows, tail_arms = np.nonzero(~full)
        return cls(threshold, full, tail_rows, tail_arms, envelope.take((tail_rows, tail_arms)))


def _thresholds(alpha: FloatArray, beta: FloatArray, z: float) -> tuple[FloatArray, IntArray]:
    """Per run: the threshold t and the arm it comes from (which is always drawn in full)."""
    total = alpha + beta
    mean = alpha / total
    sd = np.sqrt(mean * (1.0 - mean) / (total + 1.0))
    score = mean - z * sd
    anchor = score.argmax(axis=1)
    threshold = np.clip(score[np.arange(len(score)), anchor], 1e-6, 1.0 - 1e-6)
    return threshold, anchor


@dataclass(frozen=True)
class _TailEnvelope:
    """An upper bound of the Beta density on [t, 1], per (run, arm), that can be sampled exactly.

    With A = alpha - 1 and B = beta - 1 the log density is A log x + B log(1 - x) - log B(a, b).
    The A term is bounded by ``a_const + a_slope (x - t)``: its tangent at t when A >= 0 (a
    concave function lies below its tangents), its value at t when A < 0 (it decreases). For
    B >= 0 the B term is bounded by its tangent too, so the envelope is ``exp(const + slope (x -
    t))``. For B < 0 the density is unbounded at 1, so the envelope keeps ``(1 - x)^B`` exactly (a
    power law that can be inverted) and bounds the A term by the constant ``a_const``.
    """

    t: FloatArray
    a: FloatArray
    b: FloatArray
    a_const: FloatArray
    const: FloatArray  # exponential envelopes: log envelope at t, plus log B(alpha, beta)
    slope: FloatArray  # exponential envelopes: slope of the log envelope
    power: FloatArray  # bool: beta < 1, power-law envelope
    log_mass: FloatArray  # log of the envelope's integral over [t, 1]

    @classmethod
    def build(cls, alpha: FloatArray, beta: FloatArray, t: FloatArray) -> _TailEnvelope:
        a, b = alpha - 1.0, beta - 1.0
        t = np.broadcast_to(t, alpha.shape)
        width = 1.0 - t
        log_t, log_width = np.log(t), np.log(width)
        log_beta_fn = gammaln(alpha) + gammaln(beta) - gammaln(alpha + beta)
        power = beta < 1.0
        a_positive = a > 0
        a_const = np.where(power & a_positive, 0.0, a * log_t)
        slope = np.where(a_positive, a / t, 0.0) - b / width
        const = a_const + b * log_width
        with np.errstate(divide="ignore", invalid="ignore"):
            log_mass = np.where(
                power,
                a_const + beta * log_width - np.log(beta),
                const + _log_exp_integral(slope, width),
            ) - log_beta_fn
        return cls(t, a, b, a_const, const, slope, power, log_mass)

    def take(self, index: tuple[IntArray, IntArray]) -> _TailEnvelope:
        """The envelopes of the (run, arm) pairs in ``index``, as flat arrays."""
        return _TailEnvelope(*(np.asarray(getattr(self, f.name))[index] for f in fields(self)))

    def propose(self, pairs: IntArray, rng: np.random.Generator) -> tuple[FloatArray, FloatArray]:
        """One proposal for each of ``pairs`` (flat indices): values on [t, 1], and acceptance."""
        v = 1.0 - rng.random(len(pairs))  # in (0, 1]
        x = np.empty(len(pairs))
        log_ratio = np.empty(len(pairs))
        power = self.power[pairs]
        for subset, propose in ((np.flatnonzero(power), self._power), (np.flatnonzero(~power), self._exponential)):
            x[subset], log_ratio[subset] = propose(pairs[subset], v[subset])
        accepted = np.log(1.0 - rng.random(len(pairs))) <= log_ratio
        return x, accepted

    def _exponential(self, pairs: IntArray, v: FloatArray) -> tuple[FloatArray, FloatArray]:
        t, slope = self.t[pairs], self.slope[pairs]
        x = np.minimum(t + _exp_offset(slope, 1.0 - t, v), 1.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            log_density = xlogy(self.a[pairs], x) + xlogy(self.b[pairs], 1.0 - x)
        return x, log_density - self.const[pairs] - slope * (x - t)

    def _power(self, pairs: IntArray, v: FloatArray) -> tuple[FloatArray, FloatArray]:
        t, b = self.t[pairs], self.b[pairs]
        x = 1.0 - (1.0 - t) * v ** (1.0 / (b + 1.0))
        return x, xlogy(self.a[pairs], x) - self.a_const[pairs]


def _log_exp_integral(slope: FloatArray, width: FloatArray) -> FloatArray:
    """log of the integral of exp(slope u) for u in [0, width], stable for any sign of slope."""
    y = slope * width
    flat = y == 0
    # (e^y - 1)/s for y > 0 and (1 - e^y)/(-s) for y < 0, written without overflow
    general = np.maximum(y, 0.0) + np.log(-np.expm1(-np.abs(y))) - np.log(np.abs(np.where(flat, 1.0, slope)))
    return np.where(flat, np.log(width), general)


def _exp_offset(slope: FloatArray, width: FloatArray, v: FloatArray) -> FloatArray:
    """Inverse CDF of the density proportional to exp(slope u) on [0, width], at v in (0, 1]."""
    y = slope * width
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        offset = np.log1p(v * np.expm1(y)) / slope  # exact for any sign, until e^y overflows
    steep = np.flatnonzero(y > 700.0)
    offset[steep] = width[steep] + np.log(v[steep] + (1.0 - v[steep]) * np.exp(-y[steep])) / slope[steep]
    flat = np.flatnonzero(y == 0)
    offset[flat] = v[flat] * width[flat]
    return offset


def _full_argmax(
    alpha: FloatArray, beta: FloatArray, full: FloatArray, n: int, rng: np.random.Generator
) -> tuple[FloatArray, IntArray]:
    """The best value and arm among the full arms, for every (run, action)."""
    runs = len(alpha)
    rows, arms = np.nonzero(full)  # row-major: each run's arms are contiguous
    counts = np.bincount(rows, minlength=runs)
    ends = np.cumsum(counts)
    best_value = np.empty((runs, n))
    best_arm = np.empty((runs, n), dtype=np.intp)
    per_block = max(1, _DRAWS_PER_BLOCK // n)
    first = 0
    while first < runs:
        last = max(first + 1, int(np.searchsorted(ends, ends[first] - counts[first] + per_block, side="right")))
        last = min(last, runs)
        lo, hi = ends[first] - counts[first], ends[last - 1]
        values = rng.beta(alpha[rows[lo:hi], arms[lo:hi]], beta[rows[lo:hi], arms[lo:hi]], size=(n, hi - lo))
        top, winner = _segment_argmax(values, (ends[first:last] - counts[first:last]) - lo, counts[first:last])
        best_value[first:last] = top.T
        best_arm[first:last] = arms[lo:hi][winner].T
        first = last
    return best_value, best_arm


def _segment_argmax(values: FloatArray, starts: IntArray, sizes: IntArray) -> tuple[FloatArray, IntArray]:
    """Max over each segment of the last axis (segments begin at ``starts``, ``sizes`` long, none
    empty) and the position along that axis of its first occurrence."""
    top = np.maximum.reduceat(values, starts, axis=-1)
    width = values.shape[-1]
    segment = np.repeat(np.arange(len(starts)), sizes)
    position = np.where(values == top[..., segment], np.arange(width), width)
    return top, np.minimum.reduceat(position, starts, axis=-1)


def _tail_events(tail: _TailEnvelope, n: int, rng: np.random.Generator) -> tuple[IntArray, IntArray, FloatArray]:
    """The accepted proposals of the tail pairs over ``n`` slots (actions or steps): for each, the
    pair, the slot and the value, a draw of X given X > t."""
    pair, slot = _bernoulli_slots(np.exp(tail.log_mass), n, rng)
    value, accepted = tail.propose(pair, rng)
    return pair[accepted], slot[accepted], value[accepted]


def _bernoulli_slots(mass: FloatArray, n: int, rng: np.random.Generator) -> tuple[IntArray, IntArray]:
    """The (pair, slot) cells where independent Bernoulli(mass[pair]) trials succeed, sorted.

    A cell succeeds when a Poisson process of rate h = -log(1 - mass) hits it at least once
    (probability exactly 1 - e^-h = mass), which can be drawn without a loop: per pair a Poisson
    count and uniform slots. Pairs below :data:`FLOOR_HAZARD` share one process of that rate,
    thinned to each pair's own rate, so that the many negligible pairs cost one draw each hit.
    """
    hazard = -np.log1p(-mass)
    strong = np.flatnonzero(hazard >= FLOOR_HAZARD)
    strong_pair = np.repeat(strong, rng.poisson(hazard[strong] * n))
    key = np.sort(np.concatenate([strong_pair * n + rng.integers(0, n, len(strong_pair)), _weak_cells(hazard, n, rng)]))
    key = key[np.flatnonzero(np.diff(key, prepend=-1))]  # a cell hit twice is one success
    return key // n, key % n


def _weak_cells(hazard: FloatArray, n: int, rng: np.random.Generator) -> IntArray:
    """Cells (pair x n + slot) hit by the pairs below FLOOR_HAZARD: one process at that rate over
    all their cells, each hit kept with probability hazard / FLOOR_HAZARD."""
    weak = np.flatnonzero(hazard < FLOOR_HAZARD)
    if weak.size == 0:
        return np.empty(0, dtype=np.intp)
    cell = rng.integers(0, n * len(weak), rng.poisson(FLOOR_HAZARD * n * len(weak)))
    pair = weak[cell // n]
    kept = rng.random(len(cell)) * FLOOR_HAZARD < hazard[pair]
    return pair[kept] * n + cell[kept] % n


def _merge_tail_events(
    cell: IntArray, value: FloatArray, arm: IntArray, best_value: FloatArray, best_arm: IntArray
) -> None:
    """Accepted tail proposals (flat ``cell`` of (run, action)) replace the best where they beat it."""
    flat_value = best_value.reshape(-1)
    np.maximum.at(flat_value, cell, value)
    wins = flat_value[cell] == value  # the highest accepted proposal of its action, if above the full arms
    np.put(best_arm, cell[wins], arm[wins])


def _draw_below(
    alpha: FloatArray, beta: FloatArray, rows: IntArray, arms: IntArray, limit: FloatArray, rng: np.random.Generator
) -> FloatArray:
    """Draws of Beta(alpha[rows, arms], beta[rows, arms]) restricted to [0, limit), by rejection."""
    a, b = alpha[rows, arms], beta[rows, arms]
    value = rng.beta(a, b)
    redo = np.flatnonzero(value >= limit)
    while redo.size:
        value[redo] = rng.beta(a[redo], b[redo])
        redo = redo[value[redo] >= limit[redo]]
    return value


def _resolve_low_actions(
    alpha: FloatArray,
    beta: FloatArray,
    split: _ArmSplit,
    best_value: FloatArray,
    best_arm: IntArray,
    rng: np.random.Generator,
) -> None:
    """Actions where nothing reached t: draw the run's tail arms from Beta restricted to [0, t)."""
    n = best_value.shape[1]
    low_rows, low_actions = np.nonzero(best_value < split.threshold[:, None])
    counts = np.bincount(split.tail_rows, minlength=len(alpha))
    starts = np.cumsum(counts) - counts
    has_tail = counts[low_rows] > 0
    low_rows, low_actions = low_rows[has_tail], low_actions[has_tail]
    if low_rows.size == 0:
        return
    sizes = counts[low_rows]
    offsets = np.cumsum(sizes) - sizes
    pair = np.repeat(starts[low_rows], sizes) + np.arange(sizes.sum()) - np.repeat(offsets, sizes)
    rows, arms = split.tail_rows[pair], split.tail_arms[pair]
    value = _draw_below(alpha, beta, rows, arms, split.threshold[rows], rng)
    top, winner = _segment_argmax(value, offsets, sizes)
    better = top > best_value[low_rows, low_actions]
    cells = low_rows[better] * n + low_actions[better]
    np.put(best_value, cells, top[better])
    np.put(best_arm, cells, arms[winner[better]])


class StepSchedule:
    """Thompson sampling's learning steps, a block at a time, exactly and without drawing every arm.

    Between two steps the posterior changes in one arm per run. At the start of a block of
    ``steps`` steps the arms are split as for evaluations, with each step as one slot: full arms
    are drawn for every step, tail arms are represented by their accepted proposals above t, all
    at once. An arm pulled during the block is *dirty*: from the next step on it is drawn afresh
    from its current posterior and its scheduled values are ignored (they are independent of
    everything else, so dropping them biases nothing). A step in which nothing reaches t draws
    the clean tail arms below t. So each step is distributed exactly as the argmax of one fresh
    draw per arm from the current posterior.
    """

    def __init__(self, alpha: FloatArray, beta: FloatArray, steps: int, rng: np.random.Generator) -> None:
        self._split = _ArmSplit.of(alpha, beta, ACTION_Z)
        self._values = self._scheduled_values(alpha, beta, steps, rng)
        self._dirty = np.zeros(alpha.shape, dtype=bool)
        self._runs = np.arange(len(alpha))
        self._step = 0

    def _scheduled_values(self, alpha: FloatArray, beta: FloatArray, steps: int, rng: np.random.Generator) -> FloatArray:
        """(steps, R, K): full arms' draws, tail arms' accepted proposals, -1 where a tail arm is below t."""
        values = np.full((steps, *alpha.shape), -1.0)
        rows, arms = np.nonzero(self._split.full)
        values[:, rows, arms] = rng.beta(alpha[rows, arms], beta[rows, arms], size=(steps, len(rows)))
        pair, slot, value = _tail_events(self._split.tail, steps, rng)
        values[slot, self._split.tail_rows[pair], self._split.tail_arms[pair]] = value
        return values

    @property
    def done(self) -> bool:
        return self._step == len(self._values)

    def select(self, alpha: FloatArray, beta: FloatArray, rng: np.random.Generator) -> IntArray:
        """The arm of every run for the next step, from the current posterior ``alpha``, ``beta``."""
        values = self._values[self._step]
        self._step += 1
        rows, arms = np.nonzero(self._dirty)
        values[rows, arms] = rng.beta(alpha[rows, arms], beta[rows, arms])
        choice = values.argmax(axis=1)
        low = np.flatnonzero(values[self._runs, choice] < self._split.threshold)
        if low.size:
            rows, arms = np.nonzero(~(self._split.full[low] | self._dirty[low]))
            rows = low[rows]
            values[rows, arms] = _draw_below(alpha, beta, rows, arms, self._split.threshold[rows], rng)
            choice[low] = values[low].argmax(axis=1)
        return choice

    def mark_pulled(self, arms: IntArray) -> None:
        """The posterior of ``arms`` (one per run) has changed: draw them afresh from now on."""
        self._dirty[self._runs, arms] = True

    def mark_changed(self, changed: np.ndarray) -> None:
        """The posteriors where ``changed`` (R, K) is True have moved (a policy that shares a
        reward between arms): draw those afresh from now on."""
        self._dirty |= changed
