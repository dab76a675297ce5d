"""The dmp-lwppr command line, driven in-process through cli.main and once end to end."""

from __future__ import annotations

import contextlib
import io
import os
import shutil
import subprocess
import sys
import tempfile
import types
from pathlib import Path

import h5py
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dmp_lwppr import cli
from dmp_lwppr.primitive.dmp import reproduction_errors
from dmp_lwppr.recording.demonstration import Demonstration

SUBCOMMANDS = ("record", "fit", "replay", "info", "view", "demo")


def run(argv, capsys):
    code = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def swing(n: int = 301, duration: float = 1.2) -> tuple[np.ndarray, np.ndarray]:
    """A smooth 3-joint point-to-point swing (minimum-jerk-like), one joint returning."""
    t = np.linspace(0.0, duration, n)
    u = t / duration
    mj = 10 * u**3 - 15 * u**4 + 6 * u**5
    y = np.column_stack(
        [0.2 + 0.8 * mj, -0.5 * mj + 0.1 * np.sin(np.pi * u), 0.3 * np.sin(np.pi * u) ** 2]
    )
    return t, y


def write_csv(path: Path, names=("shoulder", "elbow", "wrist"), time_header="time") -> Path:
    t, y = swing()
    header = ",".join([time_header, *names])
    np.savetxt(path, np.column_stack([t, y]), delimiter=",", header=header, comments="")
    return path


def assert_user_error(code: int, err: str, *names: str) -> None:
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("dmp-lwppr: error: "), err
    assert "Traceback" not in err
    for n in names:
        assert n in lines[0], (n, err)


# ----------------------------------------------------------------------------------------
# help
# ----------------------------------------------------------------------------------------


@pytest.mark.parametrize("sub", SUBCOMMANDS)
def test_help_of_each_subcommand_has_an_example(sub, capsys):
    code, out, _ = run([sub, "--help"], capsys)
    assert code == 0
    assert "Example" in out and f"dmp-lwppr {sub}" in out


def test_top_level_help_and_no_command(capsys):
    code, out, _ = run(["--help"], capsys)
    assert code == 0 and all(s in out for s in SUBCOMMANDS)
    code, _, err = run([], capsys)
    assert code == 2 and "usage" in err


def test_usage_error_is_one_line(capsys):
    code, _, err = run(["record", "--csv", "a.csv"], capsys)
    assert_user_error(code, err, "-o")


# ----------------------------------------------------------------------------------------
# record and info
# ----------------------------------------------------------------------------------------


def test_record_csv_with_selection_trim_resample(tmp_path, capsys):
    src = write_csv(tmp_path / "swing.csv")
    out = tmp_path / "demo.h5"
    code, stdout, err = run(["record", "--csv", src, "-o", out, "--joints", "wrist,shoulder",
                             "--rename", "shoulder=r_shoulder", "--trim", "0.1:1.1",
                             "--resample", "200", "--name", "first"], capsys)  # fmt: skip
    assert code == 0, err
    assert "wrote" in stdout and "2 joint(s)" in stdout
    d = Demonstration.load(out)
    assert d.name == "first" and d.joint_names == ("wrist", "r_shoulder")
    np.testing.assert_allclose(d.t, 0.1 + np.arange(201) / 200.0, atol=1e-12)
    # the spline-resampled positions follow the closed form of the recorded curve
    u = d.t / 1.2
    shoulder = 0.2 + 0.8 * (10 * u**3 - 15 * u**4 + 6 * u**5)
    np.testing.assert_allclose(d.positions[:, 1], shoulder, atol=1e-8)
    assert d.source == "swing.csv"


def test_outputs_get_the_usual_permissions(tmp_path, capsys):
    src = write_csv(tmp_path / "swing.csv")
    old = os.umask(0o027)
    try:
        code, _, err = run(["record", "--csv", src, "-o", tmp_path / "d.h5"], capsys)
    finally:
        os.umask(old)
    assert code == 0, err
    assert (tmp_path / "d.h5").stat().st_mode & 0o777 == 0o640


def test_record_npz_and_h5_and_units(tmp_path, capsys):
    t, y = swing()
    np.savez(tmp_path / "r.npz", t=t, positions=y, joint_names=np.array(["a", "b", "c"]))
    code, _, err = run(["record", "--npz", tmp_path / "r.npz", "-o", tmp_path / "n.h5",
                        "--units", "m"], capsys)  # fmt: skip
    assert code == 0, err
    d = Demonstration.load(tmp_path / "n.h5")
    assert d.units == ("m", "m", "m")
    np.testing.assert_array_equal(d.positions, y)
    # HDF5 input: a demonstration file, re-recorded with a rename
    code, _, err = run(["record", "--h5", tmp_path / "n.h5", "-o", tmp_path / "h.h5",
                        "--rename", "a=x,b=y", "--units", "rad"], capsys)  # fmt: skip
    assert code == 0, err
    h = Demonstration.load(tmp_path / "h.h5")
    assert h.joint_names == ("x", "y", "c") and h.units == ("rad",) * 3
    np.testing.assert_array_equal(h.positions, y)


