"""Run ``dmp-lwppr`` command lines in one process under a memory limit and a time limit.

Used by ``tests/test_hostile.py``: ``python _hostile_driver.py CASES.json RESULTS.json
MAX_AS_BYTES``. ``CASES.json`` is a list of ``{"id", "argv", "env"}``; each case runs
``dmp_lwppr.cli.main(argv)`` with ``env`` added to the environment, stdout and stderr
captured, under ``signal.alarm`` (:data:`CASE_SECONDS`); the whole process has
``RLIMIT_AS`` set, so an allocation the limits should have refused fails here. The
results (exit status, captured output, seconds, error) are written as JSON.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import resource
import signal
import sys
import time
import traceback

CASE_SECONDS = 20


class _Timeout(Exception):
    pass


def _alarm(_signum: int, _frame: object) -> None:
    raise _Timeout(f"more than {CASE_SECONDS} s")


def main() -> None:
    cases_path, results_path, max_as = sys.argv[1], sys.argv[2], int(sys.argv[3])
    from dmp_lwppr import cli  # imported before the limit: the interpreter's own size

    resource.setrlimit(resource.RLIMIT_AS, (max_as, max_as))
    signal.signal(signal.SIGALRM, _alarm)
    with open(cases_path) as fh:
        cases = json.load(fh)
    results = []
    for case in cases:
        saved = {k: os.environ.get(k) for k in case.get("env", {})}
        os.environ.update(case.get("env", {}))
        out, err = io.StringIO(), io.StringIO()
        t0 = time.perf_counter()
        rc, crash = None, None
        signal.alarm(CASE_SECONDS)
        try:
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                rc = cli.main(case["argv"])
        except BaseException as exc:  # noqa: BLE001 - reported to the test
            crash = "".join(traceback.format_exception_only(type(exc), exc)).strip()
            crash += " | " + " / ".join(traceback.format_tb(exc.__traceback__)[-2:])
        finally:
            signal.alarm(0)
            for k, v in saved.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v
        results.append({
            "id": case["id"], "rc": rc, "stdout": out.getvalue(), "stderr": err.getvalue(),
            "seconds": time.perf_counter() - t0, "crash": crash,
        })  # fmt: skip
        with open(results_path, "w") as fh:  # after every case: a hard crash keeps the rest
            json.dump(results, fh)


if __name__ == "__main__":
    main()
