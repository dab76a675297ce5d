"""A pytest plugin that reports the CPU time of a test run, per process (``-p _cpu_report``).

Loaded with ``PYTHONPATH=tests pytest -p _cpu_report``, it prints at the end of the run,
for the main process and for every pytest-xdist worker: the user + system CPU seconds of
the process and of the subprocesses it waited for (``resource.getrusage`` SELF +
CHILDREN: the main process's include the workers), and the CPU seconds spent inside numba compilations (the ``numba:compile``
events, outermost only, so a kernel compiled inside another's compilation counts once),
with the functions whose compilations cost the most (exclusive CPU seconds, number of
compilations); and the tests that took the most CPU (setup, call and teardown, with the
subprocesses they waited for). A cold run is one with an empty numba cache (no ``*.nbi``/``*.nbc``).

Under other load the wall time says little; the largest per-process CPU figure is what
the wall time of the parallel run tends to on an otherwise idle machine (each worker
runs on its own core). Used for the figures in ``docs/decisions.md``, "Tests and CI".
"""

from __future__ import annotations

import collections
import resource
import time

import pytest

#: Functions listed per process in the report.
TOP = 8

_stack: list[list[float]] = []
_per_fn: collections.defaultdict[str, float] = collections.defaultdict(float)
_count: collections.Counter[str] = collections.Counter()
_outer = [0.0]
_workers: dict[str, dict] = {}
_per_test: dict[str, float] = {}

#: Tests listed by CPU (their own process and the subprocesses they waited for).
TOP_TESTS = 25


def _listen() -> None:
    from numba.core import event

    class _Compile(event.Listener):
        def on_start(self, ev: event.Event) -> None:
            _stack.append([time.process_time(), 0.0])

        def on_end(self, ev: event.Event) -> None:
            t0, inner = _stack.pop()
            dt = time.process_time() - t0
            if _stack:
                _stack[-1][1] += dt
            else:
                _outer[0] += dt
            fn = ev.data["dispatcher"].py_func
            name = f"{fn.__module__.rsplit('.', 1)[-1]}.{fn.__name__}"
            _per_fn[name] += dt - inner
            _count[name] += 1

    event.register("numba:compile", _Compile())


def _cpu_with_children() -> float:
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


@pytest.hookimpl(wrapper=True)
def pytest_runtest_protocol(item, nextitem):
    t0 = _cpu_with_children()
    try:
        return (yield)
    finally:
        _per_test[item.nodeid] = _cpu_with_children() - t0


def _summary() -> dict:
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    top = sorted(_per_fn.items(), key=lambda kv: -kv[1])[:TOP]
    tests = sorted(_per_test.items(), key=lambda kv: -kv[1])[:TOP_TESTS]
    return {
        "tests": [(nodeid, round(s, 2)) for nodeid, s in tests],
        "cpu": own.ru_utime + own.ru_stime,
        "children": kids.ru_utime + kids.ru_stime,
        "compile": _outer[0],
        "compilations": sum(_count.values()),
        "top": [(name, round(s, 2), _count[name]) for name, s in top],
    }


def pytest_configure(config: pytest.Config) -> None:
    _listen()


def pytest_sessionfinish(session: pytest.Session) -> None:
    out = getattr(session.config, "workeroutput", None)
    if out is not None:  # an xdist worker: the controller reads this in testnodedown
        out["cpu_report"] = _summary()


@pytest.hookimpl(optionalhook=True)
def pytest_testnodedown(node, error) -> None:
    rep = getattr(node, "workeroutput", {}).get("cpu_report")
    if rep is not None:
        _workers[node.gateway.id] = rep


def _line(name: str, rep: dict) -> str:
    top = ", ".join(f"{n} {s:.1f}s/{c}" for n, s, c in rep["top"])
    return (
        f"{name}: CPU {rep['cpu']:.1f} s + subprocesses {rep['children']:.1f} s; numba "
        f"compiling {rep['compile']:.1f} s in {rep['compilations']} compilations ({top})"
    )


def pytest_terminal_summary(terminalreporter) -> None:
    terminalreporter.section("CPU time per process (tests/_cpu_report.py)")
    reps = {"main": _summary(), **dict(sorted(_workers.items()))}
    for name, rep in reps.items():
        terminalreporter.write_line(_line(name, rep))
    tests = sorted(
        ((s, nodeid, name) for name, rep in reps.items() for nodeid, s in rep["tests"]),
        reverse=True,
    )[:TOP_TESTS]
    terminalreporter.write_line(f"slowest {TOP_TESTS} tests by CPU (with their subprocesses):")
    for s, nodeid, name in tests:
        terminalreporter.write_line(f"{s:8.2f}s {name} {nodeid}")
    main = reps["main"]  # its subprocesses include the workers (and theirs), once ended
    terminalreporter.write_line(f"all processes: {main['cpu'] + main['children']:.1f} s CPU")