def test_record_time_column_option(tmp_path, capsys):
    src = write_csv(tmp_path / "s.csv", time_header="stamp")
    code, _, err = run(["record", "--csv", src, "-o", tmp_path / "d.h5"], capsys)
    assert_user_error(code, err, "s.csv", "no time column")
    code, _, err = run(["record", "--csv", src, "-o", tmp_path / "d.h5", "--time-column",
                        "stamp"], capsys)  # fmt: skip
    assert code == 0, err
    assert Demonstration.load(tmp_path / "d.h5").n_samples == 301


def test_record_teacher_absent_is_a_clean_error(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "dmp_lwppr.tennis.teacher", None)
    code, _, err = run(["record", "--teacher", "forehand", "-o", tmp_path / "f.h5"], capsys)
    assert_user_error(code, err, "--teacher forehand", "dmp_lwppr.tennis.teacher")
    assert not (tmp_path / "f.h5").exists()


def test_record_teacher_passes_seed_and_rate(tmp_path, capsys, monkeypatch):
    calls = []

    def forehand_demonstration(seed=0, rate_hz=250):
        calls.append((seed, rate_hz))
        t = np.arange(0, 0.5, 1.0 / rate_hz)
        return Demonstration(t, np.column_stack([t, t**2]), ["a", "b"], source="teacher")

    fake = types.ModuleType("dmp_lwppr.tennis.teacher")
    fake.forehand_demonstration = forehand_demonstration
    monkeypatch.setitem(sys.modules, "dmp_lwppr.tennis.teacher", fake)
    code, _, err = run(["record", "--teacher", "forehand", "--seed", "7", "--rate", "100",
                        "-o", tmp_path / "f.h5"], capsys)  # fmt: skip
    assert code == 0, err
    assert calls == [(7, 100.0)]
    assert Demonstration.load(tmp_path / "f.h5").n_samples == 50


def test_info_demonstration(tmp_path, capsys):
    src = write_csv(tmp_path / "s.csv")
    assert run(["record", "--csv", src, "-o", tmp_path / "d.h5"], capsys)[0] == 0
    code, out, err = run(["info", tmp_path / "d.h5"], capsys)
    assert code == 0, err
    assert "demonstration file, schema version 1" in out
    assert "3 joint(s), 301 samples, 1.2 s at 250 Hz" in out
    for name in ("shoulder", "elbow", "wrist"):
        assert name in out


def test_info_rollout(tmp_path, capsys):
    from dmp_lwppr.primitive.trajectory import Trajectory

    t, y = swing(n=11)
    Trajectory(t=t, y=y, yd=np.gradient(y, t, axis=0), ydd=np.zeros_like(y),
               joint_names=("a", "b", "c"), goal=y[-1], start=y[0], speed=2.0,
               tau=0.6).save(tmp_path / "r.h5")  # fmt: skip
    code, out, err = run(["info", tmp_path / "r.h5"], capsys)
    assert code == 0, err
    assert "rollout file" in out and "11 samples" in out and "speed 2" in out


# ----------------------------------------------------------------------------------------
# user errors: exit 2, one line, nothing written, input unchanged
# ----------------------------------------------------------------------------------------


def _demo_file(tmp: Path) -> Path:
    src = write_csv(tmp / "s.csv")
    cli.main(["record", "--csv", str(src), "-o", str(tmp / "demo.h5")])
    return tmp / "demo.h5"


