"""Every script in ``demos/`` runs (quickly) and prints the figure it demonstrates.

Each script runs as a user runs it, ``python demos/NAME.py`` in an empty folder, with
``--quick`` where the full run is long (the inverse dynamics and kinematics experiments)
and with ``--rerun OUT.rrd`` for the first (the option every demo shares; the inverse
experiments always write theirs). Its output is then read for the figure
the README's demos table quotes, and the figure is checked against the claim it
demonstrates (with the margin a short run needs). A new script in ``demos/`` fails
:func:`test_every_demo_is_checked` until it gets an entry in :data:`DEMOS`.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DEMO_DIR = ROOT / "demos"
NUM = r"([-+]?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?)"


def grab(pattern: str, out: str) -> list[float]:
    """The numbers captured by ``pattern`` (``NUM`` groups) in the first matching line."""
    m = re.search(pattern, out, re.M)
    assert m is not None, f"no line matching {pattern!r} in:\n{out}"
    return [float(g) for g in m.groups() if re.fullmatch(NUM, g)]


def check_one_shot(out: str) -> None:
    (worst,) = grab(r"^worst joint: \S+ at " + NUM + r"% of its range", out)
    (mean,) = grab(r"^mean over moving joints: " + NUM + "%", out)
    assert 0 < mean <= worst < 1.0  # one demonstration reproduces every joint to < 1 %


def check_new_targets(out: str) -> None:
    (dev,) = grab(r"max deviation from the scaled original " + NUM, out)
    assert dev < 1e-9  # a new goal scales a proportional joint's movement exactly
    hits, balls = grab(r"^hit rate: " + NUM + "/" + NUM, out)
    assert balls >= 3 and hits >= 0.9 * balls


def check_new_speeds(out: str) -> None:
    rows = re.findall(r"^\s*" + NUM + r"\s+" + NUM + r"\s+" + NUM + r"\s*$", out, re.M)
    speeds = {float(s) for s, _, _ in rows}
    assert {0.5, 2.0} <= speeds and len(rows) >= 3, out
    assert all(float(dev) < 1e-9 for _, _, dev in rows), out  # a new tau: exact time scaling
    durations = {float(s): float(d) for s, d, _ in rows}
    assert durations[0.5] == pytest.approx(4 * durations[2.0], rel=0.02)


def check_goal_change(out: str) -> None:
    jump_y, jump_yd = grab(r"^jump at the switch: position " + NUM + " rad, velocity " + NUM, out)
    assert jump_y < 1e-9 and jump_yd < 1e-9  # continuous in y and y'
    err = grab(r"^distance to the new goal at t = .*: " + NUM + " rad", out)[-1]
    assert err < 1e-4


def check_perturbation(out: str) -> None:
    (dev,) = grab(r"^largest deviation from the unperturbed swing: " + NUM, out)
    assert dev > 0.1  # the push moved the joint
    (back,) = grab(r"^back within 0.01 rad of it " + NUM + " s after release", out)
    assert 0 < back < 1.5
    err = grab(r"^distance to the goal at t = .*: " + NUM + " rad", out)[-1]
    assert err < 1e-4


def check_inverse_dynamics(out: str) -> None:
    (pd_only,) = grab(r"^pd_only\s+RMS\s+" + NUM + " mm", out)
    (exact,) = grab(r"^exact_model\s+RMS\s+" + NUM + " mm", out)
    (wrong,) = grab(r"^rigid_body_wrong\s+RMS\s+" + NUM + " mm", out)
    learnt = [float(r) for _, r in re.findall(r"^lwppr after\s+" + NUM + r" s\s+RMS\s+" + NUM,
                                              out, re.M)]  # fmt: skip
    assert learnt, out
    assert exact < wrong < pd_only
    assert learnt[-1] < 0.5 * pd_only  # even a short on-line learning beats PD alone
    assert re.search(r"^wrote \S+\.rrd", out, re.M)


def check_inverse_kinematics(out: str) -> None:
    (after_random,) = grab(r"^\(a\) after .*: RMS " + NUM + " mm", out)
    (after_8,) = grab(r"^\(b\) .*: RMS " + NUM + " mm", out)
    assert 0 < after_random < 20 and 0 < after_8 < 20  # a few mm on a 0.2 m x 0.3 m figure-8
    assert re.search(r"^\(c\) from scratch, minute 1: test RMS " + NUM, out, re.M)
    assert re.search(r"^wrote \S+\.rrd", out, re.M)


#: script -> (extra arguments, check of its output). ``{rrd}`` is a path in the run folder.
DEMOS: dict[str, tuple[list[str], Callable[[str], None]]] = {
    "01_one_shot_imitation.py": (["--rerun", "{rrd}"], check_one_shot),
    "02_new_targets.py": ([], check_new_targets),
    "03_new_speeds.py": ([], check_new_speeds),
    "04_goal_change.py": ([], check_goal_change),
    "05_perturbation.py": ([], check_perturbation),
    "inverse_dynamics.py": (["--quick", "--out", "{rrd}"], check_inverse_dynamics),
    "inverse_kinematics.py": (["--quick", "--out", "{rrd}"], check_inverse_kinematics),
}

SCRIPTS = sorted(p.name for p in DEMO_DIR.glob("*.py") if not p.name.startswith("_"))


def test_every_demo_is_checked():
    assert SCRIPTS == sorted(DEMOS), "give every script in demos/ an entry in DEMOS"


@pytest.mark.parametrize("script", SCRIPTS)
def test_demo_prints_its_figure(script, tmp_path):
    if script not in DEMOS:
        pytest.fail(f"demos/{script}: no entry in tests/test_demos.py DEMOS")
    extra, check = DEMOS[script]
    rrd = tmp_path / "out.rrd"
    argv = [sys.executable, str(DEMO_DIR / script), *(a.format(rrd=rrd) for a in extra)]
    env = dict(os.environ)
    env.setdefault("MUJOCO_GL", "egl")
    res = subprocess.run(argv, cwd=tmp_path, env=env, capture_output=True, text=True,
                         timeout=600)  # fmt: skip
    assert res.returncode == 0, f"{script}:\n{res.stdout[-3000:]}\n{res.stderr[-3000:]}"
    check(res.stdout)
    if "{rrd}" in extra:
        assert rrd.is_file() and rrd.stat().st_size > 0
        assert str(rrd) in res.stdout  # it says where it wrote


@pytest.mark.parametrize(
    ("check", "text"),
    [(check_one_shot, "worst joint: r_elbow at 1.500% of its range\nmean over moving joints: 0.2%"),
     (check_new_speeds, "  0.50  2.488  0.00e+00\n  2.00  0.622  3.0e-03\n  3.00 0.415 0"),
     (check_goal_change, "jump at the switch: position 0.00e+00 rad, velocity 2.0e-01 rad/s\n"
                         "distance to the new goal at t = 2.49 s: 1.40e-06 rad")],
)  # fmt: skip
def test_checks_reject_a_wrong_figure(check, text):
    with pytest.raises(AssertionError):
        check(text)
