"""No lost data, bounded work, one-line errors (issue 15, items 2 and 4-11, 14)."""

from __future__ import annotations

import os
import signal
import stat
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

from dmp_lwppr import Demonstration, Primitive
from dmp_lwppr.cli import main
from dmp_lwppr.recording import _files

ROOT = Path(__file__).resolve().parents[1]


def run(argv, capsys):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def one_line_error(code: int, err: str) -> str:
    lines = err.strip().splitlines()
    assert code == 2, err
    assert len(lines) == 1 and lines[0].startswith("dmp-lwppr: error: "), err
    return lines[0]


def _demo(n: int = 101) -> Demonstration:
    t = np.linspace(0.0, 1.0, n)
    return Demonstration(t, np.column_stack([np.sin(2 * t), 0.5 * t**2]), ["a", "b"])


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("integrity")
    demo = _demo()
    demo.save(d / "demo.h5")
    prim = Primitive.fit(demo.t, demo.positions, joint_names=list(demo.joint_names))
    prim.save(d / "prim.h5")
    (d / "demo.csv").write_text("t,a\n0,0\n0.5,1\n1,0.5\n")
    return {"demo": d / "demo.h5", "prim": d / "prim.h5", "csv": d / "demo.csv"}


def _edit_constant(src: Path, dst: Path, name: str, value: float) -> Path:
    dst.write_bytes(src.read_bytes())
    with h5py.File(dst, "r+") as f:
        f["constants"].attrs[name] = value
    return dst


