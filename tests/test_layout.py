"""The habits of the code base, checked: short functions, modules of a readable size, and
one definition per concept (one atomic-output helper, one owner of MuJoCo kinematics and
name lookups)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SOURCES = sorted([*(ROOT / "dmp_lwppr").rglob("*.py"), *(ROOT / "viz").rglob("*.py")])
if not SOURCES:  # pragma: no cover - tests run from a checkout
    pytest.skip("no source tree next to the tests", allow_module_level=True)

MAX_FUNCTION_LINES = 80  # docstring included; numba kernels are exempt
MAX_MODULE_LINES = 500


def _rel(path: Path) -> str:
    return path.relative_to(ROOT).as_posix()


def _functions(path: Path):
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            jitted = any("jit" in ast.unparse(d) for d in node.decorator_list)
            yield node.name, node.end_lineno - node.lineno + 1, jitted


def test_functions_are_short():
    long = [
        f"{_rel(p)}:{name} ({n} lines)"
        for p in SOURCES
        for name, n, jitted in _functions(p)
        if n > MAX_FUNCTION_LINES and not jitted
    ]
    assert not long, long


def test_modules_are_of_a_readable_size():
    big = [
        f"{_rel(p)} ({n})"
        for p in SOURCES
        if (n := len(p.read_text().splitlines())) > MAX_MODULE_LINES
    ]
    assert not big, big


@pytest.mark.parametrize(
    "needle, owners",
    [
        ("os.replace(", {"dmp_lwppr/recording/_files.py", "dmp_lwppr/recording/_atomic.py"}),
        ("mkstemp(", {"dmp_lwppr/recording/_files.py", "dmp_lwppr/recording/_atomic.py"}),
        ("mj_jacSite(", {"dmp_lwppr/sim/configuration.py"}),
        ("mj_comPos(", {"dmp_lwppr/sim/configuration.py"}),
        ("mj_name2id(", {"dmp_lwppr/sim/model.py"}),
    ],
)
def test_one_definition_per_concept(needle, owners):
    users = {_rel(p) for p in SOURCES if needle in p.read_text()}
    assert users <= owners, f"{needle} outside {sorted(owners)}: {sorted(users - owners)}"
