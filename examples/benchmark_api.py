"""A small benchmark from Python: 6 test poses, three policies, then a look at the tables.

Run: ``.venv/bin/python examples/benchmark_api.py`` (about a minute on 2 cores). The results go
to a temporary folder; give ``out`` a path of your own to keep them, and ``resume=True`` to
finish one that was interrupted.
"""

import tempfile

import pyarrow.compute as pc

from tslp_core import benchmark

with tempfile.TemporaryDirectory() as folder:
    results = benchmark.run(
        "random-urdfs:test", out=f"{folder}/bench", poses=6, policies=["greedy", "tslp-5", "oracle"],
        runs=5, steps=200, workers=2, seed=1,
    )
    print(results.report.table_one_markdown())

    # The tables are pyarrow Tables (``.to_pandas()`` for a DataFrame): one row per run here.
    runs = results.runs
    tslp = runs.filter(pc.equal(runs["policy"], "tslp-5"))
    print(f"{tslp.num_rows} tslp-5 runs, mean score {pc.mean(tslp['score']).as_py():.2f}")

    # Per arm set: the prior mismatch M and how far greedy's arm is from the best one.
    sets = results.arm_sets
    shortfall = pc.subtract(sets["best_p"], sets["greedy_p"])
    print(f"mean M {pc.mean(sets['mismatch']).as_py():.3f}; greedy's arm is {pc.mean(shortfall).as_py():.2f} "
          "below the best arm's p on average")
    print("figures:", ", ".join(sorted(p.name for p in results.files.values() if p.suffix == ".png")))