def _listing(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


# ---- item 2: outputs onto devices and FIFOs -------------------------------------------


@pytest.mark.parametrize("special", ["fifo", "chardev"])
def test_output_onto_a_device_or_fifo_is_refused(files, tmp_path, capsys, special):
    node = tmp_path / "n"
    if special == "fifo":
        os.mkfifo(node)
    else:
        try:
            os.mknod(node, stat.S_IFCHR | 0o666, os.makedev(1, 3))  # like /dev/null
        except PermissionError:
            pytest.skip("mknod needs privileges")
    code, _, err = run(["record", "--h5", files["demo"], "-o", node], capsys)
    assert "refusing to replace it" in one_line_error(code, err)
    mode = os.stat(node).st_mode
    assert stat.S_ISFIFO(mode) if special == "fifo" else stat.S_ISCHR(mode)
    assert _listing(tmp_path) == ["n"]
    with pytest.raises(ValueError, match="refusing"):  # the Python API too
        _demo().save(node)


# ---- item 4: hangs ---------------------------------------------------------------------


@pytest.mark.parametrize(
    "args",
    [["--max-step-file", "1e-12"], ["--duration", "1e9", "--dt", "1e8"], ["--dt", "1e-9"],
     ["--duration", "100", "--dt", "1e-5"], ["--speed", "1e308"], ["--dt", "1e308"],
     ["--duration", "1e308"], ["--goal", "a=1e308"], ["--start", "a=1e308"],
     ["--a_z-file", "1e300"], ["--goal", ",,,"]],
)  # fmt: skip
def test_replay_refuses_unbounded_or_overflowing_work(files, tmp_path, capsys, args):
    prim = files["prim"]
    if args[0] == "--max-step-file":
        prim = _edit_constant(prim, tmp_path / "p.h5", "max_step", float(args[1]))
        args = []
    elif args[0] == "--a_z-file":
        prim = _edit_constant(prim, tmp_path / "p.h5", "a_z", float(args[1]))
        args = []
    t0 = time.perf_counter()
    code, out, err = run(["replay", prim, "-o", tmp_path / "r.h5", *args], capsys)
    one_line_error(code, err)
    # (unbounded, these ran for hours or took tens of GB; 30 s leaves room for numba's
    # first compilation of the rollout kernel on a fresh install)
    assert time.perf_counter() - t0 < 30
    assert not out and not (tmp_path / "r.h5").exists()


def test_python_api_bounds_the_work(files):
    prim = Primitive.load(files["prim"])
    with pytest.raises(ValueError, match="substeps"):
        prim.start().step(1e9)
    with pytest.raises(ValueError, match="speed"):
        prim.rollout(speed=1e300)
    with pytest.raises(ValueError, match="above the limit"):
        prim.rollout(duration=100, dt=1e-7)
    demo = Demonstration.load(files["demo"])
    with pytest.raises(ValueError, match="above the limit"):
        demo.resample(1e9)
    with pytest.raises(ValueError, match="substeps"):
        Primitive.fit(demo.t, demo.positions, joint_names=["a", "b"], max_step=1e-9)


def test_fit_refuses_a_huge_bandwidth_and_view_huge_times(files, tmp_path, capsys):
    code, _, err = run(["fit", files["demo"], "-o", tmp_path / "p.h5", "--bandwidth", "1e308"],
                       capsys)  # fmt: skip
    one_line_error(code, err)
    roll = tmp_path / "r.h5"
    Primitive.load(files["prim"]).rollout().save(roll)
    with h5py.File(roll, "r+") as f:
        t = f["t"][()]
        del f["t"]
        f["t"] = t * 1e11
    code, _, err = run(["view", roll, "--rrd", tmp_path / "v.rrd"], capsys)
    assert "9.2e+09" in one_line_error(code, err)
    assert not (tmp_path / "v.rrd").exists()
    with pytest.raises(ValueError, match="beyond"):
        Demonstration([0.0, 1e10, 2e10], [0.0, 1.0, 2.0], ["a"])


def test_many_metadata_attributes_are_refused_fast(tmp_path, capsys):
    with pytest.raises(ValueError, match="more than the 1000"):
        Demonstration([0.0, 1.0], [0.0, 1.0], ["a"], metadata={f"k{i}": i for i in range(1001)})
    plain = tmp_path / "plain.h5"
    with h5py.File(plain, "w") as f:
        f["t"] = np.linspace(0, 1, 11)
        f["positions"] = np.zeros((11, 1))
        for i in range(1500):
            f.attrs[f"k{i}"] = i
    t0 = time.perf_counter()
    code, _, err = run(["record", "--h5", plain, "-o", tmp_path / "d.h5"], capsys)
    assert "1500 attributes" in one_line_error(code, err)
    assert time.perf_counter() - t0 < 5


# ---- item 5: concurrent appends ---------------------------------------------------------


def test_a_concurrent_append_is_refused_not_lost(files, tmp_path, capsys, monkeypatch):
    """The second ``record --append`` runs while the first holds the file (between its
    read and its commit): it must fail, not write a file the first then overwrites."""
    from dmp_lwppr.recording import demonstration as recording

    out = tmp_path / "all.h5"
    _demo().with_name("first").save(out)
    monkeypatch.setenv("DMP_LWPPR_LOCK_TIMEOUT", "0.2")
    real_save = recording.save_demonstrations
    inner: list[int] = []

    def save_while_another_appends(path, demos):
        if not inner:
            inner.append(main(["record", "--csv", str(files["csv"]), "--name", "third",
                               "--append", "-o", str(out)]))  # fmt: skip
        real_save(path, demos)

    monkeypatch.setattr(recording, "save_demonstrations", save_while_another_appends)
    code = main(["record", "--csv", str(files["csv"]), "--name", "second", "--append",
                 "-o", str(out)])  # fmt: skip
    err = capsys.readouterr().err
    names = [d.name for d in recording.load_demonstrations(out)]
    assert code == 0
    # the inner append either waited and kept its demonstration, or was refused clearly
    assert names == ["first", "second", "third"] or (
        inner == [2] and "another process is writing it" in err and names == ["first", "second"]
    ), (names, inner, err)


def test_concurrent_appends_in_processes_keep_every_demonstration(files, tmp_path):
    out = tmp_path / "all.h5"
    env = dict(os.environ, MUJOCO_GL="egl", OMP_NUM_THREADS="1")
    procs = [
        subprocess.Popen(
            [sys.executable, "-m", "dmp_lwppr.cli", "record", "--csv", str(files["csv"]),
             "--name", f"d{i}", "--append", "-o", str(out)],
            env=env, stderr=subprocess.PIPE, text=True, cwd=tmp_path,
        )
        for i in range(4)
    ]  # fmt: skip
    for p in procs:
        assert p.wait(timeout=120) == 0, p.stderr.read()
    from dmp_lwppr.recording.demonstration import load_demonstrations

    assert sorted(d.name for d in load_demonstrations(out)) == ["d0", "d1", "d2", "d3"]


# ---- item 6: demo overwriting its own input -------------------------------------------


def test_demo_refuses_to_overwrite_its_input(tmp_path, capsys):
    from dmp_lwppr.tennis import showcase

    src = tmp_path / "primitive.h5"
    src.write_bytes(showcase.demo_path().read_bytes())
    before = src.read_bytes()
    code, _, err = run(["demo", "--demo", src, "--out", tmp_path, "--balls", "1"], capsys)
    assert "would overwrite the input" in one_line_error(code, err)
    assert src.read_bytes() == before
    assert _listing(tmp_path) == ["primitive.h5"]


# ---- item 7: a full disk -------------------------------------------------------------


def test_a_full_disk_fails_cleanly(files, tmp_path):
    """RLIMIT_FSIZE makes every write past 20 KB fail (EFBIG), as a full disk would:
    ``fit``, ``record``, ``replay`` and ``view`` (rerun's writer) exit 2 with one line naming the destination, and
    leave no staging file."""
    out = tmp_path / "out"
    out.mkdir()
    argvs = [
        ["fit", str(files["demo"]), "-o", str(out / "p.h5")],
        ["record", "--h5", str(files["demo"]), "--resample", "5000", "-o", str(out / "d.h5")],
        ["replay", str(files["prim"]), "--dt", "1e-4", "-o", str(out / "r.h5")],
        ["view", str(files["prim"]), "--rrd", str(out / "v.rrd")],
    ]
    warm = tmp_path / "warm"
    warm.mkdir()
    # numba writes its compilation cache and rerun its own files on first use: run each
    # command once before the limit, so that only the commands' outputs meet the full disk
    warmup = [["fit", str(files["demo"]), "-o", str(warm / "p.h5")],
              ["replay", str(files["prim"]), "-o", str(warm / "r.h5")],
              ["view", str(files["prim"]), "--rrd", str(warm / "v.rrd")]]  # fmt: skip
    code = textwrap.dedent(f"""
        import contextlib, io, json, resource
        from dmp_lwppr.cli import main
        for argv in {warmup!r}:
            with contextlib.redirect_stdout(io.StringIO()):
                assert main(argv) == 0
        resource.setrlimit(resource.RLIMIT_FSIZE, (20_000, 20_000))
        results = []
        for argv in {argvs!r}:
            err = io.StringIO()
            with contextlib.redirect_stderr(err):
                rc = main(argv)
            results.append((rc, err.getvalue()))
        print(json.dumps(results))
    """)
    env = dict(os.environ, MUJOCO_GL="egl", OMP_NUM_THREADS="1")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120, env=env, cwd=tmp_path)  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-3000:]
    import json

    for argv, (rc, err) in zip(argvs, json.loads(proc.stdout.splitlines()[-1]), strict=True):
        line = one_line_error(rc, err)
        assert argv[-1] in line and ".partial" not in line and ".tmp" not in line, line
    assert _listing(out) == []


