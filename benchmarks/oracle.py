"""Speed and fidelity of the robust wrench-resistance oracle, against Dex-Net's cvxopt QP.

(a) The wrench-resistance decision (step 3 of :mod:`tslp_wrench.oracle`) for many perturbed
    grasp trials on a few test shapes (boxes, cylinders, random convex hulls, several masses and
    friction coefficients, so that both outcomes are common). The batched decision
    (``WrenchProblems.decide`` on built wrench bases: the geometric certificates, their checks
    and the batched exact search, all timed) against a per-grasp loop of ``cvxopt.solvers.qp`` in Dex-Net's
    formulation (:mod:`tslp_wrench.reference`) on the identical bases, in the same run. Reports
    both throughputs, their ratio (goal >= 100) and the share of identical resist/fail decisions
    (goal >= 0.99), plus the batched solver alone (no certificates) and the time of the whole
    oracle for 1000 grasps x 25 trials on a box.

Medians over ``--repeats``. Last line: ``oracle key=value ...``.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import numpy as np
import trimesh

from tslp_core.errors import InputError
from tslp_core.types import ParallelJawGrasps, PlacedObject
from tslp_grippers.parallel_jaw import yumi
from tslp_wrench.oracle import RobustWrenchOracle
from tslp_wrench.perturb import perturbed_trials
from tslp_wrench.problems import GRAVITY_TARGET, WrenchProblems
from tslp_wrench.reference import cvxopt_residuals
from tslp_wrench.solver import wrench_in_span
from timing import median_seconds

TOLERANCE = 0.01


def on_table(name: str, mesh: trimesh.Trimesh, mass: float) -> PlacedObject:
    """The mesh centred over the origin and resting on z = 0."""
    mesh = mesh.copy()
    low, high = mesh.bounds
    mesh.apply_translation([-(low[0] + high[0]) / 2, -(low[1] + high[1]) / 2, -low[2]])
    return PlacedObject(name, mesh, mass, center_of_mass=mesh.center_mass, table_z=0.0)


def benchmark_shapes(rng: np.random.Generator) -> list[tuple[PlacedObject, float]]:
    """(object, friction) pairs: boxes, a standing and a lying cylinder, random convex hulls."""
    lying = trimesh.creation.cylinder(radius=0.018, height=0.12, sections=48)
    lying.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0]))
    hulls = [trimesh.convex.convex_hull(rng.normal(size=(40, 3)) * [0.008, 0.025, 0.015]) for _ in range(3)]
    return [
        (on_table("box", trimesh.creation.box(extents=(0.03, 0.08, 0.05)), 0.4), 0.5),
        (on_table("bar", trimesh.creation.box(extents=(0.035, 0.2, 0.04)), 0.2), 0.4),
        (on_table("cylinder", trimesh.creation.cylinder(radius=0.02, height=0.08, sections=48), 0.5), 0.5),
        (on_table("lying-cylinder", lying, 0.3), 0.4),
        *((on_table(f"hull-{i}", hull, 0.35), 0.5) for i, hull in enumerate(hulls)),
    ]


def random_grasps(placed: PlacedObject, n: int, rng: np.random.Generator) -> ParallelJawGrasps:
    """Top-down grasps near the centre of mass at random heights, the jaws closing roughly
    across the object's narrower horizontal side (within about 15 degrees)."""
    height = placed.mesh.extents[2]
    across = 0.0 if placed.mesh.extents[0] <= placed.mesh.extents[1] else np.pi / 2
    angle = across + rng.normal(0.0, 0.25, n)
    center = np.column_stack([
        placed.center_of_mass[0] + rng.normal(0.0, 0.01, n),
        placed.center_of_mass[1] + rng.normal(0.0, 0.02, n),
        rng.uniform(0.3, 0.9, n) * height,
    ])
    axis = np.column_stack([np.cos(angle), np.sin(angle), np.zeros(n)])
    return ParallelJawGrasps(center, axis, np.tile([0.0, 0.0, -1.0], (n, 1)), np.full(n, 0.05))


def wrench_problems(n_grasps: int, n_trials: int, seed: int) -> list[WrenchProblems]:
    """Step-3 problems of all trials that pass steps 1-2, one part per test shape."""
    rng = np.random.default_rng(seed)
    batches = []
    for placed, friction in benchmark_shapes(rng):
        oracle = RobustWrenchOracle(yumi(friction=friction), n_trials=n_trials)
        g = random_grasps(placed, n_grasps, rng)
        trials, mu = perturbed_trials(
            g.center, g.axis, g.approach, g.opening, friction, n_trials,
            oracle.translation_sigma, oracle.rotation_sigma, oracle.friction_sigma, rng,
        )
        batches.append(oracle.wrench_problems(placed, trials, mu))
    return batches