def _setup_error(case: str, tmp: Path) -> tuple[list, Path, Path | None, str]:
    """(argv, output that must not appear, input that must stay unchanged, text in message)."""
    out = tmp / "out.h5"
    if case == "missing file":
        return ["record", "--csv", tmp / "nope.csv", "-o", out], out, None, "nope.csv"
    if case == "not hdf5":
        p = write_csv(tmp / "text.h5")
        return ["record", "--h5", p, "-o", out], out, p, "not an HDF5 file"
    if case == "truncated":
        demo = _demo_file(tmp)
        p = tmp / "cut.h5"
        p.write_bytes(demo.read_bytes()[:1500])
        return ["record", "--h5", p, "-o", out], out, p, "cut.h5"
    if case == "wrong schema":
        demo = _demo_file(tmp)
        with h5py.File(demo, "r+") as f:
            f.attrs["schema_version"] = 7
        return ["record", "--h5", demo, "-o", out], out, demo, "schema_version 7"
    if case == "wrong kind for info":
        p = tmp / "foreign.h5"
        with h5py.File(p, "w") as f:
            f["x"] = [1.0]
        return ["info", p], out, p, "attribute 'format'"
    if case == "unknown joint":
        demo = _demo_file(tmp)
        return ["record", "--h5", demo, "-o", out, "--joints", "knee"], out, demo, "'knee'"
    if case == "nan in data":
        p = tmp / "nan.csv"
        p.write_text("t,a\n0,1\n0.1,nan\n0.2,3\n")
        return ["record", "--csv", p, "-o", out], out, p, "non-finite"
    if case == "time not increasing":
        p = tmp / "time.csv"
        p.write_text("t,a\n0,1\n0.1,2\n0.1,3\n")
        return ["record", "--csv", p, "-o", out], out, p, "not strictly increasing at index 2"
    if case == "output is input":
        demo = _demo_file(tmp)
        return ["record", "--h5", demo, "-o", demo], None, demo, "overwrite the input"
    if case == "output is input via another path":
        demo = _demo_file(tmp)
        other = tmp / "sub" / ".." / demo.name
        (tmp / "sub").mkdir()
        return ["record", "--h5", demo, "-o", other], None, demo, "overwrite the input"
    if case == "bad NAME=VALUE":
        demo = _demo_file(tmp)
        return ["record", "--h5", demo, "-o", out, "--rename", "a"], out, demo, "NAME=VALUE"
    if case == "bad trim":
        demo = _demo_file(tmp)
        return ["record", "--h5", demo, "-o", out, "--trim", "5:9"], out, demo, "keeps 0 sample"
    if case == "output folder missing":
        demo = _demo_file(tmp)
        return (
            ["record", "--h5", demo, "-o", tmp / "no" / "o.h5"],
            tmp / "no",
            demo,
            "does not exist",
        )
    raise AssertionError(case)


ERROR_CASES = [
    "missing file",
    "not hdf5",
    "truncated",
    "wrong schema",
    "wrong kind for info",
    "unknown joint",
    "nan in data",
    "time not increasing",
    "output is input",
    "output is input via another path",
    "bad NAME=VALUE",
    "bad trim",
    "output folder missing",
]


@pytest.mark.parametrize("case", ERROR_CASES)
def test_user_errors(case, tmp_path, capsys):
    argv, out, inp, text = _setup_error(case, tmp_path)
    capsys.readouterr()
    before = inp.read_bytes() if inp is not None else None
    listing = sorted(os.listdir(tmp_path))
    code, stdout, err = run(argv, capsys)
    assert_user_error(code, err, text)
    if out is not None:
        assert not out.exists()
    if inp is not None:
        assert inp.read_bytes() == before
    assert sorted(os.listdir(tmp_path)) == listing  # no staged leftovers
    assert stdout == ""


# ----------------------------------------------------------------------------------------
# the installed console script
# ----------------------------------------------------------------------------------------


def _script() -> list[str]:
    exe = shutil.which("dmp-lwppr")
    return [exe] if exe else [sys.executable, "-m", "dmp_lwppr.cli"]


def test_console_script_help_is_fast_and_light():
    code = ("import sys, dmp_lwppr.cli as c; c.build_parser().format_help(); "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in "
            "('mujoco', 'rerun', 'numba', 'scipy', 'h5py')))")  # fmt: skip
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert res.stdout.strip() == "[]"
    res = subprocess.run([*_script(), "--help"], capture_output=True, text=True)
    assert res.returncode == 0 and "record" in res.stdout


def test_console_script_user_error(tmp_path):
    res = subprocess.run([*_script(), "info", str(tmp_path / "missing.h5")], capture_output=True,
                         text=True)  # fmt: skip
    assert res.returncode == 2
    assert res.stderr.strip() == f"dmp-lwppr: error: {tmp_path / 'missing.h5'}: no such file"


# ----------------------------------------------------------------------------------------
# view and demo: wired to dmp_lwppr.viz / dmp_lwppr.tennis.showcase
# ----------------------------------------------------------------------------------------


def _fake_module(monkeypatch, name: str, **functions) -> None:
    mod = types.ModuleType(f"dmp_lwppr.{name}")
    for key, fn in functions.items():
        setattr(mod, key, fn)
    monkeypatch.setitem(sys.modules, f"dmp_lwppr.{name}", mod)


