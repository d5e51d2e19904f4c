"""Property-based: whatever a user feeds tslp, it ends with exit 0 or with one line and exit 2.

Hypothesis generates arm files, mesh files and option values; every command runs in a
subprocess with a memory limit and a time limit, so a hang or a blow-up fails the property.
Nothing may be left behind on failure, and no traceback may reach the user.
"""

import os
import resource
import subprocess
import sys
import zipfile

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

TIME_LIMIT_S = 60
MEMORY_LIMIT = 4 * 2**30
PROPERTY = settings(max_examples=6, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])


def _limit_memory() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))


def run_tslp(*args: str, cwd) -> subprocess.CompletedProcess:
    env = {**os.environ, "OMP_NUM_THREADS": "1", "TSLP_DISABLE_PLUGIN_AUTOLOAD": "1"}
    return subprocess.run([sys.executable, "-m", "tslp_core.cli", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=TIME_LIMIT_S, preexec_fn=_limit_memory, env=env)


def assert_clean_outcome(result: subprocess.CompletedProcess) -> None:
    """Exit 0, or exit 2 with exactly one line on stderr (an ``Error:`` or a usage line) and no traceback."""
    assert "Traceback" not in result.stderr, result.stderr
    assert result.returncode in (0, 2), f"exit {result.returncode}: {result.stderr[-500:]}"
    if result.returncode == 2:
        errors = [line for line in result.stderr.splitlines() if line.startswith("Error:")]
        assert len(errors) == 1, result.stderr


probabilities = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.floats(0, 1))


@st.composite
def arm_file_bytes(draw) -> bytes:
    kind = draw(st.sampled_from(["arrays", "bytes", "zip-of-bytes"]))
    if kind == "bytes":
        return draw(st.binary(max_size=300))
    if kind == "zip-of-bytes":
        import io

        buffer = io.BytesIO()
        with zipfile.ZipFile(buffer, "w") as archive:
            for key in draw(st.lists(st.sampled_from(["q.npy", "p.npy", "x.npy"]), max_size=3, unique=True)):
                archive.writestr(key, draw(st.binary(max_size=100)))
        return buffer.getvalue()
    shape = draw(st.sampled_from([(3,), (1, 1), (2, 5), (1, 40), (3, 4, 2), (0, 5)]))
    other = draw(st.sampled_from([shape, (2, 6), (5,)]))
    q = np.array(draw(st.lists(probabilities, min_size=int(np.prod(shape)), max_size=int(np.prod(shape)))))
    p = np.array(draw(st.lists(probabilities, min_size=int(np.prod(other)), max_size=int(np.prod(other)))))
    import io

    buffer = io.BytesIO()
    np.savez(buffer, q=q.reshape(shape), p=p.reshape(other))
    return buffer.getvalue()


@PROPERTY
@given(content=arm_file_bytes())
def test_any_arm_file_gives_a_table_or_one_line(tmp_path_factory, content):
    folder = tmp_path_factory.mktemp("arms")
    path = folder / "arms.npz"
    path.write_bytes(content)
    result = run_tslp("bandit", str(path), "--steps", "5", "--runs", "2", "--policies", "greedy,tslp-5", cwd=folder)
    assert_clean_outcome(result)
    assert sorted(p.name for p in folder.iterdir()) == ["arms.npz"]


@st.composite
def obj_text(draw) -> str:
    number = st.one_of(st.floats(-1, 1, allow_nan=False), st.sampled_from(["nan", "inf", "1e30", "x"]))
    vertices = draw(st.lists(st.tuples(number, number, number), max_size=8))
    faces = draw(st.lists(st.tuples(*[st.integers(-2, 10)] * 3), max_size=12))
    lines = [f"v {a} {b} {c}" for a, b, c in vertices] + [f"f {a} {b} {c}" for a, b, c in faces]
    return "\n".join(lines) + "\n"


@PROPERTY
@given(extension=st.sampled_from([".obj", ".stl", ".ply"]), text=obj_text(), noise=st.binary(max_size=200),
       as_text=st.booleans(), scale=st.sampled_from(["1", "0.05", "0.001"]))
def test_any_mesh_file_is_observed_or_refused_in_one_line(tmp_path_factory, extension, text, noise, as_text, scale):
    folder = tmp_path_factory.mktemp("mesh")
    path = folder / f"object{extension}"
    path.write_bytes(text.encode() if as_text else noise)
    result = run_tslp("observe", str(path), "--scale", scale, cwd=folder)
    assert_clean_outcome(result)
    assert sorted(p.name for p in folder.iterdir()) == [path.name]


option_values = st.one_of(
    st.text(max_size=12), st.integers(-10**12, 0).map(str), st.integers(10**9, 10**15).map(str),
    st.sampled_from(["1e9", "nan", "-1", "0", "", "ts:S=abc", "greedy,,oracle", "ts:S=-1", "ucb1:S=inf"]),
)


@PROPERTY
@given(option=st.sampled_from(["--runs", "--steps", "--eval-every", "--eval-samples", "--seed", "--policies",
                               "--workers"]),
       value=option_values)
def test_any_option_value_runs_or_is_refused_in_one_line(tmp_path_factory, option, value):
    folder = tmp_path_factory.mktemp("cli")
    arms = os.path.join(os.path.dirname(__file__), "..", "examples", "arms", "demo.npz")
    base = ["bandit", arms, "--steps", "20", "--runs", "2", "--policies", "greedy,tslp-5"]
    result = run_tslp(*base, option, value, cwd=folder)
    assert_clean_outcome(result)
    assert list(folder.iterdir()) == []
