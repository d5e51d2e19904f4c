"""Loading plugins: broken ones are reported by name and never take the others down."""

import json
import os
import subprocess
import sys
import textwrap
import types
from pathlib import Path

import numpy as np
import pytest

from tslp_core import hookimpl
from tslp_core.errors import PluginError
from tslp_core.plugins import DISABLE_AUTOLOAD_ENV, build_registry
from tslp_core.specs import PolicySpec, parameter_help

REPO = Path(__file__).resolve().parents[1]
DEMO_ARMS = REPO / "examples" / "arms" / "demo.npz"


def install_distribution(root: Path, name: str, modules: dict[str, str], entry_points: dict[str, str]) -> None:
    """Make ``root`` hold an installed distribution: its modules and a .dist-info with entry points."""
    for module, source in modules.items():
        (root / f"{module}.py").write_text(textwrap.dedent(source))
    info = root / f"{name.replace('-', '_')}-1.2.3.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: 1.2.3\n")
    lines = "\n".join(f"{k} = {v}" for k, v in entry_points.items())
    (info / "entry_points.txt").write_text(f"[tslp]\n{lines}\n")


def run_tslp(*args: str, path: Path | None = None, env: dict | None = None) -> subprocess.CompletedProcess:
    environment = {**os.environ, **(env or {})}
    if path is not None:
        environment["PYTHONPATH"] = str(path)
    return subprocess.run(
        [sys.executable, "-m", "tslp_core.cli", *args], capture_output=True, text=True, env=environment, timeout=120
    )


@pytest.fixture
def third_party(tmp_path):
    install_distribution(
        tmp_path,
        "tslp-broken",
        {"tslp_broken_plugin": "raise ImportError('needs the frobnicator library')"},
        {"broken": "tslp_broken_plugin"},
    )
    install_distribution(
        tmp_path,
        "tslp-always-first",
        {
            "tslp_first_arm": """
                from tslp_core import hookimpl
                from tslp_core.specs import PolicySpec

                @hookimpl
                def tslp_register_policies():
                    return [PolicySpec("always-first", "tslp_policies.index:Greedy", "a third party's policy")]
            """
        },
        {"first-arm": "tslp_first_arm"},
    )
    return tmp_path


def test_broken_plugin_is_listed_with_its_error_and_others_still_load(third_party):
    done = run_tslp("plugins", "--json", path=third_party)
    assert done.returncode == 0, done.stderr
    listing = json.loads(done.stdout)
    broken = {p["name"]: p for p in listing["plugins"]}["broken"]
    assert broken["status"] == "broken"
    assert broken["distribution"] == "tslp-broken"
    assert "ImportError: needs the frobnicator library" in broken["error"]
    assert {"always-first", "tslp-5", "oracle"} <= {c["name"] for c in listing["components"]}
    warning = [line for line in done.stderr.splitlines() if "broken" in line]
    assert len(warning) == 1 and "needs the frobnicator library" in warning[0]


def test_bandit_still_runs_beside_a_broken_plugin_and_accepts_a_third_party_policy(third_party):
    help_text = run_tslp("bandit", "--help", path=third_party).stdout
    assert "always-first" in help_text
    done = run_tslp("bandit", str(DEMO_ARMS), "--policies", "always-first,oracle", "--steps", "20", path=third_party)
    assert done.returncode == 0, done.stderr
    assert "always-first" in done.stdout and "oracle" in done.stdout


def test_autoload_can_be_disabled(third_party):
    done = run_tslp("plugins", "--json", path=third_party, env={DISABLE_AUTOLOAD_ENV: "1"})
    listing = json.loads(done.stdout)
    status = {p["name"]: p["status"] for p in listing["plugins"]}
    assert status["broken"] == "disabled" and status["first-arm"] == "disabled"
    assert status["policies"] == "loaded"
    assert "always-first" not in {c["name"] for c in listing["components"]}
    assert "broken" not in done.stderr


def plugin_with(*specs):
    module = types.SimpleNamespace()
    module.tslp_register_policies = hookimpl(lambda: list(specs))
    return module


