"""Shared test configuration: hypothesis profiles and the parallel run.

Hypothesis profiles: ``ci`` (selected by ``.ci/run`` through ``HYPOTHESIS_PROFILE=ci``)
is derandomized, so every CI run tries the same examples and passes or fails the same
way, and prints the reproduction blob of a failure; ``default`` (local runs) keeps
exploring new random examples on every run. A test's own ``@settings`` (e.g.
``max_examples``) still applies on top of the profile. The profile is loaded in each
pytest-xdist worker too (each imports this file), and the ``ci`` profile keeps no example
database, so the workers share no state through it.

Parallel run: when pytest-xdist is installed (the ``test`` and ``dev`` extras install it)
and the command line chooses no distribution itself (no ``-n``, ``--dist``, ``--tx``, nor
``--pdb``, ``--collect-only``, ``-p no:xdist``), :func:`pytest_cmdline_main` asks for
``-n auto --maxprocesses 4 --dist loadgroup`` on a machine with two or more CPUs: the
README's ``.venv/bin/pytest -q`` runs on 2 workers on CI's 2 cores. This cannot live in
``addopts``: ``-n`` there is an error wherever xdist is missing, while this way a plain
``pytest -q`` without xdist runs serially. ``-n 0`` runs serially with xdist installed.
``loadgroup`` hands out the :data:`GROUPS` first (each kept on one worker, the largest
first), then the other tests one at a time to whichever worker is free. Why these
choices, and the figures: ``docs/decisions.md``, "Tests and CI".
"""

from __future__ import annotations

import os

import pytest
from hypothesis import settings

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("OMP_NUM_THREADS", "1")

settings.register_profile(
    "ci", derandomize=True, print_blob=True, max_examples=50, deadline=None, database=None
)
settings.register_profile("default", settings.get_profile("default"))
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))

#: The most workers the automatic parallel run starts (each compiles the numba kernels it
#: needs when the on-disk cache is cold, ~0.4 GB of memory each).
MAX_WORKERS = 4


def _cpus() -> int:
    """CPUs this process may run on (the affinity mask where the platform has one)."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def wants_auto_parallel(config: pytest.Config) -> bool:
    """Whether to turn on the parallel run: xdist present, nothing chosen, >= 2 CPUs.

    Never in an xdist worker (it has ``config.workerinput``): workers call
    ``pytest_cmdline_main`` too, and one that asked for workers would start its own.
    """
    if not config.pluginmanager.hasplugin("xdist") or hasattr(config, "workerinput"):
        return False
    opt = config.option
    chosen = (
        opt.numprocesses is not None
        or opt.dist != "no"
        or bool(opt.tx)
        or getattr(opt, "distload", False)
        or opt.usepdb
        or opt.collectonly
    )
    return not chosen and _cpus() >= 2


@pytest.hookimpl(tryfirst=True)
def pytest_cmdline_main(config: pytest.Config) -> None:
    """Set ``-n auto --maxprocesses 4 --dist loadgroup`` when :func:`wants_auto_parallel`.

    Runs before xdist's own ``pytest_cmdline_main`` (both ``tryfirst``; this file is
    registered later, so pluggy calls it first), which turns ``numprocesses`` into workers.
    """
    if wants_auto_parallel(config):
        config.option.numprocesses = "auto"
        if not config.option.maxprocesses:
            config.option.maxprocesses = MAX_WORKERS
        config.option.dist = "loadgroup"
    elif hasattr(config, "workerinput") and config.workerinput.get("dist") == "loadgroup":
        # a worker parses the command line anew, so without this it would not know the
        # mode was set here, and would not send its tests' groups to the scheduler
        config.option.loadgroup = True


@pytest.hookimpl(optionalhook=True)
def pytest_configure_node(node) -> None:
    """Tell each xdist worker the distribution mode (read by :func:`pytest_cmdline_main`)."""
    node.workerinput["dist"] = node.config.option.dist


#: Tests that share costly work, kept on one xdist worker (``--dist loadgroup``): a
#: module-scoped fixture (computed once per worker that runs any of its tests) or the
#: numba kernels a group of tests is the first to compile (cached on disk once compiled,
#: so the rest of the group loads them). Node-id prefix -> group. ``loadgroup`` hands out
#: the groups first, the largest first, then the other tests one at a time, so the
#: workers finish close together.
GROUPS: tuple[tuple[str, str], ...] = (
    ("tests/test_ipls.py::", "ipls"),
    ("tests/test_inverse_dynamics.py::", "inverse_dynamics"),
    ("tests/test_demos.py::test_demo_prints_its_figure[inverse_dynamics.py]", "inverse_dynamics"),
    ("tests/test_inverse_kinematics.py::", "inverse_kinematics"),
    ("tests/test_demos.py::test_demo_prints_its_figure[inverse_kinematics.py]", "inverse_kinematics"),
    ("tests/test_aim.py::", "aim"),
    ("tests/test_hostile.py::", "hostile"),
    ("tests/test_cli.py::", "cli"),
    ("tests/test_primitive.py::", "primitive"),
    ("tests/test_sim.py::", "sim"),
    ("tests/test_viz.py::", "viz"),
    ("tests/test_integrity.py::", "integrity"),
)  # fmt: skip


def group_of(nodeid: str) -> str | None:
    """The :data:`GROUPS` group of a test's node id, or None (scheduled on its own)."""
    for prefix, group in GROUPS:
        if nodeid.startswith(prefix):
            return group
    return None


def pytest_configure(config: pytest.Config) -> None:
    # registered here too, so that the marks are known without xdist installed
    config.addinivalue_line("markers", "xdist_group(name): tests kept on one xdist worker")


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Mark the :data:`GROUPS` tests ``xdist_group`` (before xdist reads the marks)."""
    for item in items:
        group = group_of(item.nodeid)
        if group is not None and item.get_closest_marker("xdist_group") is None:
            item.add_marker(pytest.mark.xdist_group(group))
