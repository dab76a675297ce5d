"""The 0.1 module paths keep working, with a DeprecationWarning, after the redesign."""

from __future__ import annotations

import importlib
import subprocess
import sys

import pytest

from dmp_lwppr import _compat


def test_old_module_paths_are_the_new_modules():
    # one fresh interpreter: no old path is in sys.modules yet
    code = (
        "import importlib, warnings\n"
        "from dmp_lwppr._compat import MOVED_MODULES\n"
        "for old, new in MOVED_MODULES.items():\n"
        "    with warnings.catch_warnings(record=True) as w:\n"
        "        warnings.simplefilter('always')\n"
        "        mod = importlib.import_module(old)\n"
        "    target = importlib.import_module(new)\n"
        "    assert mod is target, (old, mod, target)\n"
        "    assert target.__name__ == target.__spec__.name == new\n"
        "    msgs = [str(x.message) for x in w if x.category is DeprecationWarning]\n"
        "    assert any(new in m for m in msgs), (old, msgs)\n"
        "print(len(MOVED_MODULES))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], check=True, timeout=120, cwd="/", capture_output=True
    )
    assert int(out.stdout) == len(_compat.MOVED_MODULES)


def test_moved_names_of_package_named_modules_warn():
    sim = importlib.import_module("dmp_lwppr.sim")
    with pytest.warns(DeprecationWarning, match="dmp_lwppr.sim.humanoid.render_frames"):
        fn = sim.render_frames
    from dmp_lwppr.sim.humanoid import render_frames

    assert fn is render_frames


def test_public_names_do_not_warn(recwarn):
    from dmp_lwppr import LWPPR, Demonstration, Primitive
    from dmp_lwppr.primitive import Primitive as P2
    from dmp_lwppr.recording import Demonstration as D2

    assert P2 is Primitive and D2 is Demonstration and LWPPR.__module__.startswith("dmp_lwppr")
    assert not [w for w in recwarn if issubclass(w.category, DeprecationWarning)]


def test_unknown_names_are_attribute_errors():
    sim = importlib.import_module("dmp_lwppr.sim")
    with pytest.raises(AttributeError, match="no_such_name"):
        sim.no_such_name  # noqa: B018
