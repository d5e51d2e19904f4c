"""A conformance kit for plugin authors: one list of checks per protocol.

Each ``*_checks`` function takes a component (a registered reference such as ``"tslp-5"``, or a
factory building one) and returns :class:`Check` objects; calling one raises
:class:`ConformanceError` saying what is wrong. Run them in a test suite with
:func:`parametrize_with_checks`, one test per check::

    from tslp_core.testing import parametrize_with_checks, policy_checks, prior_checks

    @parametrize_with_checks(policy_checks(lambda: MyPolicy(noise=0.2)) + prior_checks("my-prior"))
    def test_conformance(check):
        check()

or all at once with ``check_policy(...)`` and its siblings. The checks cover what the engine and
the other components rely on: shapes and dtypes, value ranges, determinism under a seed, that
``sample_actions`` leaves a policy's state alone, independence of the runs a policy holds, and
errors of the right type on input a component cannot use. Scenes are built here from a box on
the table (:func:`conformance_scene`), so no plugin but the one checked is needed beyond the
gripper its sampler or oracle takes (``gripper="yumi"`` by default, any reference or object).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np
import trimesh

from tslp_core.errors import InputError
from tslp_core.objects import ObjectModel
from tslp_core.plugins import Registry, get_registry
from tslp_core.protocols import (
    Gripper,
    ParallelJawGripper,
    Policy,
    PriorModel,
    QualityOracle,
    Sampler,
    missing_members,
)
from tslp_core.specs import parse_reference
from tslp_core.types import BanditProblem, Grasps, Observation, ParallelJawGrasps, PlacedObject, SuctionGrasps

N_RUNS, N_ARMS, STEPS = 4, 7, 40
BOX = (0.03, 0.06, 0.04)
"""The conformance scene's box (m): narrower than every built-in hand's opening along x."""


class ConformanceError(AssertionError):
    """A component breaks a rule of its protocol; the message names the component, the check and
    what was wrong."""


@dataclass(frozen=True)
class Check:
    """One check of one component; call it to run it."""

    kind: str
    component: str
    name: str
    run: Callable[[], None]

    def __call__(self) -> None:
        try:
            self.run()
        except ConformanceError as exc:
            raise ConformanceError(f"{self.kind} {self.component!r} fails {self.name}: {exc}") from None

    @property
    def id(self) -> str:
        """``"tslp-5-sample_actions_leaves_state_alone"``: a readable pytest id."""
        return f"{self.component}-{self.name}"


def parametrize_with_checks(checks: Iterable[Check]) -> Any:
    """A ``pytest.mark.parametrize("check", ...)`` over ``checks``, with readable ids."""
    import pytest  # noqa: PLC0415 - only test suites call this

    checks = list(checks)
    return pytest.mark.parametrize("check", checks, ids=[c.id for c in checks])


def _fail(message: str) -> None:
    raise ConformanceError(message)


def _label(component: Any) -> str:
    """How a check names the component: its reference, or its factory's name."""
    if isinstance(component, str):
        return component
    factory = getattr(component, "func", component)  # a functools.partial names its function
    return getattr(factory, "__name__", type(factory).__name__)


def _factory(kind: str, component: str | Callable[..., Any], registry: Registry | None) -> Callable[..., Any]:
    """A callable building a fresh component: the registered reference's spec, or ``component``."""
    if not isinstance(component, str):
        return component
    name, params = parse_reference(component)
    spec = (registry or get_registry()).get(kind, name)
    return lambda *args: spec.build(*args, **params)


def _has_members(make: Callable[[], Any], protocol: type) -> Callable[[], None]:
    """The check named ``protocol``: the built component has every member of ``protocol``."""

    def protocol_check() -> None:
        missing = missing_members(make(), protocol)
        if missing:
            _fail(f"it has no {', '.join(missing)} (tslp_core.protocols.{protocol.__name__})")

    protocol_check.__name__ = "protocol"
    return protocol_check


def _gripper(gripper: str | Gripper, registry: Registry | None) -> Gripper:
    return _factory("gripper", gripper, registry)() if isinstance(gripper, str) else gripper