def test_a_second_plugin_registering_a_taken_name_is_broken_naming_both_and_the_rest_work():
    first = plugin_with(PolicySpec("mine", "tslp_policies.index:Greedy", "one"))
    second = plugin_with(
        PolicySpec("mine", "tslp_policies.index:Greedy", "two"), PolicySpec("also-mine", "tslp_policies.index:Greedy", "three")
    )
    registry = build_registry([], extra_plugins=[("alpha", first), ("beta", second)])
    info = {p.name: p for p in registry.plugins}
    assert info["alpha"].status == "loaded" and info["beta"].status == "broken"
    assert "registers policy 'mine', a name plugin 'alpha' already registered; rename the policy in plugin 'beta'" in (
        info["beta"].error
    )
    assert registry.get("policy", "mine").plugin == "alpha" and "also-mine" not in registry.names("policy")


def test_a_third_party_cannot_take_a_built_in_name_and_every_command_keeps_working(tmp_path):
    """Fault 1 of the plugin-authors issue: a plugin registering 'greedy' made every command,
    --help included, die with a traceback."""
    install_distribution(
        tmp_path,
        "tslp-clash",
        {"tslp_clash": """
            from tslp_core import hookimpl
            from tslp_core.specs import PolicySpec

            @hookimpl
            def tslp_register_policies():
                return [PolicySpec("greedy", "tslp_policies.index:Greedy", "a second greedy")]
        """},
        {"clash": "tslp_clash"},
    )
    done = run_tslp("bandit", str(DEMO_ARMS), "--policies", "greedy,oracle", "--steps", "20", path=tmp_path)
    assert done.returncode == 0, done.stderr
    warnings = [line for line in done.stderr.splitlines() if line.startswith("tslp: warning:")]
    assert len(warnings) == 1 and "plugin 'clash' (tslp-clash 1.2.3) is broken" in warnings[0]
    assert "a name plugin 'policies' already registered" in warnings[0] and "Traceback" not in done.stderr
    listing = json.loads(run_tslp("plugins", "--json", path=tmp_path).stdout)
    greedy = [c for c in listing["components"] if c["name"] == "greedy"]
    assert len(greedy) == 1 and greedy[0]["plugin"] == "policies"


def test_an_entry_point_named_like_a_built_in_plugin_is_refused_and_credits_nothing(tmp_path):
    """Fault 2: an entry point called 'policies' got pluggy's ValueError dumping every module,
    and tslp's own policies were credited to the third party."""
    install_distribution(
        tmp_path,
        "tslp-samename",
        {"tslp_samename": """
            from tslp_core import hookimpl
            from tslp_core.specs import PolicySpec

            @hookimpl
            def tslp_register_policies():
                return [PolicySpec("other", "tslp_policies.index:Greedy", "another policy")]
        """},
        {"policies": "tslp_samename"},
    )
    done = run_tslp("plugins", "--json", path=tmp_path)
    assert done.returncode == 0, done.stderr
    listing = json.loads(done.stdout)
    mine = [p for p in listing["plugins"] if p["name"] == "policies"]
    assert [p["distribution"] for p in mine] == ["tslp", "tslp-samename"]
    assert mine[1]["status"] == "broken" and "entry point name 'policies' is already the name of a plugin of tslp" in (
        mine[1]["error"]
    )
    assert {c["plugin"] for c in listing["components"] if c["name"] in ("greedy", "tslp-5")} == {"policies"}
    assert "other" not in {c["name"] for c in listing["components"]}
    assert "Plugin name already registered" not in done.stderr


def test_a_misspelt_hook_name_is_reported_with_the_nearest_hook():
    """Fault 3: ``tslp_register_policie`` was ignored without a word."""
    typo = types.SimpleNamespace(tslp_register_policie=hookimpl(lambda: []))
    registry = build_registry([], extra_plugins=[("typo", typo)])
    info = {p.name: p for p in registry.plugins}["typo"]
    assert info.status == "loaded"
    assert info.warnings == (
        "implements 'tslp_register_policie', which is not a tslp hook, so it is never called; "
        "did you mean 'tslp_register_policies'?",
    )


def test_a_plugin_whose_registration_fails_is_broken_and_unregistered():
    def explode():
        raise RuntimeError("bad config")

    bad = types.SimpleNamespace(tslp_register_policies=hookimpl(explode))
    good = plugin_with(PolicySpec("fine", "tslp_policies.index:Greedy", "works"))
    registry = build_registry([], extra_plugins=[("bad", bad), ("good", good)])
    info = {p.name: p for p in registry.plugins}
    assert info["bad"].status == "broken"
    assert "tslp_register_policies failed: RuntimeError: bad config" in info["bad"].error
    assert registry.names("policy") == ["fine"]
    assert not registry.plugin_manager.has_plugin("bad")


