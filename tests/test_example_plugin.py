"""The third-party example in examples/tslp-example-plugin, installed as a user would install it
(pip, from its own pyproject), then used through every command that runs an experiment."""

from __future__ import annotations

import csv
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
EXAMPLE = REPO / "examples" / "tslp-example-plugin"
DEMO_ARMS = REPO / "examples" / "arms" / "demo.npz"
SMALL = ["--arms", "20", "--arm-sets", "2", "--runs", "2", "--steps", "30"]


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    """The example installed with pip into a folder of its own (its dependency, tslp, is the one
    under test, so pip is told not to fetch it)."""
    target = tmp_path_factory.mktemp("site")
    source = tmp_path_factory.mktemp("source") / EXAMPLE.name  # pip builds in the tree: keep ours clean
    shutil.copytree(EXAMPLE, source, ignore=shutil.ignore_patterns("build", "*.egg-info", "__pycache__"))
    subprocess.run(
        [sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--no-build-isolation",
         "--target", str(target), str(source)],
        check=True, capture_output=True, text=True, env={**os.environ, "PIP_NO_INDEX": "1"},
    )
    return target


def tslp(site: Path, *args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(site)}
    return subprocess.run([sys.executable, "-m", "tslp_core.cli", *args], capture_output=True, text=True,
                          env=env, cwd=cwd, timeout=300)


def test_it_is_listed_with_its_components_parameters_and_option(site):
    listing = json.loads(tslp(site, "plugins", "--json").stdout)
    plugin = {p["name"]: p for p in listing["plugins"]}["example"]
    assert (plugin["distribution"], plugin["status"]) == ("tslp-example-plugin", "loaded")
    assert plugin["options"][0]["name"] == "csv"
    components = {(c["kind"], c["name"]): c for c in listing["components"]}
    boltzmann = components[("policy", "boltzmann")]
    assert boltzmann["plugin"] == "example"
    assert [p["name"] for p in boltzmann["parameters"]] == ["tau", "S"]
    assert boltzmann["parameters"][0]["help"].startswith("temperature")
    assert components[("prior", "centre")]["plugin"] == "example"


def test_its_own_tests_pass_tslps_conformance_kit(site):
    done = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "--rootdir", str(EXAMPLE), str(EXAMPLE / "tests")],
        capture_output=True, text=True, env={**os.environ, "PYTHONPATH": str(site)}, timeout=300,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    assert " passed" in done.stdout and "failed" not in done.stdout


def test_explore_runs_its_policy_and_prior_records_them_and_feeds_its_hook(site, tmp_path):
    scores = tmp_path / "scores.csv"
    done = tslp(site, "explore", "--prior", "centre", "--policies", "boltzmann:tau=0.1,S=5,greedy", *SMALL,
                "--out", "run.rrd", "--plugin-option", f"example.csv={scores}", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "boltzmann:tau=0.1,S=5" in done.stdout
    rows = list(csv.DictReader(scores.open()))
    assert [(r["unit"], r["policy"]) for r in rows] == [
        ("arm set 0", "boltzmann:tau=0.1,S=5"), ("arm set 0", "greedy"),
        ("arm set 1", "boltzmann:tau=0.1,S=5"), ("arm set 1", "greedy"),
    ]
    recording = json.loads(tslp(site, "inspect", str(tmp_path / "run.rrd"), "--json").stdout)
    assert recording["policies"] == ["boltzmann:tau=0.1,S=5", "greedy"]
    assert recording["plugins"]["example"] == "tslp-example-plugin 0.1.0"
    assert recording["config"]["prior"] == "centre"


def test_bandit_runs_its_policy(site):
    done = tslp(site, "bandit", str(DEMO_ARMS), "--policies", "boltzmann:tau=0.1,oracle", "--steps", "30", "--json")
    assert done.returncode == 0, done.stderr
    assert set(json.loads(done.stdout)["policies"]) == {"boltzmann:tau=0.1", "oracle"}


def test_the_benchmark_runs_its_policy_and_prior_and_feeds_its_hook(site, tmp_path):
    scores = tmp_path / "bench.csv"
    done = tslp(site, "benchmark", "--objects", "random-urdfs/990", "--poses", "1", "--prior", "centre",
                "--policies", "boltzmann,greedy", *SMALL, "--no-cache", "--out", str(tmp_path / "bench"),
                "--plugin-option", f"example.csv={scores}")
    assert done.returncode == 0, done.stderr
    table = (tmp_path / "bench" / "table1.csv").read_text()
    assert "boltzmann" in table and "greedy" in table
    assert [r["policy"] for r in csv.DictReader(scores.open())] == ["boltzmann", "greedy"]


def test_a_bad_parameter_of_its_policy_is_one_line_naming_it(site):
    done = tslp(site, "bandit", str(DEMO_ARMS), "--policies", "boltzmann:tau=abc")
    assert done.returncode == 2
    assert done.stderr.strip().splitlines()[-1] == "Error: policy 'boltzmann': parameter tau must be a number, got 'abc'"