def test_view_writes_the_rrd_through_viz(tmp_path, capsys, monkeypatch):
    demo = _demo_file(tmp_path)
    calls = []

    def view_file(in_h5, out_rrd=None, spawn=False):
        calls.append((Path(in_h5), spawn))
        Path(out_rrd).write_bytes(b"RRD")
        return Path(out_rrd)

    _fake_module(monkeypatch, "viz", view_file=view_file)
    code, out, err = run(["view", demo, "--rrd", tmp_path / "v.rrd"], capsys)
    assert code == 0, err
    assert calls == [(demo, False)]
    assert (tmp_path / "v.rrd").read_bytes() == b"RRD"
    assert not [p for p in os.listdir(tmp_path) if "partial" in p]


def test_demo_absent_showcase_is_a_clean_error(tmp_path, capsys, monkeypatch):
    # viz is imported normally (rerun is a dependency); the showcase needs MuJoCo
    monkeypatch.setitem(sys.modules, "dmp_lwppr.tennis.showcase", None)
    code, _, err = run(["demo", "--out", tmp_path / "show"], capsys)
    assert_user_error(code, err, "dmp_lwppr.tennis.showcase is not available")


def test_demo_calls_showcase_run(tmp_path, capsys, monkeypatch):
    calls = []
    _fake_module(
        monkeypatch,
        "tennis.showcase",
        run=lambda out_dir, n_balls: calls.append((out_dir, n_balls)),
    )
    code, _, err = run(["demo", "--out", tmp_path / "show", "--balls", "4"], capsys)
    assert code == 0, err
    assert calls == [(tmp_path / "show", 4)]

    def full_run(out_dir="out", *, n_balls=8, seed=0, demo_file=None, progress=None):
        progress("a stage")  # the CLI's progress: silent when stderr is not a terminal
        calls.append((seed, demo_file))
        return {"hits": n_balls}

    _fake_module(monkeypatch, "tennis.showcase", run=full_run)
    # without format_summary the summary is printed as JSON
    demo = _demo_file(tmp_path)
    code, out, err = run(["demo", "--out", tmp_path / "show", "--balls", "2", "--seed", "5",
                          "--demo", demo], capsys)  # fmt: skip
    assert code == 0, err
    assert err == "" and calls[-1] == (5, demo) and '"hits": 2' in out
    code, _, err = run(["demo", "--out", tmp_path / "show", "--balls", "0"], capsys)
    assert_user_error(code, err, "--balls 0 must be at least 1")
    # with it, its table
    _fake_module(monkeypatch, "tennis.showcase", run=full_run,
                 format_summary=lambda summary: f"table of {summary['hits']} hits")  # fmt: skip
    code, out, err = run(["demo", "--out", tmp_path / "show", "--balls", "3"], capsys)
    assert code == 0, err
    assert out.splitlines()[0] == "table of 3 hits"


def test_demo_passes_target_and_rehearsals(tmp_path, capsys, monkeypatch):
    calls = []

    def aimed_run(out_dir="out", *, n_balls=8, target=None, rehearsals=2, progress=None):
        calls.append((target, rehearsals))
        return {"hits": n_balls}

    _fake_module(monkeypatch, "tennis.showcase", run=aimed_run)
    out = tmp_path / "show"
    assert run(["demo", "--out", out, "--balls", "1"], capsys)[0] == 0
    assert calls[-1] == (None, 2)  # the showcase's own default target
    code, _, err = run(["demo", "--out", out, "--target", "6,-2", "--rehearsals", "0"], capsys)
    assert code == 0, err
    assert calls[-1] == ((6.0, -2.0), 0)
    for bad, says in [("1,2,3", "expected X,Y"), ("abc", "expected X,Y"),
                      ("20,0", "outside the opponent's singles court"),
                      ("8,nan", "finite")]:  # fmt: skip
        code, _, err = run(["demo", "--out", out, "--target", bad], capsys)
        assert_user_error(code, err, "--target", says)
    code, _, err = run(["demo", "--out", out, "--rehearsals", "-1"], capsys)
    assert_user_error(code, err, "--rehearsals -1 must be at least 0")
    assert len(calls) == 2


# ----------------------------------------------------------------------------------------
# fit and replay
# ----------------------------------------------------------------------------------------


class _KnownRollout:
    """Stands in for a primitive whose rollout is a known closed form."""

    def __init__(self, offset):
        self.offset = np.asarray(offset, dtype=float)

    def rollout(self, duration=None, dt=None, **_):
        from dmp_lwppr.primitive.trajectory import Trajectory

        t = np.arange(int(np.floor(duration / dt + 1e-9)) + 1) * dt
        y = np.column_stack([np.sin(t), t]) + self.offset
        return Trajectory(t=t, y=y, yd=y, ydd=y, joint_names=("a", "b"))