def test_unknown_name_lists_choices_and_suggests_the_nearest():
    registry = build_registry()
    with pytest.raises(PluginError, match=r"unknown policy 'tslp5'; choices: .*Did you mean 'tslp-5'\?"):
        registry.get("policy", "tslp5")


def test_bad_spec_names_are_refused():
    with pytest.raises(PluginError, match="invalid policy name"):
        PolicySpec("Has Spaces", "x:y", "help")


class _Counting:
    """A policy that always pulls arm 0, counting its calls; subclasses break one rule each."""

    calls = 0

    def reset(self, problem, n_runs):
        self.n_runs, self.n_arms = n_runs, problem.n_arms

    def select(self, rng):
        type(self).calls += 1
        return np.zeros(self.n_runs, dtype=int)

    def update(self, arms, rewards):
        pass

    def sample_actions(self, n, rng):
        return np.zeros((self.n_runs, n), dtype=int)

    def posterior_mean(self):
        return np.zeros((self.n_runs, self.n_arms))


class _NoPosterior(_Counting):
    posterior_mean = None


class _WrongShape(_Counting):
    def select(self, rng):
        return np.zeros(self.n_runs + 1, dtype=int)


class _OutOfRange(_Counting):
    def sample_actions(self, n, rng):
        return np.full((self.n_runs, n), self.n_arms + 2)


@pytest.mark.parametrize(("policy", "message"), [
    (_NoPosterior, "policy 'broken-policy' of plugin 'tests' has no posterior_mean: a policy needs reset, select, "
                   "update, sample_actions, posterior_mean (see tslp_core.protocols.Policy)"),
    (_WrongShape, "policy 'broken-policy' of plugin 'tests': select returned int64 of shape (3,); expected integer "
                  "arm indices of shape (2,)"),
    (_OutOfRange, "policy 'broken-policy' of plugin 'tests': sample_actions returned arm 7; arms are 0 to 4"),
])
def test_a_policy_breaking_the_protocol_is_named_before_its_results_are_used(policy, message, monkeypatch):
    """Fault 6: a policy without posterior_mean failed only after every step had run, and wrong
    shapes gave a broadcasting traceback from the engine."""
    from tslp_core.bandit import EvaluationProtocol, RolloutUnit, run_unit
    from tslp_core.plugins import get_registry

    monkeypatch.setitem(get_registry().components["policy"], "broken-policy",
                        PolicySpec("broken-policy", policy, "breaks a rule", plugin="tests"))
    _Counting.calls = policy.calls = 0
    unit = RolloutUnit("broken-policy", np.linspace(0.1, 0.9, 5), np.linspace(0.1, 0.9, 5))
    with pytest.raises(PluginError) as error:
        run_unit(unit, 2, EvaluationProtocol(steps=30), seed=0)
    assert str(error.value) == message
    assert policy.calls <= 1  # found at the first call, not after the run


def test_an_event_hook_that_raises_is_reported_once_and_the_experiment_finishes():
    """Fault 6: an event hook that raised aborted the experiment with a raw traceback."""
    from tslp_core.bandit import EvaluationProtocol
    from tslp_core.errors import PluginWarning
    from tslp_core.experiment import run_experiment
    from tslp_core.types import ArmSet

    heard = []

    def explode(experiment, arm_set):
        raise RuntimeError("disk full")

    failing = types.SimpleNamespace(tslp_arms_sampled=hookimpl(explode))
    listening = types.SimpleNamespace(tslp_arms_sampled=hookimpl(lambda arm_set: heard.append(arm_set.index)))
    registry = build_registry(extra_plugins=[("listener", listening), ("csv-writer", failing)])
    sets = [ArmSet(i, np.linspace(0.1, 0.9, 5), np.linspace(0.1, 0.9, 5)) for i in range(3)]
    with pytest.warns(PluginWarning) as caught:
        report = run_experiment(sets, ("greedy", "oracle"), n_runs=2, seed=0, registry=registry,
                                protocol=EvaluationProtocol(steps=10))
    assert len(caught) == 1
    assert str(caught[0].message) == (
        "plugin 'csv-writer' failed in tslp_arms_sampled (RuntimeError: disk full); it hears no more events in "
        "this run, and the run goes on"
    )
    assert heard == [0, 1, 2] and report.stats("oracle").mean == pytest.approx(90.0)