# ---- item 8: outputs committed as a set ---------------------------------------------


def test_a_kill_between_renames_is_rolled_forward(files, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "r.h5").write_text("old")
    (out / "r.csv").write_text("old")
    code = textwrap.dedent(f"""
        import os
        from dmp_lwppr.recording import _files
        from dmp_lwppr.cli import main
        real = _files._apply
        done = []
        def apply_then_die(stage, dest, folder):
            if done:
                os._exit(9)  # killed after the first rename
            real(stage, dest, folder)
            done.append(dest)
        _files._apply = apply_then_die
        main(["replay", {str(files["prim"])!r}, "-o", {str(out / "r.h5")!r},
              "--csv", {str(out / "r.csv")!r}])
    """)
    env = dict(os.environ, MUJOCO_GL="egl", OMP_NUM_THREADS="1")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120, env=env, cwd=tmp_path)  # fmt: skip
    assert proc.returncode == 9, proc.stderr
    journals = [n for n in _listing(out) if n.endswith(".journal")]
    assert len(journals) == 1
    assert (out / "r.h5").read_bytes() != b"old" and (out / "r.csv").read_text() == "old"
    # the next command writing into the folder completes the interrupted commit first
    assert main(["replay", str(files["prim"]), "-o", str(out / "other.h5")]) == 0
    assert (out / "r.csv").read_text().startswith("t,a,b")
    assert _listing(out) == ["other.h5", "r.csv", "r.h5"]


def test_sigterm_removes_the_staged_files(tmp_path):
    code = textwrap.dedent(f"""
        import sys, time
        from pathlib import Path
        from dmp_lwppr.recording import _files
        with _files.signal_handlers(), _files.OutputSet() as out:
            stage = out.claim(Path({str(tmp_path / "a.h5")!r}))
            stage.write_text("partial")
            print("ready", flush=True)
            time.sleep(60)
    """)
    for sig in (signal.SIGTERM, signal.SIGHUP):
        proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True, cwd=tmp_path)  # fmt: skip
        assert proc.stdout.readline().strip() == "ready"
        assert any(n.endswith(".partial.h5") for n in _listing(tmp_path))
        proc.send_signal(sig)
        proc.wait(timeout=30)
        assert "Terminated" in proc.stderr.read()
        assert _listing(tmp_path) == []


