"""``dmp-lwppr record FILE``: the input format from the extension, ``--format`` to override.

The explicit ``--csv/--npz/--h5 F`` flags keep working and give the same demonstration;
an extension that names no format, or an input given twice, is a one-line user error
(exit status 2) that leaves nothing behind.
"""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import pytest

from dmp_lwppr import cli
from dmp_lwppr.recording.demonstration import Demonstration

NAMES = ("shoulder", "elbow")


def curve() -> tuple[np.ndarray, np.ndarray]:
    """A 2-joint swing, 101 samples over 1 s (a closed form, to check what was read)."""
    t = np.linspace(0.0, 1.0, 101)
    u = 10 * t**3 - 15 * t**4 + 6 * t**5
    return t, np.column_stack([0.3 + 0.9 * u, -0.2 * u + 0.1 * np.sin(np.pi * t)])


def write(path: Path, fmt: str) -> Path:
    """The curve in format ``fmt`` ("csv", "npz" or "h5"), whatever ``path``'s extension."""
    t, y = curve()
    if fmt == "csv":
        with open(path, "w", encoding="utf-8") as fh:
            fh.write("t," + ",".join(NAMES) + "\n")
            np.savetxt(fh, np.column_stack([t, y]), delimiter=",", fmt="%.17g")
    elif fmt == "npz":
        with open(path, "wb") as fh:  # np.savez would append .npz to another extension
            np.savez(fh, t=t, positions=y, joint_names=np.array(NAMES))
    else:
        with h5py.File(path, "w") as f:
            f["t"] = t
            f["positions"] = y
    return path


def run(argv, capsys):
    code = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def assert_one_line_error(code: int, err: str, *parts: str) -> None:
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("dmp-lwppr: error: "), err
    for part in parts:
        assert part in lines[0], (part, err)


@pytest.mark.parametrize(
    ("filename", "fmt"),
    [("swing.csv", "csv"), ("SWING.CSV", "csv"), ("swing.npz", "npz"), ("swing.h5", "h5"),
     ("swing.hdf5", "h5")],
)  # fmt: skip
def test_format_from_the_extension_equals_the_explicit_flag(tmp_path, capsys, filename, fmt):
    src = write(tmp_path / filename, fmt)
    code, stdout, err = run(["record", src, "-o", tmp_path / "by_ext.h5"], capsys)
    assert code == 0, err
    assert "2 joint(s), 101 samples" in stdout
    code, _, err = run(["record", f"--{fmt}", src, "-o", tmp_path / "by_flag.h5"], capsys)
    assert code == 0, err
    by_ext = Demonstration.load(tmp_path / "by_ext.h5")
    assert by_ext == Demonstration.load(tmp_path / "by_flag.h5")
    t, y = curve()
    np.testing.assert_allclose(by_ext.t, t, rtol=0, atol=1e-15)
    np.testing.assert_allclose(by_ext.positions, y, rtol=0, atol=1e-15)
    if fmt != "h5":  # a plain HDF5 file names no joints
        assert by_ext.joint_names == NAMES


def test_format_option_overrides_the_extension(tmp_path, capsys):
    src = write(tmp_path / "capture.h5", "csv")  # a CSV file with a misleading name
    code, _, err = run(["record", src, "-o", tmp_path / "d.h5"], capsys)
    assert_one_line_error(code, err, "capture.h5")  # read as HDF5, as the name says
    assert not (tmp_path / "d.h5").exists()
    code, _, err = run(["record", src, "--format", "csv", "-o", tmp_path / "d.h5"], capsys)
    assert code == 0, err
    assert Demonstration.load(tmp_path / "d.h5").joint_names == NAMES
    txt = write(tmp_path / "capture.txt", "npz")
    code, _, err = run(["record", "--format", "npz", txt, "-o", tmp_path / "n.h5"], capsys)
    assert code == 0, err
    np.testing.assert_array_equal(Demonstration.load(tmp_path / "n.h5").positions, curve()[1])


@pytest.mark.parametrize("filename", ["capture.txt", "capture", "capture.csv.bak"])
def test_unknown_extension_is_one_line_naming_the_file_and_formats(tmp_path, capsys, filename):
    src = write(tmp_path / filename, "csv")
    code, stdout, err = run(["record", src, "-o", tmp_path / "d.h5"], capsys)
    assert_one_line_error(code, err, filename, ".csv", ".npz", ".h5", ".hdf5", "--format")
    assert stdout == ""
    assert sorted(p.name for p in tmp_path.iterdir()) == [filename]  # nothing written


def test_input_given_twice_or_not_at_all(tmp_path, capsys):
    src = write(tmp_path / "swing.csv", "csv")
    out = tmp_path / "d.h5"
    code, _, err = run(["record", src, "--csv", src, "-o", out], capsys)
    assert_one_line_error(code, err, "swing.csv", "--csv")
    code, _, err = run(["record", src, "--teacher", "forehand", "-o", out], capsys)
    assert_one_line_error(code, err, "swing.csv", "--teacher")
    code, _, err = run(["record", "--csv", src, "--format", "csv", "-o", out], capsys)
    assert_one_line_error(code, err, "--format", "FILE")
    code, _, err = run(["record", "-o", out], capsys)
    assert_one_line_error(code, err, "FILE", ".csv", "--teacher")
    assert not out.exists()


def test_csv_options_follow_the_inferred_format(tmp_path, capsys):
    t, y = curve()
    src = tmp_path / "stamped.csv"
    with open(src, "w", encoding="utf-8") as fh:
        fh.write("stamp," + ",".join(NAMES) + "\n")
        np.savetxt(fh, np.column_stack([t, y]), delimiter=",", fmt="%.17g")
    code, _, err = run(["record", src, "--time-column", "stamp", "--units", "m", "-o",
                        tmp_path / "d.h5"], capsys)  # fmt: skip
    assert code == 0, err
    d = Demonstration.load(tmp_path / "d.h5")
    assert d.units == ("m", "m")
    np.testing.assert_allclose(d.t, t, rtol=0, atol=1e-15)
    npz = write(tmp_path / "r.npz", "npz")
    code, _, err = run(["record", npz, "--time-column", "stamp", "-o", tmp_path / "n.h5"], capsys)
    assert_one_line_error(code, err, "r.npz", "--time-column")


def test_the_shipped_example_records_by_its_name(tmp_path, capsys, monkeypatch):
    from dmp_lwppr.data.__main__ import shipped

    monkeypatch.chdir(tmp_path)
    example = shipped()["swing.csv"]
    code, stdout, err = run(["record", example, "-o", "demo.h5"], capsys)
    assert code == 0, err
    d = Demonstration.load(tmp_path / "demo.h5")
    assert d.joint_names == ("torso_rot", "r_shoulder_flex", "r_shoulder_abd", "r_elbow")
    assert d.n_samples == 113 and d.duration == pytest.approx(1.12)


def test_help_shows_the_positional_input(capsys):
    code, out, _ = run(["record", "--help"], capsys)
    assert code == 0
    assert "FILE" in out and ".hdf5" in out and "--format" in out
    assert "dmp-lwppr record swing.csv -o demo.h5" in " ".join(out.split())
