"""An event hook's output: one CSV row per (arm set or pose, policy) as the experiment runs."""

import csv
import os

HEADER = ["run_id", "experiment_id", "command", "unit", "policy", "mean_score", "runs"]


def write_scores(path, experiment, unit, policy, scores):
    """Append a row; a new file gets the header first. Rows of every run are kept apart by
    ``run_id``, so rerunning a configuration never overwrites earlier rows."""
    new = not os.path.exists(path) or os.path.getsize(path) == 0
    with open(path, "a", newline="") as handle:
        writer = csv.writer(handle)
        if new:
            writer.writerow(HEADER)
        writer.writerow([experiment.run_id, experiment.experiment_id, experiment.command, unit, policy,
                         f"{float(scores.mean()):.4f}", len(scores)])