def test_plugins_lists_every_components_parameters_with_type_default_and_help():
    """Fault 5: nothing showed a component's parameters."""
    listing = json.loads(run_tslp("plugins", "--json").stdout)
    by_name = {(c["kind"], c["name"]): c for c in listing["components"]}
    assert by_name[("policy", "epsilon-greedy")]["parameters"] == [
        {"name": "epsilon", "type": "float", "default": 0.1,
         "help": "probability of a uniformly random arm at each step, in [0, 1]"},
        {"name": "S", "type": "float", "default": 0.0,
         "help": "prior strength of the Beta posterior whose mean is followed (0: uniform)"},
    ]
    sampler = {p["name"]: p for p in by_name[("sampler", "antipodal")]["parameters"]}
    assert sampler["table_clearance"]["default"] == 0.005 and "above the table" in sampler["table_clearance"]["help"]
    undocumented = [(c["name"], p["name"]) for c in listing["components"] for p in c["parameters"] if not p["help"]]
    assert undocumented == []
    verbose = run_tslp("plugins", "-v").stdout
    assert "  epsilon: float = 0.1  probability of a uniformly random arm at each step, in [0, 1]" in verbose


def test_parameter_help_comes_from_param_lines_of_the_factory_and_its_bases():
    class Base:
        """A base.

        :param S: prior strength,
            over two lines
        :param tau: the base's word
        """

        def __init__(self, S: float = 0.0, tau: float = 1.0) -> None: ...

    class Child(Base):
        """A child.

        :param tau: temperature of the softmax
        """

    assert parameter_help(Child) == {"S": "prior strength, over two lines", "tau": "temperature of the softmax"}


@pytest.mark.parametrize(("annotation", "default", "value", "expected"), [
    ("int | None", None, 25, 25),
    ("int | None", None, 25.0, 25),
    ("float", 0.0, 5, 5),
    ("float | None", None, "1e-3", 1e-3),
    ("str | os.PathLike[str] | None", None, 123, "123"),
    ("bool", True, False, False),
])
def test_parameters_are_converted_to_their_declared_type(annotation, default, value, expected):
    def factory(x=default):
        return x

    factory.__annotations__ = {"x": annotation}
    got = PolicySpec("typed", factory, "a typed factory").build(x=value)
    assert got == expected and type(got) is type(expected)


@pytest.mark.parametrize(("annotation", "default", "value", "message"), [
    ("int | None", None, 2.5, "policy 'typed': parameter x must be an integer, got 2.5"),
    ("int", 3, "abc", "policy 'typed': parameter x must be an integer, got 'abc'"),
    ("float | None", None, "fast", "policy 'typed': parameter x must be a number, got 'fast'"),
    ("bool", True, 1, "policy 'typed': parameter x must be true or false, got 1"),
])
def test_a_parameter_of_the_wrong_type_is_one_line_before_any_work(annotation, default, value, message):
    built = []

    def factory(x=default):
        built.append(x)

    factory.__annotations__ = {"x": annotation}
    with pytest.raises(PluginError) as caught:
        PolicySpec("typed", factory, "a typed factory").build(x=value)
    assert str(caught.value) == message and built == []


CSV_WRITER = """
    import csv
    from tslp_core import hookimpl
    from tslp_core.specs import OptionSpec

    @hookimpl
    def tslp_register_options():
        return [OptionSpec("csv", None, "file to write one row per (arm set, policy) to", type=str),
                OptionSpec("digits", 3, "decimals of the scores")]

    @hookimpl
    def tslp_policy_evaluated(experiment, arm_set, policy, result):
        options = experiment.options["scores"]
        if options["csv"]:
            with open(options["csv"], "a", newline="") as handle:
                csv.writer(handle).writerow([arm_set.index, policy, round(float(result.scores.mean()), options["digits"])])
"""


@pytest.fixture
def csv_plugin(tmp_path):
    install_distribution(tmp_path, "tslp-scores", {"tslp_scores": CSV_WRITER}, {"scores": "tslp_scores"})
    return tmp_path