# ---------------------------------------------------------------------------------------------
# Policies
# ---------------------------------------------------------------------------------------------


def _problem(uses_truth: bool, seed: int = 0) -> tuple[BanditProblem, np.ndarray]:
    """R runs on K arms, every run with its own prior row (as when the engine batches arm sets),
    with parallel-jaw grasp features (centres a few millimetres apart, axes in the table plane),
    and the truth p that rewards are drawn from (in the problem only for ``uses_truth``)."""
    rng = np.random.default_rng(seed)
    prior = rng.uniform(0.05, 0.95, (N_RUNS, N_ARMS))
    truth = rng.uniform(0.0, 1.0, (N_RUNS, N_ARMS))
    angle = rng.uniform(0.0, np.pi, (N_RUNS, N_ARMS))
    features = np.concatenate([
        rng.normal(0.0, 0.005, (N_RUNS, N_ARMS, 3)),
        np.stack([np.cos(angle), np.sin(angle), np.zeros_like(angle)], axis=2),
        np.full((N_RUNS, N_ARMS, 1), 0.05),
    ], axis=2)
    return BanditProblem(prior=prior, truth=truth if uses_truth else None, features=features), truth


def _arms(values: Any, shape: tuple[int, ...], method: str) -> np.ndarray:
    array = np.asarray(values)
    if array.shape != shape or not np.issubdtype(array.dtype, np.integer):
        _fail(f"{method} returned {array.dtype} of shape {array.shape}; expected integers of shape {shape}")
    if array.size and (array.min() < 0 or array.max() >= N_ARMS):
        _fail(f"{method} returned arm {int(array.min() if array.min() < 0 else array.max())} of arms 0 to {N_ARMS - 1}")
    return array


def _posterior(policy: Policy) -> np.ndarray:
    array = np.asarray(policy.posterior_mean())
    if array.shape != (N_RUNS, N_ARMS) or not np.issubdtype(array.dtype, np.floating):
        _fail(f"posterior_mean returned {array.dtype} of shape {array.shape}; expected floats of shape {(N_RUNS, N_ARMS)}")
    if not np.isfinite(array).all() or array.min() < 0 or array.max() > 1:
        _fail(f"posterior_mean holds values outside [0, 1] (min {array.min()}, max {array.max()}): it estimates p")
    return array.astype(float)


def _play(policy: Policy, problem: BanditProblem, truth: np.ndarray, seed: int, *,
          evaluate_with: int | None = None) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
    """STEPS learning steps with seeded rewards: (pulls, final posterior means, evaluations)."""
    policy.reset(problem, N_RUNS)
    learn = np.random.default_rng(seed)
    uniforms = np.random.default_rng([seed, 1]).random((STEPS, N_RUNS))
    evaluation = None if evaluate_with is None else np.random.default_rng(evaluate_with)
    pulls, evaluations = [], []
    for t in range(STEPS):
        if evaluation is not None:
            evaluations.append(_arms(policy.sample_actions(5, evaluation), (N_RUNS, 5), "sample_actions"))
        arms = _arms(policy.select(learn), (N_RUNS,), "select")
        rewards = (uniforms[t] < truth[np.arange(N_RUNS), arms]).astype(float)
        policy.update(arms, rewards)
        pulls.append(arms)
    return np.stack(pulls), _posterior(policy), evaluations


