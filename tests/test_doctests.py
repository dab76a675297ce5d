"""Every ``Examples`` section of the library's docstrings runs and prints what it says."""

from __future__ import annotations

import doctest
import importlib
import pkgutil

import pytest


def _modules() -> list[str]:
    import dmp_lwppr.viz  # installed from viz/, not below dmp_lwppr/ in an editable install

    names = {"dmp_lwppr.viz"}
    for path, prefix in (
        (dmp_lwppr.__path__, "dmp_lwppr."),
        (dmp_lwppr.viz.__path__, "dmp_lwppr.viz."),
    ):
        for info in pkgutil.walk_packages(path, prefix):
            if not info.name.endswith("__main__"):
                names.add(info.name)
    return sorted(names)


MODULES = _modules()


def test_the_walk_finds_every_sub_package():
    for pkg in ("lwppr", "primitive", "recording", "sim", "tennis", "experiments", "viz"):
        assert f"dmp_lwppr.{pkg}" in MODULES


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # examples that write files write them here
    module = importlib.import_module(name)
    flags = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE
    result = doctest.testmod(module, optionflags=flags, report=True, verbose=False)
    assert result.failed == 0, f"{name}: {result.failed} of {result.attempted} examples failed"