def test_reproduction_errors_against_closed_form():
    t = 2.0 + np.linspace(0.0, 1.0, 101)  # the demonstration's clock need not start at 0
    demo = np.column_stack([np.sin(t - 2.0), t - 2.0])
    rms, rel = reproduction_errors(_KnownRollout([0.03, -0.2]), t, demo)
    np.testing.assert_allclose(rms, [0.03, 0.2], rtol=1e-9)
    np.testing.assert_allclose(rel, [0.03 / np.sin(1.0), 0.2 / 1.0], rtol=1e-9)
    flat = demo.copy()
    flat[:, 1] = 0.0
    _, rel = reproduction_errors(_KnownRollout([0.0, 0.0]), t, flat)
    assert np.isnan(rel[1])


@pytest.fixture(scope="module")
def fitted(tmp_path_factory):
    """A demonstration file and the primitive fitted to it by ``dmp-lwppr fit``."""
    tmp = tmp_path_factory.mktemp("fit")
    src = write_csv(tmp / "s.csv")
    assert cli.main(["record", "--csv", str(src), "-o", str(tmp / "demo.h5"),
                     "--resample", "100"]) == 0  # fmt: skip
    assert cli.main(["fit", str(tmp / "demo.h5"), "-o", str(tmp / "prim.h5"),
                     "--policy", "wrist=fixed", "--w-gen", "0.2"]) == 0  # fmt: skip
    return tmp


def test_fit_writes_primitive_and_prints_the_error_table(fitted, capsys):
    from dmp_lwppr.primitive.dmp import Primitive

    out = fitted / "again.h5"
    code, stdout, err = run(["fit", fitted / "demo.h5", "-o", out, "--policy", "wrist=fixed",
                             "--w-gen", "0.2"], capsys)  # fmt: skip
    assert code == 0, err
    assert err == ""  # progress only on a terminal
    prim = Primitive.load(out)
    demo = Demonstration.load(fitted / "demo.h5")
    assert prim.joint_names == demo.joint_names
    assert tuple(prim.policies)[2] == "fixed"
    assert all(r.get_params()["w_gen"] == 0.2 for r in prim.regressors)
    rms, rel = reproduction_errors(prim, demo.t, demo.positions)
    lines = stdout.splitlines()
    for j, name in enumerate(demo.joint_names):
        row = next(line for line in lines if line.split()[:1] == [name])
        assert f"{rms[j]:.3g}" in row and f"{100 * rel[j]:.3f}%" in row


def test_fit_options_reach_the_primitive(fitted, capsys):
    from dmp_lwppr.primitive.dmp import Primitive

    out = fitted / "opts.h5"
    code, _, err = run(["fit", fitted / "demo.h5", "-o", out, "--joints", "elbow,shoulder",
                        "--a-y", "2", "--b-z", "5", "--b", "8", "--amplitude-threshold", "0.1",
                        "--rf-width", "fixed", "--init-d", "30"], capsys)  # fmt: skip
    assert code == 0, err
    prim = Primitive.load(out)
    assert prim.joint_names == ("elbow", "shoulder")
    assert prim.params["a_y"] == 2.0 and prim.params["b_z"] == 5.0 and prim.params["b"] == 8.0
    assert prim.params["a_z"] == pytest.approx(4 * 2.0 * 5.0)  # critical damping default
    assert prim.params["amplitude_threshold"] == 0.1
    assert prim.regressors[0].get_params()["init_D"] == 30.0


def test_every_constant_has_a_fit_flag_that_reaches_the_primitive(fitted, capsys):
    # the flags come from the one list of constants: the four that had none before, and
    # "none" for the constants that may be None; the file equals the library's fit
    from dmp_lwppr.primitive.constants import CONSTANTS
    from dmp_lwppr.primitive.dmp import Primitive

    help_text = cli.build_parser()._subparsers._group_actions[0].choices["fit"].format_help()
    assert all(c.flag in help_text for c in CONSTANTS)
    out = fitted / "flags.h5"
    code, _, err = run(["fit", fitted / "demo.h5", "-o", out, "--ends", "free", "--phase-input",
                        "s", "--rf-density", "none", "--time-scale", "none", "--bandwidth",
                        "0.005", "--opposite-goal", "raise"], capsys)  # fmt: skip
    assert code == 0, err
    prim = Primitive.load(out)
    want = {"ends": "free", "phase_input": "s", "rf_density": None, "time_scale": None,
            "bandwidth": 0.005, "opposite_goal": "raise"}  # fmt: skip
    assert {k: prim.params[k] for k in want} == want
    demo = Demonstration.load(fitted / "demo.h5")
    lib = Primitive.fit(demo.t, demo.positions, joint_names=demo.joint_names, **want)
    np.testing.assert_array_equal(prim.rollout().y, lib.rollout().y)
    code, _, err = run(["fit", fitted / "demo.h5", "-o", fitted / "bad.h5", "--rf-density",
                        "0.3", "--phase-input", "s"], capsys)  # fmt: skip
    assert_user_error(code, err, "demo.h5", "rf_density: needs phase_input='time'")
    assert not (fitted / "bad.h5").exists()


