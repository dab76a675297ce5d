"""CI runs the README's test command deterministically (issue 15, item 15)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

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
