"""CI runs the README's test command deterministically (issue 15, item 15)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import settings

ROOT = Path(__file__).resolve().parents[1]
README_COMMAND = 'python3 -m venv .venv && .venv/bin/pip install ".[test]" && .venv/bin/pytest -q'


def test_ci_runs_the_readme_command_with_the_derandomized_profile():
    script = (ROOT / ".ci" / "run").read_text()
    assert README_COMMAND in (ROOT / "README.md").read_text()
    assert README_COMMAND in script
    env_line = script.index('export HYPOTHESIS_PROFILE="${HYPOTHESIS_PROFILE:-ci}"')
    assert env_line < script.index(README_COMMAND)


def test_the_ci_profile_is_derandomized_and_prints_the_blob():
    ci = settings.get_profile("ci")
    assert ci.derandomize and ci.print_blob and ci.max_examples == 50
    assert settings.get_profile("default").derandomize is False


def test_the_profile_is_chosen_by_the_environment():
    code = "from hypothesis import settings; print(settings.default.derandomize)"
    for profile, expected in (("ci", "True"), ("default", "False")):
        env = dict(os.environ, HYPOTHESIS_PROFILE=profile)
        out = subprocess.run(
            [sys.executable, "-c", f"import sys; sys.path.insert(0, 'tests'); import conftest; {code}"],
            cwd=ROOT, env=env, capture_output=True, text=True, check=True,
        )  # fmt: skip
        assert out.stdout.strip() == expected


def test_ci_checks_lint_format_and_types_with_the_dev_pins():
    import tomllib

    script = (ROOT / ".ci" / "run").read_text()
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())
    dev = project["project"]["optional-dependencies"]["dev"]
    pins = [d for d in dev if "==" in d]
    assert {p.split("==")[0] for p in pins} >= {"ruff", "mypy"}
    for pin in pins:
        assert f'"{pin}"' in script, pin
    for command in ("ruff check", "ruff format --check", "bin/mypy"):
        assert command in script, command
    assert project["tool"]["mypy"]["files"] == ["dmp_lwppr", "viz"]


def _pytest(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    """``python -m pytest -v ARGS`` on one quick test of this file, in the repository."""
    quick = "tests/test_ci.py::test_the_ci_profile_is_derandomized_and_prints_the_blob"
    return subprocess.run(
        [sys.executable, "-m", "pytest", "-v", "-p", "no:cacheprovider", *args, quick],
        cwd=ROOT, env=dict(os.environ, **(env or {})), capture_output=True, text=True,
        timeout=300,
    )  # fmt: skip


def test_the_suite_runs_serially_without_xdist():
    """``-p no:xdist`` stands for a venv without pytest-xdist: the plain command still runs."""
    run = _pytest("-p", "no:xdist")
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-2000:]
    assert "1 passed" in run.stdout and "workers" not in run.stdout


def test_the_suite_runs_on_workers_when_xdist_is_installed():
    """No ``-n`` given: conftest asks for the workers, each runs tests and starts no more."""
    pytest.importorskip("xdist")
    import conftest

    if conftest._cpus() < 2:
        pytest.skip("one CPU: the suite runs serially")
    run = _pytest(env={"PYTEST_XDIST_AUTO_NUM_WORKERS": "2"})
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-2000:]
    assert "created: 2/2 workers" in run.stdout and "[gw" in run.stdout
    assert "1 passed" in run.stdout
    serial = _pytest("-n", "0")  # an explicit choice wins
    assert serial.returncode == 0 and "workers" not in serial.stdout


def test_the_test_and_dev_extras_install_xdist():
    import tomllib

    extras = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    for name in ("test", "dev"):
        assert any(d.startswith("pytest-xdist") for d in extras["optional-dependencies"][name])


def test_every_xdist_group_names_tests_that_exist():
    """A renamed file or test would leave its group empty, silently: each prefix is found."""
    import conftest

    for prefix, group in conftest.GROUPS:
        path, _, name = prefix.partition("::")
        assert (ROOT / path).is_file(), prefix
        if name:
            func, _, param = name.partition("[")
            assert f"def {func}(" in (ROOT / path).read_text(), prefix
            assert not param or (ROOT / "demos" / param.rstrip("]")).is_file(), prefix
        assert conftest.group_of(prefix + ("" if name else "test_x")) == group
    assert conftest.group_of("tests/test_regressor.py::test_x") is None
    assert (
        conftest.group_of("tests/test_demos.py::test_demo_prints_its_figure[02_new_targets.py]")
        is None
    )