def test_a_reused_folder_output_keeps_no_stale_file(tmp_path):
    frames = tmp_path / "frames"
    for names in (["frame_0000.png", "frame_9999.png"], ["frame_0000.png"]):
        with _files.OutputSet() as out:
            stage = out.claim(frames, folder=True)
            for name in names:
                (stage / name).write_text("new")
            out.commit()
    assert _listing(frames) == [_files.FOLDER_MARKER, "frame_0000.png"]
    assert _listing(tmp_path) == ["frames"]
    # a folder of the user's own is never replaced
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep")
    with _files.OutputSet() as out, pytest.raises(ValueError, match="not an earlier output"):
        out.claim(mine, folder=True)
    assert _listing(mine) == ["notes.txt"]


def test_an_output_set_is_all_or_nothing(tmp_path):
    (tmp_path / "a.txt").write_text("old")
    with _files.OutputSet() as out:
        a = out.claim(tmp_path / "a.txt")
        out.claim(tmp_path / "b.txt")
        a.write_text("new")
        # b never written: commit refuses, nothing moves
        with pytest.raises(RuntimeError, match="did not produce"):
            out.commit()
    assert (tmp_path / "a.txt").read_text() == "old"
    assert _listing(tmp_path) == ["a.txt"]


# ---- item 9: permissions ------------------------------------------------------------


def test_an_overwritten_output_keeps_its_mode(files, tmp_path, capsys):
    dest = tmp_path / "d.h5"
    dest.write_text("x")
    os.chmod(dest, 0o600)
    assert run(["record", "--h5", files["demo"], "-o", dest], capsys)[0] == 0
    assert stat.S_IMODE(os.stat(dest).st_mode) == 0o600
    Demonstration.load(dest).save(dest)  # the Python API too
    assert stat.S_IMODE(os.stat(dest).st_mode) == 0o600
    from dmp_lwppr.viz import write_recording

    rrd = tmp_path / "v.rrd"
    rrd.write_text("x")
    os.chmod(rrd, 0o600)
    write_recording(rrd, demonstration=Demonstration.load(dest))
    assert stat.S_IMODE(os.stat(rrd).st_mode) == 0o600 and rrd.stat().st_size > 1
    fresh = tmp_path / "fresh.h5"
    assert run(["record", "--h5", files["demo"], "-o", fresh], capsys)[0] == 0
    assert stat.S_IMODE(os.stat(fresh).st_mode) == _files.default_file_mode()


# ---- item 14: smaller -------------------------------------------------------------------


@pytest.mark.parametrize("dtype", [np.int64, np.bool_, np.float16])
def test_integer_boolean_float16_positions_are_refused(tmp_path, capsys, dtype):
    t = np.linspace(0, 1, 11)
    pos = np.ones((11, 1), dtype=dtype)
    with h5py.File(tmp_path / "p.h5", "w") as f:
        f["t"], f["positions"] = t, pos
    np.savez(tmp_path / "p.npz", t=t, positions=pos)
    for flag, src in (("--h5", "p.h5"), ("--npz", "p.npz")):
        code, _, err = run(["record", flag, tmp_path / src, "-o", tmp_path / "d.h5"], capsys)
        assert "expected float" in one_line_error(code, err)
    assert not (tmp_path / "d.h5").exists()


def test_an_empty_name_is_refused(files, tmp_path, capsys):
    code, _, err = run(["record", "--h5", files["demo"], "--name", "", "-o", tmp_path / "d.h5"],
                       capsys)  # fmt: skip
    assert "--name" in one_line_error(code, err)


def test_a_joint_name_the_readers_refuse_is_never_written(tmp_path):
    t = np.linspace(0.0, 1.0, 51)
    with pytest.raises(ValueError, match="arm/elbow"):  # refused at fit
        Primitive.fit(t, np.column_stack([t, t**2]), joint_names=["arm/elbow", "b"])
    # and by the writer, for a primitive whose names were changed after fitting
    prim = Primitive.fit(t, np.column_stack([t, t**2]), joint_names=["a", "b"])
    prim.joint_names = ("arm/elbow", "b")
    with pytest.raises(ValueError, match="arm/elbow"):
        prim.save(tmp_path / "p.h5")
    assert _listing(tmp_path) == []


def test_a_planted_journal_moves_nothing(tmp_path):
    """A journal naming files that are not staging files of their destination is ignored."""
    import json

    (tmp_path / "precious.txt").write_text("keep")
    journal = tmp_path / ".dmp_lwppr-commit-planted.journal"
    journal.write_text(json.dumps({"steps": [
        {"stage": str(tmp_path / "precious.txt"), "dest": str(tmp_path / "x.txt"),
         "folder": False}]}))  # fmt: skip
    with _files.OutputSet() as out:
        out.claim(tmp_path / "y.txt")
    assert (tmp_path / "precious.txt").read_text() == "keep"
    assert not (tmp_path / "x.txt").exists() and journal.exists()
