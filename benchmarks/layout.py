"""How the house looks: modules and lines per sub-package, the largest modules and the
longest functions (numba kernels apart), then one JSON line.

    python benchmarks/layout.py

tests/test_layout.py enforces the limits (80 lines per function outside numba kernels,
500 per module); this script prints where the code stands against them.
"""

from __future__ import annotations

import ast
import collections
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _package(rel: Path) -> str:
    if rel.parts[0] == "viz":
        return "viz"
    return "dmp_lwppr" if len(rel.parts) == 2 else f"dmp_lwppr.{rel.parts[1]}"


def survey() -> tuple[dict[str, list[tuple[int, str]]], list[tuple[int, bool, str]]]:
    """Lines per module, grouped by package, and (lines, jitted, name) per function."""
    modules: dict[str, list[tuple[int, str]]] = collections.defaultdict(list)
    functions: list[tuple[int, bool, str]] = []
    for path in sorted([*(ROOT / "dmp_lwppr").rglob("*.py"), *(ROOT / "viz").rglob("*.py")]):
        rel = path.relative_to(ROOT)
        text = path.read_text()
        modules[_package(rel)].append((len(text.splitlines()), rel.as_posix()))
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                jitted = any("jit" in ast.unparse(d) for d in node.decorator_list)
                length = node.end_lineno - node.lineno + 1  # type: ignore[operator]
                functions.append((length, jitted, f"{rel.as_posix()}:{node.name}"))
    return modules, functions


def main() -> None:
    modules, functions = survey()
    print(f"{'package':24s} {'modules':>7s} {'lines':>6s}  largest module")
    for pkg, mods in sorted(modules.items()):
        n, name = max(mods)
        print(f"{pkg:24s} {len(mods):7d} {sum(m[0] for m in mods):6d}  {name} ({n})")
    plain = sorted((f for f in functions if not f[1]), reverse=True)
    jitted = sorted((f for f in functions if f[1]), reverse=True)
    biggest = max(m for mods in modules.values() for m in mods)
    print(f"largest module: {biggest[1]} ({biggest[0]} lines)")
    print(f"longest function outside numba kernels: {plain[0][2]} ({plain[0][0]} lines)")
    print(f"longest numba kernel: {jitted[0][2]} ({jitted[0][0]} lines)")
    summary = {
        "modules_per_package": {k: len(v) for k, v in sorted(modules.items())},
        "modules": sum(len(v) for v in modules.values()),
        "largest_module": {"name": biggest[1], "lines": biggest[0]},
        "longest_function": {"name": plain[0][2], "lines": plain[0][0]},
        "functions_over_80_lines": sum(1 for f in plain if f[0] > 80),
        "longest_kernel": {"name": jitted[0][2], "lines": jitted[0][0]},
    }
    print(json.dumps(summary))


if __name__ == "__main__":
    main()