def test_replay_matches_the_library_rollout(fitted, capsys):
    from dmp_lwppr.primitive.dmp import Primitive
    from dmp_lwppr.primitive.trajectory import Trajectory

    out, csv = fitted / "roll.h5", fitted / "roll.csv"
    code, stdout, err = run(["replay", fitted / "prim.h5", "--goal", "shoulder=1.3",
                             "--start", "elbow=0.05", "--speed", "1.5", "--dt", "0.005",
                             "-o", out, "--csv", csv], capsys)  # fmt: skip
    assert code == 0, err
    got = Trajectory.load(out)
    ref = Primitive.load(fitted / "prim.h5").rollout(
        goal={"shoulder": 1.3}, start={"elbow": 0.05}, speed=1.5, dt=0.005
    )
    np.testing.assert_array_equal(got.t, ref.t)
    np.testing.assert_array_equal(got.y, ref.y)
    assert got.speed == 1.5 and got.goal[0] == 1.3 and got.start[1] == 0.05
    # the CSV is readable by `record` and holds the same positions
    assert run(["record", "--csv", csv, "-o", fitted / "back.h5"], capsys)[0] == 0
    back = Demonstration.load(fitted / "back.h5")
    np.testing.assert_array_equal(back.positions, ref.y)
    np.testing.assert_array_equal(back.t, ref.t)
    code, out_info, _ = run(["info", fitted / "prim.h5"], capsys)
    assert code == 0 and "primitive file" in out_info
    assert "fixed" in out_info and "proportional" in out_info


def test_replay_outputs_rerun_and_frames_together(fitted, capsys, monkeypatch):
    calls = {}

    def write_recording(out_rrd, *, demonstration=None, primitive=None, rollouts=None,
                        scene=None):  # fmt: skip
        calls["rrd"] = sorted(rollouts)
        Path(out_rrd).write_bytes(b"rrd")
        return Path(out_rrd)

    def render_frames(traj, out_dir):
        calls["frames"] = len(traj)
        (Path(out_dir) / "frame_0000.png").write_bytes(b"png")

    _fake_module(monkeypatch, "viz", write_recording=write_recording)
    _fake_module(
        monkeypatch, "sim.humanoid", render_frames=render_frames, load_humanoid=lambda: None
    )
    _fake_module(monkeypatch, "sim.model", joint_names=lambda model: ())  # not the humanoid's
    out = fitted / "rf"
    out.mkdir()
    code, _, err = run(["replay", fitted / "prim.h5", "-o", out / "r.h5", "--rerun",
                        out / "r.rrd", "--frames", out / "frames"], capsys)  # fmt: skip
    assert code == 0, err
    assert calls["rrd"] == ["replay"] and calls["frames"] > 10
    assert sorted(os.listdir(out)) == ["frames", "r.h5", "r.rrd"]
    assert sorted(os.listdir(out / "frames")) == [".dmp_lwppr-output", "frame_0000.png"]


def test_forehand_replay_recording_holds_the_humanoid_scene(tmp_path, capsys):
    # joints of the shipped humanoid: --rerun also simulates it and logs the 3-D scene
    from rerun.chunk import RrdReader

    from dmp_lwppr.primitive.dmp import Primitive
    from dmp_lwppr.tennis.showcase import demo_path

    demo = Demonstration.load(demo_path())
    Primitive.fit(demo.t, demo.positions, joint_names=demo.joint_names).save(tmp_path / "p.h5")
    code, _, err = run(["replay", tmp_path / "p.h5", "-o", tmp_path / "r.h5", "--rerun",
                        tmp_path / "r.rrd", "--goal", "torso_rot=0.8"], capsys)  # fmt: skip
    assert code == 0, err
    paths = {chunk.entity_path for chunk in RrdReader(tmp_path / "r.rrd").stream()}
    world = {p for p in paths if p.startswith("/world/replay")}
    assert world, sorted(paths)[:20]
    assert any(p.startswith("/joints/torso_rot") for p in paths)


def test_a_failing_extra_output_leaves_nothing(fitted, capsys, monkeypatch):
    def write_recording(out_rrd, **_):
        Path(out_rrd).write_bytes(b"half")
        raise ValueError("rerun: cannot log this")

    _fake_module(monkeypatch, "viz", write_recording=write_recording)
    out = fitted / "fail"
    out.mkdir()
    code, _, err = run(["replay", fitted / "prim.h5", "-o", out / "r.h5", "--csv",
                        out / "r.csv", "--rerun", out / "r.rrd"], capsys)  # fmt: skip
    assert_user_error(code, err, "r.rrd", "cannot log this")
    assert os.listdir(out) == []