def solver_part(args: argparse.Namespace) -> dict[str, float]:
    """Part (a): batched decision versus the cvxopt loop on identical wrench bases."""
    parts = wrench_problems(args.grasps, args.trials, args.seed)
    problems = WrenchProblems.concatenate(parts)
    basis = problems.basis()
    decisions = problems.decide(TOLERANCE, basis).resists
    batched_s = median_seconds(lambda: problems.decide(TOLERANCE, basis), args.repeats, warm_up=False)
    plain_s = median_seconds(lambda: wrench_in_span(basis, GRAVITY_TARGET, 2, TOLERANCE), args.repeats, warm_up=False)

    # the same number of problems from every shape, for cvxopt
    starts = np.cumsum([0] + [len(p) for p in parts])
    per_shape = max(1, args.cvxopt_problems // len(parts))
    rng = np.random.default_rng(args.seed)
    subset = np.concatenate([lo + rng.permutation(hi - lo)[:per_shape] for lo, hi in zip(starts[:-1], starts[1:])])
    reference = cvxopt_residuals(basis[subset], GRAVITY_TARGET, 2) <= TOLERANCE
    cvxopt_s = median_seconds(lambda: cvxopt_residuals(basis[subset], GRAVITY_TARGET, 2), args.cvxopt_repeats, warm_up=False)

    box = on_table("box", trimesh.creation.box(extents=(0.03, 0.08, 0.05)), 0.2)
    box_grasps = random_grasps(box, 1000, np.random.default_rng(args.seed))
    oracle = RobustWrenchOracle(yumi())
    oracle_s = median_seconds(lambda: oracle.quality(box, box_grasps, seed=args.seed), args.repeats, warm_up=False)

    batched_rate = len(problems) / batched_s
    cvxopt_rate = len(subset) / cvxopt_s
    return {
        "batched_evals_per_s": batched_rate,
        "cvxopt_evals_per_s": cvxopt_rate,
        "speedup": batched_rate / cvxopt_rate,
        "agreement": float(np.mean(decisions[subset] == reference)),
        "resist_share": float(np.mean(decisions)),
        "solver_only_speedup": (len(problems) / plain_s) / cvxopt_rate,
        "problems": len(problems),
        "cvxopt_problems": len(subset),
        "box_1000x25_s": oracle_s,
    }


def pipeline_part(args: argparse.Namespace) -> dict[str, float]:
    """(b) The whole per-pose pipeline on one core: render the depth image, sample 10 x 100 arms,
    and score them with the oracle (25 trials each), over the first test objects' most probable
    poses; median seconds per pose."""
    from tslp_core.components import build
    from tslp_core.scene import Camera, place_object, render_depth
    from tslp_core.world import list_objects, load_object

    gripper = build("gripper", "yumi")
    sampler = build("sampler", "antipodal", gripper)
    oracle = build("oracle", f"wrench:n_trials={args.trials}", gripper)
    seconds = []
    for object_id in list_objects("random-urdfs:test")[: args.pipeline_poses]:
        placed = place_object(load_object(object_id), 0)  # loading and stable poses are not timed
        start = time.perf_counter()
        observation = render_depth(placed, Camera())
        try:
            for arm_set in range(10):
                grasps = sampler.sample(observation, 100, seed=arm_set)
                oracle.quality(placed, grasps, seed=arm_set)
        except InputError:
            continue  # a pose without 100 grasps
        seconds.append(time.perf_counter() - start)
    return {"pipeline_poses": len(seconds), "pipeline_median_s": float(np.median(seconds)),
            "pipeline_max_s": float(np.max(seconds))}


# Each part measures one thing and returns its figures.
PARTS: list[Callable[[argparse.Namespace], dict[str, float]]] = [solver_part, pipeline_part]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grasps", type=int, default=400, help="random grasps per test shape")
    parser.add_argument("--trials", type=int, default=25, help="perturbed trials per grasp")
    parser.add_argument("--cvxopt-problems", type=int, default=1400, help="bases solved by the cvxopt loop")
    parser.add_argument("--repeats", type=int, default=5, help="timing repeats of the batched runs")
    parser.add_argument("--cvxopt-repeats", type=int, default=3, help="timing repeats of the cvxopt loop")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--pipeline-poses", type=int, default=20, help="test poses timed in part (b)")
    args = parser.parse_args()
    figures: dict[str, float] = {}
    for part in PARTS:
        figures.update(part(args))
    for key, value in figures.items():
        print(f"{key:>22}: {value:.4g}")
    print("oracle " + " ".join(f"{key}={value:.4g}" for key, value in figures.items()))


if __name__ == "__main__":
    main()