def test_a_plugin_declares_options_that_reach_its_hooks_converted(csv_plugin, tmp_path):
    """Fault 8: an event-hook plugin had to read an environment variable for its options."""
    out = tmp_path / "scores.csv"
    done = run_tslp("bandit", str(DEMO_ARMS), "--policies", "greedy,oracle", "--steps", "20",
                    "--plugin-option", f"scores.csv={out}", "--plugin-option", "scores.digits=1", path=csv_plugin)
    assert done.returncode == 0, done.stderr
    rows = out.read_text().splitlines()
    assert [row.split(",")[1] for row in rows] == ["greedy", "oracle"] * (len(rows) // 2) and len(rows) >= 2
    assert all(len(row.split(",")[2].partition(".")[2]) <= 1 for row in rows)
    listing = run_tslp("plugins", "-v", path=csv_plugin).stdout
    assert "scores.digits: int = 3  decimals of the scores" in listing


@pytest.mark.parametrize(("option", "message"), [
    ("scores.digits=many", "plugin option scores.digits must be an integer, got 'many'"),
    ("scores.csvv=a.csv", "plugin 'scores' has no option 'csvv'; its options: csv, digits. Did you mean scores.csv?"),
    ("nobody.x=1", "plugin 'nobody' declares no options; plugins with options: scores"),
    ("scores-csv", "cannot read plugin option 'scores-csv': write PLUGIN.NAME=VALUE"),
])
def test_a_bad_plugin_option_is_a_usage_error_before_any_work(csv_plugin, option, message):
    done = run_tslp("bandit", str(DEMO_ARMS), "--plugin-option", option, path=csv_plugin)
    assert done.returncode == 2 and message in done.stderr, done.stderr
    assert "Traceback" not in done.stderr


def test_one_plugin_is_disabled_by_name_and_the_others_load(third_party):
    done = run_tslp("plugins", "--json", path=third_party, env={"TSLP_DISABLE_PLUGINS": "first-arm, broken"})
    status = {p["name"]: (p["status"], p["error"]) for p in json.loads(done.stdout)["plugins"]}
    assert status["first-arm"] == ("disabled", "TSLP_DISABLE_PLUGINS names it")
    assert status["broken"][0] == "disabled" and status["policies"][0] == "loaded"
    assert "broken" not in done.stderr


def test_plugins_hooks_shows_who_implements_each_hook(csv_plugin):
    table = json.loads(run_tslp("plugins", "--hooks", "--json", path=csv_plugin).stdout)
    assert table["tslp_register_options"] == ["scores"]
    assert sorted(table["tslp_policy_evaluated"]) == ["rerun", "scores"]
    assert table["tslp_register_samplers"] == ["antipodal"] and list(table)[0] == "tslp_register_policies"


def test_explore_says_so_when_no_plugin_writes_the_recording(tmp_path):
    out = tmp_path / "run.rrd"
    done = run_tslp("explore", "--arms", "10", "--arm-sets", "1", "--runs", "1", "--steps", "10", "--policies", "greedy",
                    "--out", str(out), env={"TSLP_DISABLE_PLUGINS": "rerun"})
    assert done.returncode == 0, done.stderr
    assert "no plugin wrote the recording" in done.stderr and "recording:" not in done.stdout and not out.exists()


def test_a_plugin_whose_options_are_malformed_is_broken_and_the_rest_work():
    from tslp_core.specs import OptionSpec

    good = types.SimpleNamespace(tslp_register_options=hookimpl(lambda: [OptionSpec("out", "x.csv", "where")]))
    twice = types.SimpleNamespace(tslp_register_options=hookimpl(
        lambda: [OptionSpec("out", None, "one"), OptionSpec("out", None, "two")]))
    wrong = plugin_with(PolicySpec("mine-too", "tslp_policies.index:Greedy", "a policy"))
    wrong.tslp_register_options = hookimpl(lambda: ["out=1"])
    registry = build_registry([], extra_plugins=[("good", good), ("twice", twice), ("wrong", wrong)])
    info = {p.name: p for p in registry.plugins}
    assert info["good"].status == "loaded" and registry.resolve_options() == {"good": {"out": "x.csv"}}
    assert info["twice"].status == "broken" and "option 'out' is declared twice" in info["twice"].error
    assert info["wrong"].status == "broken" and "returned str, expected OptionSpec" in info["wrong"].error
    assert "mine-too" not in registry.names("policy")
