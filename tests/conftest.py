import numpy as np
import pytest


@pytest.fixture(autouse=True)
def isolated_home(tmp_path_factory, monkeypatch):
    """Nothing a test runs (rerun's CLI included) may write into the real HOME."""
    home = tmp_path_factory.mktemp("home")
    monkeypatch.setenv("HOME", str(home))
    for var in ("XDG_CONFIG_HOME", "XDG_CACHE_HOME", "XDG_DATA_HOME"):
        monkeypatch.setenv(var, str(home / var.lower()))


@pytest.fixture
def arm_problem():
    """One K = 20 problem with a clear best arm and a prior that is informative but imperfect."""
    rng = np.random.default_rng(7)
    p = np.sort(rng.uniform(0.05, 0.6, 20))
    p[-1] = 0.9
    q = np.clip(p + rng.normal(0, 0.15, 20), 0, 1)
    return q, p