@pytest.mark.parametrize(
    ("argv", "text"),
    [
        (["replay", "{prim}", "-o", "{tmp}/o.h5", "--goal", "shoulder"], "is not NAME=VALUE"),
        (["replay", "{prim}", "-o", "{tmp}/o.h5", "--goal", "knee=1"], "unknown joint 'knee'"),
        (
            ["replay", "{prim}", "-o", "{tmp}/o.h5", "--start", "elbow=abc"],
            "'abc' is not a number",
        ),
        (["replay", "{prim}", "-o", "{tmp}/o.h5", "--goal", "elbow=nan"], "is not finite"),
        (["replay", "{prim}", "-o", "{prim}"], "overwrite the input"),
        (["replay", "{demo}", "-o", "{tmp}/o.h5"], "expected a 'primitive'"),
        (["replay", "{prim}", "-o", "{tmp}/o.h5", "--csv", "{tmp}/o.h5"], "two outputs"),
        (["fit", "{demo}", "-o", "{tmp}/o.h5", "--policy", "knee=fixed"], "unknown joint 'knee'"),
        (["fit", "{demo}", "-o", "{tmp}/o.h5", "--policy", "elbow=bent"], "'proportional' or"),
        (["fit", "{demo}", "-o", "{tmp}/o.h5", "--joints", "knee"], "'knee'"),
        (["fit", "{demo}", "-o", "{tmp}/o.h5", "--b", "-1"], "b: must be a positive"),
        (["fit", "{prim}", "-o", "{tmp}/o.h5"], "expected a 'demonstration'"),
        (["fit", "{demo}", "-o", "{demo}"], "overwrite the input"),
        (["info", "{tmp}/cut.h5"], "cut.h5"),
    ],
)
def test_fit_and_replay_user_errors(fitted, tmp_path, capsys, argv, text):
    prim, demo = fitted / "prim.h5", fitted / "demo.h5"
    (tmp_path / "cut.h5").write_bytes(prim.read_bytes()[:4000])
    before = {p: p.read_bytes() for p in (prim, demo)}
    argv = [a.format(prim=prim, demo=demo, tmp=tmp_path) for a in argv]
    listing = sorted(os.listdir(tmp_path))
    code, stdout, err = run(argv, capsys)
    assert_user_error(code, err, text)
    assert stdout == ""
    assert sorted(os.listdir(tmp_path)) == listing
    assert {p: p.read_bytes() for p in (prim, demo)} == before


def test_end_to_end_through_the_console_script(tmp_path):
    src = write_csv(tmp_path / "swing.csv")

    def sh(*argv):
        res = subprocess.run([*_script(), *map(str, argv)], capture_output=True, text=True,
                             cwd=tmp_path)  # fmt: skip
        assert res.returncode == 0, res.stderr
        assert res.stderr == ""
        return res.stdout

    sh("record", "--csv", src, "-o", "demo.h5", "--resample", "100")
    table = sh("fit", "demo.h5", "-o", "prim.h5")
    assert "RMS / range" in table and "shoulder" in table
    sh("replay", "prim.h5", "--goal", "shoulder=1.1", "-o", "roll.h5", "--csv", "roll.csv")
    info = sh("info", "roll.h5")
    assert "rollout file, schema version 1" in info and "1.1" in info
    from dmp_lwppr.primitive.trajectory import Trajectory

    roll = Trajectory.load(tmp_path / "roll.h5")
    assert roll.goal[0] == 1.1 and roll.joint_names == ("shoulder", "elbow", "wrist")


# ----------------------------------------------------------------------------------------
# info on corrupted files of every kind (property-based)
# ----------------------------------------------------------------------------------------

_KINDS = ("demo.h5", "prim.h5", "roll.h5", "model.h5")


@pytest.fixture(scope="module")
def every_kind(fitted):
    from dmp_lwppr.primitive.dmp import Primitive

    prim = Primitive.load(fitted / "prim.h5")
    prim.rollout().save(fitted / "roll.h5")
    prim.regressors[0].save(fitted / "model.h5")
    return {name: (fitted / name).read_bytes() for name in _KINDS}


