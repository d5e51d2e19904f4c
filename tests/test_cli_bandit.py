"""``tslp bandit``: the paper's table from arm files, and one-line errors for bad input."""

import json
import re
import pickle

import numpy as np
import pytest
from click.testing import CliRunner

from tslp_core.cli import cli


@pytest.fixture
def arms(tmp_path):
    def write(name="arms.npz", **arrays):
        path = tmp_path / name
        np.savez(path, **arrays)
        return str(path)

    return write


def invoke(*args):
    return CliRunner().invoke(cli, list(args))


def good_arrays():
    rng = np.random.default_rng(0)
    p = rng.uniform(0, 0.8, (2, 30))
    return {"q": np.clip(p + rng.normal(0, 0.2, p.shape), 0, 1), "p": p}


def test_table_lists_every_policy_and_the_mismatch(arms):
    result = invoke("bandit", arms(**good_arrays()), "--steps", "50", "--runs", "3")
    assert result.exit_code == 0, result.output
    for name in ("greedy", "ts-uniform", "tslp-5", "tslp-10", "tslp-50", "tslp-100", "oracle"):
        assert f"\n{name} " in result.output
    assert "prior mismatch M:" in result.output
    assert "n" in result.output.splitlines()[3]


def test_json_summary_has_statistics_and_reproduces(arms):
    path = arms(**good_arrays())
    first = invoke("bandit", path, "--steps", "30", "--runs", "4", "--policies", "tslp-5,oracle", "--json")
    second = invoke("bandit", path, "--steps", "30", "--runs", "4", "--policies", "tslp-5,oracle", "--json")
    assert first.output == second.output
    summary = json.loads(first.output)
    oracle = summary["policies"]["oracle"]
    assert oracle["n"] == 8
    assert oracle["mean"] == pytest.approx(100 * good_arrays()["p"].max(axis=1).mean())
    assert 0 < summary["prior_mismatch"]["mean"] < 0.5


def one_line_error(result, *fragments):
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output
    lines = [line for line in result.output.splitlines() if line.strip()]
    message = lines[-1]
    for fragment in fragments:
        assert fragment in message, message
    return message


def test_missing_array(arms):
    one_line_error(invoke("bandit", arms(q=np.zeros((1, 5)))), "no array 'p'", "found q")


def test_mismatched_shapes(arms):
    one_line_error(invoke("bandit", arms(q=np.zeros((2, 5)), p=np.zeros((2, 6)))), "(2, 5)", "(2, 6)")


def test_values_outside_unit_interval(arms):
    one_line_error(invoke("bandit", arms(q=np.full((1, 5), 1.5), p=np.zeros((1, 5)))), "q[0, 0] = 1.5", "[0, 1]")


def test_nan_values(arms):
    p = np.zeros((1, 5))
    p[0, 3] = np.nan
    one_line_error(invoke("bandit", arms(q=np.zeros((1, 5)), p=p)), "p[0, 3] = nan")


def test_pickled_objects_are_refused(arms):
    payload = np.array([{"evil": pickle.dumps(print)}], dtype=object)
    one_line_error(invoke("bandit", arms(q=payload, p=payload)), "Python objects")


def test_file_that_is_not_npz(tmp_path):
    path = tmp_path / "arms.npz"
    path.write_text("hello")
    one_line_error(invoke("bandit", str(path)), "not an .npz arm file (it starts with neither a zip nor a numpy header)")
    # random bytes were reported as "pickled (object) data" (issue 13)
    path.write_bytes(b"\x01" + np.random.default_rng(0).bytes(2000))
    one_line_error(invoke("bandit", str(path)), "not an .npz arm file (it starts with neither a zip nor a numpy header)")


def test_missing_file(tmp_path):
    one_line_error(invoke("bandit", str(tmp_path / "nope.npz")), "no such arm file")


def test_unknown_policy(arms):
    one_line_error(invoke("bandit", arms(**good_arrays()), "--policies", "greedy,tslp5"),
                   "unknown policy 'tslp5'", "Did you mean 'tslp-5'")


def test_unknown_policy_parameter(arms):
    one_line_error(invoke("bandit", arms(**good_arrays()), "--policies", "ts:T=3"), "no parameter 'T'", "S")


def test_steps_below_one(arms):
    one_line_error(invoke("bandit", arms(**good_arrays()), "--steps", "0"), "--steps", "0")


@pytest.mark.parametrize(("reference", "message"), [
    ("ts:S=abc", "policy 'ts': parameter S must be a number, got 'abc'"),
    ("ts:S=", "policy 'ts': parameter S must be a number, got ''"),
    ("ucb1:S=abc", "policy 'ucb1': parameter S must be a number, got 'abc'"),
    ("bayes-ucb:S=true", "policy 'bayes-ucb': parameter S must be a number, got True"),
    ("epsilon-greedy:epsilon=abc", "policy 'epsilon-greedy': parameter epsilon must be a number, got 'abc'"),
])
def test_a_parameter_of_the_wrong_type_is_one_line_not_a_traceback(arms, reference, message):
    result = invoke("bandit", arms(**good_arrays()), "--policies", reference, "--steps", "10")
    assert result.exit_code == 2
    assert result.output.strip().splitlines()[-1] == f"Error: {message}"


def test_an_empty_policy_between_commas_is_refused(arms):
    result = invoke("bandit", arms(**good_arrays()), "--policies", "greedy,,oracle", "--steps", "10")
    assert result.exit_code == 2
    assert "'greedy,,oracle' has an empty policy between commas; remove the extra comma" in result.output


