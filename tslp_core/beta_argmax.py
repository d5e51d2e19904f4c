"""Exact Thompson-sampling actions without drawing every arm's Beta sample.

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
numbers spent changes: in `benchmarks/bandit_engine.py` (K = 100, S = 5) an evaluation takes about a
fifth of the time of drawing every arm.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
from scipy.special import gammaln, xlogy

from tslp_core.types import FloatArray, IntArray

THRESHOLD_Z = 0.0
"""t = max over arms of (posterior mean - THRESHOLD_Z x posterior sd): a value the best arms
usually exceed. Any t gives exact results; this one keeps the work small."""

FULL_MASS = 0.35
"""An arm whose envelope mass above t reaches this is cheaper to draw in full."""

NEGLIGIBLE_MASS = 1e-300
"""Tail arms with less envelope mass than this never propose (below float resolution)."""

_DRAWS_PER_BLOCK = 1 << 20
"""Full arms are drawn for blocks of runs of about this many values, to bound memory."""


def sample_beta_argmax(alpha: FloatArray, beta: FloatArray, n: int, rng: np.random.Generator) -> IntArray:
    """``n`` independent draws per row of ``argmax_k X_k``, ``X_k ~ Beta(alpha[r, k], beta[r, k])``.

    ``alpha`` and ``beta`` have shape (R, K) with positive entries. Returns shape (R, n).
    """
    alpha = np.asarray(alpha, dtype=float)
    beta = np.asarray(beta, dtype=float)
    runs = len(alpha)
    threshold, anchor = _thresholds(alpha, beta)
    envelope = _TailEnvelope.build(alpha, beta, threshold[:, None])
    full = ~(envelope.log_mass < np.log(FULL_MASS))  # NaN counts as full
    full[np.arange(runs), anchor] = True  # every run keeps at least one full arm

    best_value, best_arm = _full_argmax(alpha, beta, full, n, rng)
    tail_rows, tail_arms = np.nonzero(~full)
    _merge_tail_events(envelope, tail_rows, tail_arms, best_value, best_arm, rng)
    _resolve_low_actions(alpha, beta, tail_rows, tail_arms, threshold, best_value, best_arm, rng)
    return best_arm


def _thresholds(alpha: FloatArray, beta: FloatArray) -> tuple[FloatArray, IntArray]:
    """Per run: the threshold t and the arm it comes from (which is always drawn in full)."""
    total = alpha + beta
    mean = alpha / total
    sd = np.sqrt(mean * (1.0 - mean) / (total + 1.0))
    score = mean - THRESHOLD_Z * sd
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


def _merge_tail_events(
    envelope: _TailEnvelope,
    tail_rows: IntArray,
    tail_arms: IntArray,
    best_value: FloatArray,
    best_arm: IntArray,
    rng: np.random.Generator,
) -> None:
    """Tail arms' accepted proposals above t replace the full arms' best where they beat it."""
    n = best_value.shape[1]
    tail = envelope.take((tail_rows, tail_arms))
    mass = np.exp(tail.log_mass)
    live = np.flatnonzero(mass >= NEGLIGIBLE_MASS)
    # each action proposes with probability `mass`: gaps between proposals are geometric
    position = np.minimum(rng.geometric(mass[live]), n + 1) - 1
    pairs, positions = [], []
    while live.size:
        inside = position < n
        live, position = live[inside], position[inside]
        pairs.append(live)
        positions.append(position)
        position = position + np.minimum(rng.geometric(mass[live]), n)
    pair = np.concatenate(pairs) if pairs else np.empty(0, dtype=np.intp)
    action = np.concatenate(positions) if positions else np.empty(0, dtype=np.intp)
    rows, arms = tail_rows[pair], tail_arms[pair]
    value, accepted = tail.propose(pair, rng)
    cell = rows * n + action
    cell, value, arms = cell[accepted], value[accepted], arms[accepted]
    flat_value = best_value.reshape(-1)
    np.maximum.at(flat_value, cell, value)
    wins = flat_value[cell] == value  # the highest accepted proposal of its action, if above the full arms
    np.put(best_arm, cell[wins], arms[wins])


def _resolve_low_actions(
    alpha: FloatArray,
    beta: FloatArray,
    tail_rows: IntArray,
    tail_arms: IntArray,
    threshold: FloatArray,
    best_value: FloatArray,
    best_arm: IntArray,
    rng: np.random.Generator,
) -> None:
    """Actions where nothing reached t: draw the run's tail arms from Beta restricted to [0, t)."""
    n = best_value.shape[1]
    low_rows, low_actions = np.nonzero(best_value < threshold[:, None])
    counts = np.bincount(tail_rows, minlength=len(alpha))
    starts = np.cumsum(counts) - counts
    has_tail = counts[low_rows] > 0
    low_rows, low_actions = low_rows[has_tail], low_actions[has_tail]
    if low_rows.size == 0:
        return
    sizes = counts[low_rows]
    offsets = np.cumsum(sizes) - sizes
    pair = np.repeat(starts[low_rows], sizes) + np.arange(sizes.sum()) - np.repeat(offsets, sizes)
    rows, arms = tail_rows[pair], tail_arms[pair]
    limit = threshold[rows]
    value = rng.beta(alpha[rows, arms], beta[rows, arms])
    redo = np.flatnonzero(value >= limit)
    while redo.size:
        value[redo] = rng.beta(alpha[rows[redo], arms[redo]], beta[rows[redo], arms[redo]])
        redo = redo[value[redo] >= limit[redo]]
    top, winner = _segment_argmax(value, offsets, sizes)
    better = top > best_value[low_rows, low_actions]
    cells = low_rows[better] * n + low_actions[better]
    np.put(best_value, cells, top[better])
    np.put(best_arm, cells, arms[winner[better]])