def _required_datasets(data: bytes) -> list[str]:
    """Datasets of a valid file whose removal must make it invalid (optional ones left out)."""
    out: list[str] = []
    with h5py.File(io.BytesIO(data), "r") as f:
        f.visititems(lambda n, o: out.append(n) if isinstance(o, h5py.Dataset) else None)
    optional = ("velocities", "goal", "start", "states/", "amplitude")
    return [
        n for n in out if not any(n == o or n.startswith(o) or n.endswith(o) for o in optional)
    ]


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(kind=st.sampled_from(_KINDS), fraction=st.floats(0.0, 0.999), pick=st.integers(0, 10**6))
def test_info_on_corrupted_files_is_one_line(every_kind, kind, fraction, pick):
    data = every_kind[kind]
    with tempfile.TemporaryDirectory() as tmp:
        cut = Path(tmp) / f"cut_{kind}"
        cut.write_bytes(data[: int(fraction * len(data))])
        gone = Path(tmp) / f"gone_{kind}"
        gone.write_bytes(data)
        required = _required_datasets(data)
        with h5py.File(gone, "r+") as f:
            del f[required[pick % len(required)]]
        for path in (cut, gone):
            err = io.StringIO()
            with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
                code = cli.main(["info", str(path)])
            assert code == 2, (path.name, required[pick % len(required)])
            assert_user_error(code, err.getvalue(), path.name)


def test_round_trip_of_every_format(fitted, tmp_path):
    """primitive, rollout and lwppr files written and read back give identical objects."""
    from dmp_lwppr.lwppr.regressor import LWPPR
    from dmp_lwppr.primitive.dmp import Primitive
    from dmp_lwppr.primitive.trajectory import Trajectory

    demo = Demonstration.load(fitted / "demo.h5")
    fresh = Primitive.fit(demo.t, demo.positions, joint_names=list(demo.joint_names),
                          policies={"wrist": "fixed"}, regressor={"w_gen": 0.2})  # fmt: skip
    loaded = Primitive.load(fitted / "prim.h5")  # written by `dmp-lwppr fit` (fixture)
    assert loaded.joint_names == fresh.joint_names and loaded.policies == fresh.policies
    np.testing.assert_array_equal(loaded.y0, fresh.y0)
    np.testing.assert_array_equal(loaded.goal, fresh.goal)
    a, b = fresh.rollout(goal={"elbow": 0.0}), loaded.rollout(goal={"elbow": 0.0})
    np.testing.assert_array_equal(a.y, b.y)

    a.save(tmp_path / "r.h5")
    back = Trajectory.load(tmp_path / "r.h5")
    for name in ("t", "y", "yd", "ydd", "goal", "start"):
        np.testing.assert_array_equal(getattr(back, name), getattr(a, name))
    assert back.states.keys() == a.states.keys()
    for key in a.states:
        np.testing.assert_array_equal(back.states[key], a.states[key])
    assert (back.speed, back.tau) == (a.speed, a.tau)

    model = loaded.regressors[0]
    model.save(tmp_path / "m.h5")
    again = LWPPR.load(tmp_path / "m.h5")
    s = np.linspace(0.0, 0.9, 50)[:, None]
    v = np.linspace(-1.0, 1.0, 50)[:, None]
    np.testing.assert_array_equal(again.predict(s, U=v), model.predict(s, U=v))


def test_record_append_builds_a_file_of_several(tmp_path, capsys):
    from dmp_lwppr.recording.demonstration import load_demonstrations

    src = write_csv(tmp_path / "s.csv")
    out = tmp_path / "many.h5"
    assert run(["record", "--csv", src, "-o", out, "--name", "one"], capsys)[0] == 0
    code, stdout, err = run(["record", "--csv", src, "-o", out, "--name", "two", "--append",
                             "--joints", "elbow"], capsys)  # fmt: skip
    assert code == 0, err
    assert "after 1 already there" in stdout
    demos = load_demonstrations(out)
    assert [d.name for d in demos] == ["one", "two"]
    assert demos[1].joint_names == ("elbow",)
    before = out.read_bytes()
    code, _, err = run(["record", "--csv", src, "-o", out, "--name", "two", "--append"], capsys)
    assert_user_error(code, err, "many.h5", "already holds a demonstration named 'two'")
    assert out.read_bytes() == before
    # fit needs to know which one
    code, _, err = run(["fit", out, "-o", tmp_path / "p.h5"], capsys)
    assert_user_error(code, err, "holds 2 demonstrations (one, two)")
    assert not (tmp_path / "p.h5").exists()


def test_headless_rendering_defaults_to_egl(monkeypatch):
    for var in ("MUJOCO_GL", "DISPLAY", "WAYLAND_DISPLAY"):
        monkeypatch.delenv(var, raising=False)
    cli._headless_rendering()
    assert os.environ["MUJOCO_GL"] == "egl"
    monkeypatch.delenv("MUJOCO_GL")
    monkeypatch.setenv("DISPLAY", ":0")
    cli._headless_rendering()
    assert "MUJOCO_GL" not in os.environ
    monkeypatch.setenv("MUJOCO_GL", "osmesa")
    cli._headless_rendering()
    assert os.environ["MUJOCO_GL"] == "osmesa"