def test_the_mismatch_line_says_how_many_arm_sets_it_covers(arms):
    arrays = good_arrays()
    arrays["q"][1] = 0.5  # M is undefined on a set with a constant prior
    result = invoke("bandit", arms(**arrays), "--steps", "10", "--policies", "greedy")
    assert result.exit_code == 0
    assert "prior mismatch M: " in result.output and "(mean over the 1 of 2 arm sets where it is defined)" in result.output
    arrays["q"][0] = 0.5
    result = invoke("bandit", arms(**arrays), "--steps", "10", "--policies", "greedy")
    assert "prior mismatch M: undefined (q or p is constant in every one of the 2 arm sets)" in result.output


def test_arm_files_that_are_not_what_they_claim_are_one_line_errors(tmp_path):
    """Issue 13, item 7: a renamed .npy, a member that is not an array, a header claiming 10^10
    values (each was a traceback, the last a MemoryError)."""
    import io
    import zipfile

    renamed = tmp_path / "renamed.npz"
    with open(renamed, "wb") as handle:
        np.save(handle, np.zeros((2, 5)))
    not_array = tmp_path / "bytes.npz"
    with zipfile.ZipFile(not_array, "w") as archive:
        archive.writestr("q.npy", b"hello")
        archive.writestr("p.npy", b"hello")
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(header, {"descr": "<f8", "fortran_order": False, "shape": (100000, 100000)})
    huge = tmp_path / "huge.npz"
    with zipfile.ZipFile(huge, "w") as archive:
        archive.writestr("q.npy", header.getvalue())
        archive.writestr("p.npy", header.getvalue())
    for path, message in [
        (renamed, "expected an .npz archive with arrays 'q' and 'p', got a single array"),
        (not_array, "member 'q' is not a numpy array"),
        (huge, "array 'q' declares shape (100000, 100000), more than 1e+08 values"),
    ]:
        result = invoke("bandit", str(path))
        assert result.exit_code == 2, result.output
        assert message in result.output.splitlines()[-1]


@pytest.mark.parametrize(("option", "value", "arms_per_set"), [
    ("--runs", "1000000000", 30), ("--steps", "1000000000", 30), ("--eval-samples", "1000000000", 30),
    ("--runs", "10", 10**6),  # K = 10^6 arms
])
def test_a_run_too_large_for_memory_is_refused_before_any_work(tmp_path, monkeypatch, option, value, arms_per_set):
    """Issue 13, item 9: these grew past 6 GB within seconds, or were killed by the kernel at 24 GB."""
    monkeypatch.setattr("tslp_core.memory.available_bytes", lambda: 8 * 10**9)  # the same limit on every machine
    path = tmp_path / "arms.npz"
    rng = np.random.default_rng(0)
    np.savez(path, q=rng.random((1, arms_per_set)), p=rng.random((1, arms_per_set)))
    result = invoke("bandit", str(path), option, value)
    assert result.exit_code == 2
    message = result.output.strip().splitlines()[-1]
    assert "of memory, more than the 6.4 GB this machine can give it now; ask for fewer --arms" in message


def test_one_rollout_has_no_interval_and_says_so(arms):
    """Issue 13: with one rollout the CI printed as +- 0.00; it is undefined (null in JSON)."""
    arrays = {k: v[:1] for k, v in good_arrays().items()}
    path = arms(**arrays)
    table = invoke("bandit", path, "--runs", "1", "--steps", "10", "--policies", "greedy")
    assert table.exit_code == 0
    assert re.search(r"^greedy\s+\d+\.\d\d\s+undefined\s+undefined\s+1$", table.output, re.MULTILINE), table.output
    summary = json.loads(invoke("bandit", path, "--runs", "1", "--steps", "10", "--policies", "greedy", "--json").output)
    assert summary["policies"]["greedy"]["std"] is None and summary["policies"]["greedy"]["ci_low"] is None


def test_a_policy_takes_any_number_of_parameters_and_the_option_may_be_repeated(arms):
    """Fault 4 of the plugin-authors issue: ``epsilon-greedy:epsilon=0.1,S=5`` was read as two
    policies, and a repeated --policies kept only the last."""
    path = arms(**good_arrays())
    result = invoke("bandit", path, "--policies", "epsilon-greedy:epsilon=0.1,S=5,greedy", "--policies", "oracle",
                    "--steps", "10", "--json")
    assert result.exit_code == 0, result.output
    summary = json.loads(result.output)
    assert list(summary["policies"]) == ["epsilon-greedy:epsilon=0.1,S=5", "greedy", "oracle"]
    alone = json.loads(invoke("bandit", path, "--policies", "epsilon-greedy:S=5,epsilon=0.1", "--steps", "10",
                              "--json").output)
    first = summary["policies"]["epsilon-greedy:epsilon=0.1,S=5"]["mean"]
    assert alone["policies"]["epsilon-greedy:S=5,epsilon=0.1"]["mean"] == first  # same parameters, same numbers
    stray = invoke("bandit", path, "--policies", "S=5,greedy", "--steps", "10")
    assert stray.exit_code == 2 and "parameter 'S=5' comes before any policy: write policy:S=5" in stray.output


def test_references_split_at_top_level_commas_and_quoted_values_keep_commas_and_colons():
    from tslp_core.specs import format_reference, parse_reference, split_references

    assert split_references("a:x=1,y=2,b,c:z='p,q:r'") == ["a:x=1,y=2", "b", "c:z='p,q:r'"]
    assert parse_reference("gqcnn:model_path=\"/data/run 1,2/m:1.pt\",chunk=64") == (
        "gqcnn", {"model_path": "/data/run 1,2/m:1.pt", "chunk": 64}
    )
    for params in ({"model_path": "/a,b:c.pt", "n": 3}, {"s": "12"}, {"flag": True, "x": 0.5}):
        assert parse_reference(format_reference("x", params)) == ("x", params)
    with pytest.raises(Exception, match="unclosed quote"):
        split_references("a:p='open")
