"""Shared pytest configuration."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import settings

# CI runs more examples; the profile is chosen by the CI environment variable that .ci/run sets.
settings.register_profile("ci", max_examples=200, deadline=None)
settings.register_profile("dev", max_examples=50, deadline=None)
settings.load_profile("ci" if os.environ.get("CI") else "dev")


def pytest_configure(config: object) -> None:
    # Keep the reachability cache of the test run away from the user's ~/.cache, while
    # still sharing it between tests (and subprocesses) of one run, as a user would.
    if "TABLECLEAR_CACHE_DIR" not in os.environ:
        import tempfile

        os.environ["TABLECLEAR_CACHE_DIR"] = tempfile.mkdtemp(prefix="tableclear-test-cache-")


@pytest.fixture
def private_cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """An empty reachability cache for one test, so that it computes rather than reads."""
    monkeypatch.setenv("TABLECLEAR_CACHE_DIR", str(tmp_path / "cache"))


@pytest.fixture(params=["libyaml", "python"])
def yaml_loader(request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch) -> str:
    """Each YAML test twice: over libyaml's C parser and over PyYAML's pure-Python one (the
    fallback when PyYAML has no libyaml); the name of the loader in use."""
    from tableclear import _files

    name: str = request.param
    if name not in _files.LOADERS:
        pytest.skip("PyYAML was built without libyaml")
    monkeypatch.setattr(_files, "LOADER", _files.LOADERS[name])
    return name