def policy_checks(
    policy: str | Callable[[], Policy], *, uses_truth: bool | None = None, registry: Registry | None = None
) -> list[Check]:
    """The checks of a bandit policy: a reference (``"ts:S=5"``) or a factory of fresh policies.

    ``uses_truth`` gives the policy the hidden p (a registered policy's spec says so itself).
    """
    make = _factory("policy", policy, registry)
    if uses_truth is None:
        uses_truth = bool(isinstance(policy, str)
                          and getattr((registry or get_registry()).get("policy", parse_reference(policy)[0]), "uses_truth", False))
    problem, truth = _problem(uses_truth)

    protocol = _has_members(make, Policy)

    def shapes_and_ranges() -> None:
        fresh = make()
        fresh.reset(problem, N_RUNS)
        _posterior(fresh)
        rng = np.random.default_rng(0)
        _arms(fresh.select(rng), (N_RUNS,), "select")
        _arms(fresh.sample_actions(3, rng), (N_RUNS, 3), "sample_actions")
        _arms(fresh.sample_actions(1, rng), (N_RUNS, 1), "sample_actions")

    def deterministic_under_a_seed() -> None:
        first, second = _play(make(), problem, truth, 7, evaluate_with=8), _play(make(), problem, truth, 7, evaluate_with=8)
        if not (np.array_equal(first[0], second[0]) and np.array_equal(first[1], second[1])
                and all(np.array_equal(a, b) for a, b in zip(first[2], second[2]))):
            _fail("two fresh policies given the same rng seed and rewards chose different arms: draw only from "
                  "the rng passed in, never from global state")

    def sample_actions_leaves_state_alone() -> None:
        quiet, evaluated = _play(make(), problem, truth, 3), _play(make(), problem, truth, 3, evaluate_with=4)
        if not (np.array_equal(quiet[0], evaluated[0]) and np.allclose(quiet[1], evaluated[1])):
            _fail("calling sample_actions between steps changed the arms it later selected or its posterior: "
                  "evaluating must not learn or move any state")

    def reset_starts_afresh() -> None:
        reused = make()
        _play(reused, problem, truth, 5)
        again, fresh = _play(reused, problem, truth, 5), _play(make(), problem, truth, 5)
        if not (np.array_equal(again[0], fresh[0]) and np.allclose(again[1], fresh[1])):
            _fail("a reset policy behaved differently from a new one: reset must clear every run's state")

    def runs_are_independent() -> None:
        arms = np.random.default_rng(11).integers(0, N_ARMS, (STEPS, N_RUNS))
        rewards = (np.random.default_rng(12).random((STEPS, N_RUNS)) < 0.5).astype(float)
        twins = [make(), make()]
        for twin, flip in zip(twins, (False, True)):
            twin.reset(problem, N_RUNS)
            for t in range(STEPS):
                given = rewards[t].copy()
                if flip:
                    given[0] = 1.0 - given[0]
                twin.update(arms[t], given)
        if not np.allclose(_posterior(twins[0])[1:], _posterior(twins[1])[1:]):
            _fail("changing the rewards of run 0 changed the posterior of other runs: the R runs a policy holds "
                  "are independent experiments (state in (R, K) arrays, updated row by row)")

    checks = [protocol, shapes_and_ranges, deterministic_under_a_seed, sample_actions_leaves_state_alone,
              reset_starts_afresh, runs_are_independent]
    return [Check("policy", _label(policy), c.__name__, c) for c in checks]


# ---------------------------------------------------------------------------------------------
# Scenes, grippers, samplers, priors, oracles
# ---------------------------------------------------------------------------------------------


@lru_cache(maxsize=4)
def conformance_scene(sensor: str = "phoxi-s") -> tuple[PlacedObject, Observation]:
    """A 3 x 6 x 4 cm box of 0.2 kg on the table under the default camera, seen by ``sensor``."""
    from tslp_core.scene import Camera, place_object, render_depth  # noqa: PLC0415 - heavy, checks only

    model = ObjectModel("conformance-box", trimesh.creation.box(extents=BOX), 0.2, "tslp_core.testing")
    placed = place_object(model, 0)
    return placed, render_depth(placed, Camera(), sensor=sensor, seed=0)


def reference_grasps(kind: str, placed: PlacedObject, opening: float, n: int = 12) -> Grasps:
    """``n`` grasps of ``kind`` on the conformance box: parallel-jaw grasps from above across its
    narrow side, along its length from one end to beyond it (some hold, some miss), and suction
    points on its top along the same line."""
    low, high = placed.mesh.bounds
    middle = (low + high) / 2
    across = int(np.argmin(high[:2] - low[:2]))  # the narrow horizontal side
    along = 1 - across
    line = np.tile(middle, (n, 1))
    line[:, along] += np.linspace(-0.75, 0.75, n) * (high[along] - low[along])
    down = np.tile([0.0, 0.0, -1.0], (n, 1))
    if kind == "suction":
        line[:, 2] = high[2]
        return SuctionGrasps(point=line, approach=down)
    if kind != "parallel-jaw":
        raise InputError(f"the conformance kit has no reference grasps of kind {kind!r}")
    axis = np.zeros((n, 3))
    axis[:, across] = 1.0
    return ParallelJawGrasps(center=line, axis=axis, approach=down, opening=np.full(n, opening))


