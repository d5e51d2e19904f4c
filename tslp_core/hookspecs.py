"""The hook specifications of tslp, in the order they are called.

A plugin is a module (or object) named by an entry point in the ``tslp`` group; it implements
any of these hooks with the :data:`tslp_core.hookimpl` marker. Registration hooks run once, when
the plugin manager builds its registry; event hooks run during every experiment, in the order
listed here, and their return values are ignored.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import pluggy

if TYPE_CHECKING:
    from collections.abc import Sequence

    import click

    from tslp_core.bandit import RolloutResult
    from tslp_core.benchmark.pose import PoseOutcome
    from tslp_core.benchmark.report import BenchmarkReport
    from tslp_core.specs import (
        GripperSpec,
        ObjectSourceSpec,
        OptionSpec,
        OracleSpec,
        PolicySpec,
        PriorSpec,
        SamplerSpec,
    )
    from tslp_core.types import ArmSet, ExperimentInfo

PROJECT = "tslp"
hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)

# ---------------------------------------------------------------------------------------------
# Registration: called once per plugin when the registry is built.
# ---------------------------------------------------------------------------------------------


@hookspec
def tslp_register_policies() -> Sequence[PolicySpec]:
    """Register bandit policies.

    Called once when the registry is built.

    :return: a sequence of :class:`~tslp_core.specs.PolicySpec`; the factory is called with the
        spec's keyword parameters and returns a :class:`~tslp_core.protocols.Policy`.
    """


@hookspec
def tslp_register_grippers() -> Sequence[GripperSpec]:
    """Register grippers.

    Called once when the registry is built.

    :return: a sequence of :class:`~tslp_core.specs.GripperSpec`; the factory returns a
        :class:`~tslp_core.protocols.Gripper`.
    """


@hookspec
def tslp_register_samplers() -> Sequence[SamplerSpec]:
    """Register grasp samplers.

    Called once when the registry is built.

    :return: a sequence of :class:`~tslp_core.specs.SamplerSpec`; the factory is called with the
        gripper first and returns a :class:`~tslp_core.protocols.Sampler`.
    """


@hookspec
def tslp_register_priors() -> Sequence[PriorSpec]:
    """Register prior models.

    Called once when the registry is built.

    :return: a sequence of :class:`~tslp_core.specs.PriorSpec`; the factory returns a
        :class:`~tslp_core.protocols.PriorModel`.
    """


@hookspec
def tslp_register_oracles() -> Sequence[OracleSpec]:
    """Register quality oracles (the hidden ground truth of a simulation).

    Called once when the registry is built.

    :return: a sequence of :class:`~tslp_core.specs.OracleSpec`; the factory is called with the
        gripper first and returns a :class:`~tslp_core.protocols.QualityOracle`.
    """


@hookspec
def tslp_register_object_sources() -> Sequence[ObjectSourceSpec]:
    """Register sources of object meshes.

    Called once when the registry is built.

    :return: a sequence of :class:`~tslp_core.specs.ObjectSourceSpec`.
    """


@hookspec
def tslp_register_options() -> Sequence[OptionSpec]:
    """Declare options of this plugin, for its event hooks (an output path, a flush interval).

    Called once when the registry is built. Users set them on any command that runs an
    experiment with ``--plugin-option PLUGIN.NAME=VALUE`` (repeatable); values are converted to
    the declared type and checked before any work, and reach every event hook as
    ``experiment.options[PLUGIN][NAME]`` (the default where not given).

    :return: a sequence of :class:`~tslp_core.specs.OptionSpec`, names unique within the plugin.
    """


@hookspec
def tslp_register_commands(cli: click.Group) -> None:
    """Add commands to the ``tslp`` command line.

    Called once, after the built-in commands are defined.

    :param cli: the top-level click group; call ``cli.add_command`` or decorate with
        ``@cli.command()``.
    :return: nothing.
    """


# ---------------------------------------------------------------------------------------------
# Experiment events: called during every experiment, in this order.
# ---------------------------------------------------------------------------------------------


@hookspec
def tslp_experiment_started(experiment: ExperimentInfo) -> None:
    """An experiment is about to run.

    Called once, before any arm set is sampled or loaded.

    :param experiment: its ids, command, seed, resolved configuration and plugin versions.
        ``experiment_id`` is the same for every run of one configuration; ``run_id`` is this
        run's own: key per-run state and name output files after it.
    :return: nothing.
    """


@hookspec
def tslp_arms_sampled(experiment: ExperimentInfo, arm_set: ArmSet) -> None:
    """One set of K arms is ready, with its prior q and its truth p.

    Called once per arm set, before any policy runs on it.

    :param experiment: the experiment it belongs to.
    :param arm_set: index, q, p and, in simulation, the grasps, observation and object.
    :return: nothing.
    """


@hookspec
def tslp_policy_evaluated(experiment: ExperimentInfo, arm_set: ArmSet, policy: str, result: RolloutResult) -> None:
    """A policy has finished all its runs on one arm set.

    Called once per (arm set, policy) pair, in arm-set order and then in the order the policies
    were asked for, whatever order the work ran in.

    :param experiment: the experiment it belongs to.
    :param arm_set: the arm set the policy ran on.
    :param policy: the policy's name as the user gave it (for example ``"tslp-5"``).
    :param result: learning curves, scores, final posterior means and pulled arms of every run.
    :return: nothing.
    """


@hookspec
def tslp_experiment_finished(experiment: ExperimentInfo, summary: dict[str, Any]) -> None:
    """An experiment has finished.

    Called once, after the last policy result.

    :param experiment: the experiment that finished.
    :param summary: JSON-serialisable summary (per-policy score statistics, prior mismatch).
    :return: nothing.
    """


# ---------------------------------------------------------------------------------------------
# Benchmark events: called during ``tslp benchmark``, in this order. A benchmark runs many poses
# in worker processes and fires none of the single-experiment events above.
# ---------------------------------------------------------------------------------------------


@hookspec
def tslp_benchmark_started(experiment: ExperimentInfo, n_poses: int, n_todo: int) -> None:
    """A benchmark (or its resumption) is about to run its poses.

    Called once, in the process that stores the results, after every check has passed.

    :param experiment: id (the configuration's digest), command ``"benchmark"``, seed,
        configuration (``config["record"]`` is where a recording is wanted, or None), versions.
    :param n_poses: poses in the selection.
    :param n_todo: poses this run will do (fewer than ``n_poses`` when resuming).
    :return: nothing.
    """


@hookspec
def tslp_pose_finished(experiment: ExperimentInfo, outcome: PoseOutcome) -> None:
    """One pose is done, skipped or failed, and its results are stored.

    Called once per pose run, in the order the poses finish (not the selection's order).

    :param experiment: the benchmark it belongs to.
    :param outcome: the pose, its status and reason, M per arm set and every policy's scores.
    :return: nothing.
    """


@hookspec
def tslp_benchmark_finished(experiment: ExperimentInfo, report: BenchmarkReport) -> None:
    """A benchmark has finished and its report is written.

    Called once, after the last pose; the report covers every complete pose in the folder, those
    of earlier interrupted runs included.

    :param experiment: the benchmark that finished.
    :param report: Table I, scores by prior mismatch, mean learning curves, per-pose summaries.
    :return: nothing.
    """
