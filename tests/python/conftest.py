"""Shared fixtures of the Python module's tests: the CLI binary and the shared scenarios."""

import os
import pathlib
import shutil

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
SHARED = ROOT.parent / "shared"


def _find_cli():
    """The `arap` tool of the same build (ARAP_CLI, set by CTest), else one of the build folders."""
    env = os.environ.get("ARAP_CLI")
    if env and os.path.isfile(env):
        return env
    for build in sorted(ROOT.glob("build*")):
        candidate = build / "engine" / "apps" / "arap"
        if candidate.is_file():
            return str(candidate)
    return shutil.which("arap")


@pytest.fixture(scope="session")
def cli():
    path = _find_cli()
    if not path:
        pytest.skip("the arap command-line tool is not built")
    return path


@pytest.fixture(scope="session")
def shared():
    if not (SHARED / "scenarios").is_dir():
        pytest.skip("../shared is absent")
    return SHARED


def scenario_path(shared_dir, name):
    for folder in ("scenarios", "sr_scenarios"):
        p = shared_dir / folder / name
        if p.is_file():
            return p
    pytest.skip(f"{name} is not in ../shared")