def _probabilities(values: Any, n: int, method: str) -> np.ndarray:
    array = np.asarray(values)
    if array.shape != (n,) or not np.issubdtype(array.dtype, np.floating):
        _fail(f"{method} returned {array.dtype} of shape {array.shape} for {n} grasps; expected floats of shape ({n},)")
    if not np.isfinite(array).all() or (n and (array.min() < 0 or array.max() > 1)):
        _fail(f"{method} returned values outside [0, 1] (min {np.nanmin(array)}, max {np.nanmax(array)})")
    return array


def _take(grasps: Grasps, index: np.ndarray) -> Grasps:
    if isinstance(grasps, SuctionGrasps):
        return SuctionGrasps(point=grasps.point[index], approach=grasps.approach[index])
    return ParallelJawGrasps(center=grasps.center[index], axis=grasps.axis[index],
                             approach=grasps.approach[index], opening=grasps.opening[index])


def gripper_checks(gripper: str | Callable[[], Gripper], *, registry: Registry | None = None) -> list[Check]:
    """The checks of a gripper: the members every gripper has, and the parallel-jaw protocol's
    when it says it is one."""
    make = _factory("gripper", gripper, registry)

    def protocol() -> None:
        hand = make()
        missing = missing_members(hand, Gripper)
        if missing:
            _fail(f"it has no {', '.join(missing)} (tslp_core.protocols.Gripper)")
        if not (isinstance(hand.name, str) and isinstance(hand.kind, str)):
            _fail(f"name and kind must be strings, got {hand.name!r} and {hand.kind!r}")
        if not (np.isfinite(hand.max_opening) and hand.max_opening >= 0):
            _fail(f"max_opening must be a finite number of metres >= 0, got {hand.max_opening!r}")
        if hand.kind == "parallel-jaw" and missing_members(hand, ParallelJawGripper):
            lacking = ", ".join(missing_members(hand, ParallelJawGripper))
            _fail(f"its kind is parallel-jaw but it lacks {lacking} (tslp_core.protocols.ParallelJawGripper), "
                  "which the built-in oracle needs")

    return [Check("gripper", _label(gripper), "protocol", protocol)]


def sampler_checks(
    sampler: str | Callable[[Gripper], Sampler], *, gripper: str | Gripper = "yumi", n: int = 10,
    registry: Registry | None = None,
) -> list[Check]:
    """The checks of a sampler, built with ``gripper``, on the conformance box."""
    hand = _gripper(gripper, registry)
    make = lambda: _factory("sampler", sampler, registry)(hand)  # noqa: E731

    protocol = _has_members(make, Sampler)

    def grasps_of_the_gripper_on_the_object() -> None:
        for sensor in ("ideal", "phoxi-s"):
            placed, observation = conformance_scene(sensor)
            grasps = make().sample(observation, n, seed=0)
            if len(grasps) != n:
                _fail(f"asked for {n} grasps under sensor {sensor!r}, it returned {len(grasps)}")
            if getattr(grasps, "kind", None) != hand.kind:
                _fail(f"it returned {getattr(grasps, 'kind', type(grasps).__name__)!r} grasps for a {hand.kind!r} gripper")
            points = grasps.center if isinstance(grasps, ParallelJawGrasps) else grasps.point
            low, high = placed.mesh.bounds
            reach = max(hand.max_opening, 0.01)
            if not np.isfinite(points).all() or np.any(points < low - reach) or np.any(points > high + reach):
                _fail(f"under sensor {sensor!r} a grasp lies off the object (world bounds {low} to {high})")
            if isinstance(grasps, ParallelJawGrasps):
                _check_parallel_jaw(grasps, hand)

    def deterministic_under_a_seed() -> None:
        _, observation = conformance_scene()
        first, second = make().sample(observation, n, seed=5), make().sample(observation, n, seed=5)
        for field_name in ("center", "axis", "approach", "opening", "point"):
            if hasattr(first, field_name) and not np.array_equal(getattr(first, field_name), getattr(second, field_name)):
                _fail(f"the same seed gave different grasps ({field_name}): draw only from the seed passed in")

    def too_many_is_an_input_error() -> None:
        _, observation = conformance_scene()
        try:
            grasps = make().sample(observation, 2000, seed=0)
        except InputError:
            return
        except Exception as exc:  # the check is about which error
            _fail(f"asked for more grasps than the box holds, it raised {type(exc).__name__} ({exc}); raise "
                  "tslp_core.errors.InputError saying how many it found")
        if len(grasps) != 2000:
            _fail(f"asked for 2000 grasps it returned {len(grasps)} instead of raising InputError")

    checks = [protocol, grasps_of_the_gripper_on_the_object, deterministic_under_a_seed, too_many_is_an_input_error]
    return [Check("sampler", _label(sampler), c.__name__, c) for c in checks]


