"""tslp-example-plugin: what a third party's plugin looks like.

Registration imports nothing heavy: the factories are ``"module:attribute"`` strings that tslp
imports only when the component is built.
"""

from tslp_core import hookimpl
from tslp_core.specs import OptionSpec, PolicySpec, PriorSpec

from tslp_example.scores import write_scores


@hookimpl
def tslp_register_policies():
    return [PolicySpec("boltzmann", "tslp_example.policy:Boltzmann",
                       "softmax exploration over the Beta posterior means (temperature tau)")]


@hookimpl
def tslp_register_priors():
    return [PriorSpec("centre", "tslp_example.prior:CentrePrior",
                      "q from how close a grasp is to the middle of the object in the image")]


@hookimpl
def tslp_register_options():
    return [OptionSpec("csv", None, "append one row per (arm set or pose, policy) to this CSV file", type=str)]


@hookimpl
def tslp_policy_evaluated(experiment, arm_set, policy, result):
    """`tslp explore` and `tslp bandit`: a row per (arm set, policy)."""
    path = experiment.options["example"]["csv"]
    if path:
        write_scores(path, experiment, f"arm set {arm_set.index}", policy, result.scores)


@hookimpl
def tslp_pose_finished(experiment, outcome):
    """`tslp benchmark`: a row per (pose, policy), as each pose is stored."""
    path = experiment.options["example"]["csv"]
    if path and outcome.status == "done":
        unit = f"{outcome.task.object_id} pose {outcome.task.pose_index}"
        for policy, runs in outcome.policies.items():
            write_scores(path, experiment, unit, policy, runs.scores)