def _check_parallel_jaw(grasps: ParallelJawGrasps, hand: Gripper) -> None:
    axis, approach, opening = (np.asarray(a, dtype=float) for a in (grasps.axis, grasps.approach, grasps.opening))
    if not (np.allclose(np.linalg.norm(axis, axis=1), 1, atol=1e-6) and np.allclose(np.linalg.norm(approach, axis=1), 1, atol=1e-6)):
        _fail("axis and approach must be unit vectors")
    if np.abs(np.einsum("ij,ij->i", axis, approach)).max() > 1e-3:
        _fail("a grasp's axis is not perpendicular to its approach")
    if opening.min() <= 0 or opening.max() > hand.max_opening * (1 + 1e-9):
        _fail(f"openings {opening.min():.4f}-{opening.max():.4f} m fall outside (0, {hand.max_opening}] of the gripper")


def prior_checks(
    prior: str | Callable[[], PriorModel], *, kind: str = "parallel-jaw", opening: float = 0.05,
    registry: Registry | None = None,
) -> list[Check]:
    """The checks of a prior model, scoring reference grasps of ``kind`` on the conformance box."""
    make = _factory("prior", prior, registry)
    built: list[PriorModel] = []

    def model() -> PriorModel:  # one model for every check: loading weights may be slow
        if not built:
            built.append(make())
        return built[0]

    def scene() -> tuple[Observation, Grasps]:
        placed, observation = conformance_scene()
        return observation, reference_grasps(kind, placed, opening)

    protocol = _has_members(model, PriorModel)

    def probabilities_per_grasp() -> None:
        observation, grasps = scene()
        _probabilities(model().score(observation, grasps), len(grasps), "score")

    def deterministic() -> None:
        observation, grasps = scene()
        if not np.array_equal(model().score(observation, grasps), model().score(observation, grasps)):
            _fail("scoring the same grasps twice gave different q: a prior must be a function of its input")

    def batch_independent() -> None:
        observation, grasps = scene()
        whole = model().score(observation, grasps)
        index = np.arange(len(grasps))[::3]
        part = _probabilities(model().score(observation, _take(grasps, index)), len(index), "score")
        if not np.allclose(part, whole[index], atol=1e-5):
            _fail("a grasp's q changed with the other grasps in its batch: score each grasp on its own merits")

    checks = [protocol, probabilities_per_grasp, deterministic, batch_independent]
    return [Check("prior", _label(prior), c.__name__, c) for c in checks]


def oracle_checks(
    oracle: str | Callable[[Gripper], QualityOracle], *, gripper: str | Gripper = "yumi",
    registry: Registry | None = None,
) -> list[Check]:
    """The checks of a quality oracle, built with ``gripper``, on the conformance box."""
    hand = _gripper(gripper, registry)
    make = lambda: _factory("oracle", oracle, registry)(hand)  # noqa: E731

    def scene() -> tuple[PlacedObject, Grasps]:
        placed, _ = conformance_scene()
        return placed, reference_grasps(hand.kind, placed, hand.max_opening)

    protocol = _has_members(make, QualityOracle)

    def probabilities_per_grasp() -> None:
        placed, grasps = scene()
        p = _probabilities(make().quality(placed, grasps, seed=0), len(grasps), "quality")
        if p.max() == p.min():
            _fail(f"every reference grasp got p = {p[0]}, those through the box's middle and those beside it alike")

    def deterministic_under_a_seed() -> None:
        placed, grasps = scene()
        if not np.array_equal(make().quality(placed, grasps, seed=3), make().quality(placed, grasps, seed=3)):
            _fail("the same seed gave different p: draw only from the seed passed in")

    def wrong_grasp_kind_is_an_input_error() -> None:
        placed, _ = scene()
        other = "suction" if hand.kind == "parallel-jaw" else "parallel-jaw"
        try:
            make().quality(placed, reference_grasps(other, placed, 0.05), seed=0)
        except InputError:
            return
        except Exception as exc:  # the check is about which error
            _fail(f"given {other} grasps it raised {type(exc).__name__} ({exc}); raise tslp_core.errors.InputError "
                  "naming the grasp kinds")
        _fail(f"given {other} grasps for a {hand.kind} gripper it returned p instead of raising InputError")

    checks = [protocol, probabilities_per_grasp, deterministic_under_a_seed, wrong_grasp_kind_is_an_input_error]
    return [Check("oracle", _label(oracle), c.__name__, c) for c in checks]


def object_source_checks(
    source: str | Callable[[], Any], *, split: str | None = None, registry: Registry | None = None
) -> list[Check]:
    """The checks of an object source: it lists the ids of ``split``, loads the first as an
    object model, and refuses an unknown id with an InputError."""
    make = _factory("object-source", source, registry)

    def lists_and_loads() -> None:
        found = make()
        ids = list(found.list_objects(split))
        if not ids or not all(isinstance(i, str) for i in ids):
            _fail(f"list_objects() returned {ids[:3]!r}...: expected a non-empty list of id strings")
        model = found.load(ids[0])
        if not isinstance(model, ObjectModel):
            _fail(f"load({ids[0]!r}) returned {type(model).__name__}, expected tslp_core.objects.ObjectModel")
        if not model.mesh.is_watertight:
            _fail(f"load({ids[0]!r}) returned a mesh that is not closed: the renderer and oracle need a solid")

    def unknown_id_is_an_input_error() -> None:
        try:
            make().load("no-such-object-id-xyz")
        except InputError:
            return
        except Exception as exc:  # the check is about which error
            _fail(f"load of an unknown id raised {type(exc).__name__} ({exc}); raise tslp_core.errors.InputError")
        _fail("load of an unknown id returned an object instead of raising InputError")

    checks = [lists_and_loads, unknown_id_is_an_input_error]
    return [Check("object-source", _label(source), c.__name__, c) for c in checks]


def _run_all(checks: Iterable[Check]) -> None:
    for check in checks:
        check()


def check_policy(policy: str | Callable[[], Policy], **kwargs: Any) -> None:
    """Run every :func:`policy_checks`; the first failure raises :class:`ConformanceError`."""
    _run_all(policy_checks(policy, **kwargs))


def check_sampler(sampler: str | Callable[[Gripper], Sampler], **kwargs: Any) -> None:
    """Run every :func:`sampler_checks`."""
    _run_all(sampler_checks(sampler, **kwargs))


def check_prior(prior: str | Callable[[], PriorModel], **kwargs: Any) -> None:
    """Run every :func:`prior_checks`."""
    _run_all(prior_checks(prior, **kwargs))


def check_oracle(oracle: str | Callable[[Gripper], QualityOracle], **kwargs: Any) -> None:
    """Run every :func:`oracle_checks`."""
    _run_all(oracle_checks(oracle, **kwargs))
