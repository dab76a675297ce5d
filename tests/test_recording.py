"""Demonstrations: validation, transformations, files, importers, corrupted inputs."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import h5py
import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from dmp_lwppr import FileFormatError
from dmp_lwppr.primitive.trajectory import Trajectory
from dmp_lwppr.recording.demonstration import (
    Demonstration,
    from_csv,
    from_h5,
    from_npz,
    load_demonstrations,
    save_demonstrations,
)


def make_demo(n: int = 51, name: str = "demo", velocities: bool = True) -> Demonstration:
    t = 0.25 + np.linspace(0.0, 1.0, n)
    pos = np.column_stack([np.sin(2 * t), 0.3 * t**2, np.cos(t) - 1.0])
    vel = np.column_stack([2 * np.cos(2 * t), 0.6 * t, -np.sin(t)]) if velocities else None
    return Demonstration(
        t,
        pos,
        ["shoulder", "elbow", "slide"],
        units=["rad", "rad", "m"],
        source="unit test",
        metadata={"subject": "s1", "trial": 3, "gain": 0.5, "ok": True},
        velocities=vel,
        name=name,
    )


# ----------------------------------------------------------------------------------------
# construction
# ----------------------------------------------------------------------------------------


def test_construction_keeps_values_and_defaults():
    d = make_demo()
    assert d.n_joints == 3 and d.n_samples == 51 and len(d) == 51
    assert d.duration == pytest.approx(1.0)
    assert d.rate_hz == pytest.approx(50.0)
    assert d.units == ("rad", "rad", "m")
    np.testing.assert_array_equal(d.joint("elbow"), 0.3 * d.t**2)
    one = Demonstration([0.0, 1.0], [1.0, 2.0], ["q"])
    assert one.positions.shape == (2, 1) and one.units == ("rad",) and one.name == "demo"


def test_time_not_increasing_message_names_index_and_values():
    t = np.arange(30) * 0.004
    t[17] = t[16]
    with pytest.raises(
        ValueError,
        match=r"^t: not strictly increasing at index 17 "
        r"\(0\.064 -> 0\.064\)$",
    ):
        Demonstration(t, np.zeros((30, 1)), ["a"])


@pytest.mark.parametrize(
    ("kwargs", "pattern"),
    [
        ({"t": [0.0]}, r"^t: needs at least 2 rows"),
        ({"t": [[0.0, 1.0]]}, r"^t: expected 1 dimension"),
        ({"positions": np.zeros((3, 2))}, r"^positions: 3 rows for 4 time stamps"),
        (
            {"positions": [[0.0, 1.0], [np.nan, 0.0], [0, 0], [0, 0]]},
            r"^positions: non-finite value .*nan.* at index \(1, 0\)",
        ),
        ({"positions": [["a", "b"]] * 4}, r"^positions: cannot be read as numbers"),
        ({"joint_names": ["a", "a"]}, r"^joint_names: 'a' appears more than once"),
        ({"joint_names": ["a", ""]}, r"^joint_names: entry 1 is ''"),
        ({"joint_names": ["a"]}, r"^joint_names: 1 names for 2 position column"),
        ({"joint_names": ["a", "b,c"]}, r"^joint_names: entry 1 is 'b,c'"),
        ({"joint_names": "ab"}, r"^joint_names: expected a sequence"),
        ({"units": "deg"}, r"^units: entry 0 is 'deg'"),
        ({"units": ["rad"]}, r"^units: 1 entries for 2 joint"),
        ({"metadata": {"x": [1, 2]}}, r"^metadata\['x'\]: \[1, 2\] is not a scalar"),
        ({"metadata": {"x": float("inf")}}, r"^metadata\['x'\]: inf is not finite"),
        ({"velocities": np.zeros((4, 3))}, r"^velocities: shape \(4, 3\), expected \(4, 2\)"),
        ({"velocities": np.full((4, 2), np.inf)}, r"^velocities: non-finite value .*inf"),
        ({"name": "a/b"}, r"^name: 'a/b' must be"),
        ({"source": 3}, r"^source: expected a string"),
    ],
)
def test_construction_errors_name_the_field(kwargs, pattern):
    base = {"t": [0.0, 0.1, 0.2, 0.3], "positions": np.zeros((4, 2)), "joint_names": ["a", "b"]}
    base.update(kwargs)
    with pytest.raises(ValueError, match=pattern):
        Demonstration(**base)


def test_arrays_are_copied():
    t = np.array([0.0, 1.0, 2.0])
    y = np.zeros((3, 1))
    d = Demonstration(t, y, ["a"])
    t[0] = 5.0
    y[0, 0] = 5.0
    assert d.t[0] == 0.0 and d.positions[0, 0] == 0.0


# ----------------------------------------------------------------------------------------
# transformations
# ----------------------------------------------------------------------------------------


def test_select_reorders_and_renames():
    d = make_demo()
    s = d.select(["slide", "shoulder"], rename={"shoulder": "r_shoulder"})
    assert s.joint_names == ("slide", "r_shoulder")
    assert s.units == ("m", "rad")
    np.testing.assert_array_equal(s.positions, d.positions[:, [2, 0]])
    np.testing.assert_array_equal(s.velocities, d.velocities[:, [2, 0]])
    assert d.select("elbow, shoulder").joint_names == ("elbow", "shoulder")
    assert d.rename({"elbow": "el"}).joint_names == ("shoulder", "el", "slide")


@pytest.mark.parametrize(
    ("joints", "rename", "pattern"),
    [
        (
            ["knee"],
            None,
            r"joint 'knee' not in demonstration 'demo' "
            r"\(joints: shoulder, elbow, slide\)",
        ),
        ([], None, r"joints: the selection is empty"),
        (["elbow", "elbow"], None, r"listed twice"),
        (["elbow"], {"shoulder": "x"}, r"rename: joint 'shoulder' is not among"),
        (["elbow", "slide"], {"elbow": "slide"}, r"joint_names: 'slide' appears more than once"),
    ],
)
def test_select_errors(joints, rename, pattern):
    with pytest.raises(ValueError, match=pattern):
        make_demo().select(joints, rename=rename)


def test_resample_reproduces_a_cubic_exactly():
    t = np.sort(np.r_[0.0, np.random.default_rng(1).uniform(0, 2, 40), 2.0])
    cubic = lambda x: 1.0 - 2.0 * x + 0.5 * x**2 - 0.3 * x**3  # noqa: E731
    d = Demonstration(t, np.column_stack([cubic(t), 3 * cubic(t)]), ["a", "b"])
    r = d.resample(100.0)
    np.testing.assert_allclose(r.t, np.arange(201) / 100.0, atol=1e-12)
    np.testing.assert_allclose(r.positions[:, 0], cubic(r.t), atol=1e-10)
    np.testing.assert_allclose(r.positions[:, 1], 3 * cubic(r.t), atol=1e-10)
    assert r.metadata["resampled_from_hz"] == pytest.approx(d.rate_hz)
    grid = np.linspace(0.3, 1.7, 9)
    np.testing.assert_allclose(d.resample(t_new=grid).positions[:, 0], cubic(grid), atol=1e-10)


def test_resample_errors():
    d = make_demo()
    with pytest.raises(ValueError, match=r"t_new: \[0, 2\] s is outside the recording"):
        d.resample(t_new=[0.0, 2.0])
    with pytest.raises(ValueError, match=r"rate_hz: -1 must be a positive"):
        d.resample(-1)
    with pytest.raises(ValueError, match=r"exactly one"):
        d.resample()
    with pytest.raises(ValueError, match=r"t_new: not strictly increasing at index 1"):
        d.resample(t_new=[0.5, 0.5, 0.6])


def test_trim_keeps_the_closed_interval():
    d = make_demo()
    tr = d.trim(0.45, 0.85)
    assert tr.t[0] == pytest.approx(0.45) and tr.t[-1] == pytest.approx(0.85)
    assert tr.n_samples == 21
    np.testing.assert_array_equal(tr.positions, d.positions[10:31])
    assert d.trim(None, 0.3).n_samples == 3
    with pytest.raises(ValueError, match=r"trim: \[5.0, 6.0\] s keeps 0 sample"):
        d.trim(5.0, 6.0)
    with pytest.raises(ValueError, match=r"must be before"):
        d.trim(0.8, 0.5)


# ----------------------------------------------------------------------------------------
# files
# ----------------------------------------------------------------------------------------


def test_round_trip_one(tmp_path):
    d = make_demo()
    path = tmp_path / "d.h5"
    d.save(path)
    back = Demonstration.load(path)
    assert back == d
    assert back.metadata == {"subject": "s1", "trial": 3, "gain": 0.5, "ok": True}
    assert isinstance(back.metadata["trial"], int) and isinstance(back.metadata["ok"], bool)
    with h5py.File(path, "r") as f:
        assert f.attrs["kind"] == "demonstration" and int(f.attrs["schema_version"]) == 1
        assert f["demonstrations/demo/positions"].dtype == np.float64


def test_round_trip_several_keeps_order(tmp_path):
    demos = [make_demo(name="zeta"), make_demo(n=7, name="alpha", velocities=False)]
    path = tmp_path / "many.h5"
    save_demonstrations(path, demos)
    back = load_demonstrations(path)
    assert [d.name for d in back] == ["zeta", "alpha"]
    assert back == demos
    assert Demonstration.load(path, name="alpha") == demos[1]
    with pytest.raises(FileFormatError, match=r"many.h5: holds 2 demonstrations \(zeta, alpha\)"):
        Demonstration.load(path)
    with pytest.raises(FileFormatError, match=r"many.h5: no demonstration named 'beta'"):
        Demonstration.load(path, name="beta")
    with pytest.raises(ValueError, match=r"names must be unique"):
        save_demonstrations(tmp_path / "dup.h5", [demos[0], demos[0]])
    assert not (tmp_path / "dup.h5").exists()


def test_failed_save_keeps_previous_file(tmp_path):
    path = tmp_path / "d.h5"
    make_demo().save(path)
    before = path.read_bytes()
    with pytest.raises(ValueError):
        save_demonstrations(path, [make_demo(), "not a demo"])
    assert path.read_bytes() == before
    assert sorted(os.listdir(tmp_path)) == ["d.h5"]


def test_load_rejects_other_kinds(tmp_path):
    traj = Trajectory(t=[0.0, 1.0], y=np.zeros((2, 1)), yd=np.zeros((2, 1)),
                      ydd=np.zeros((2, 1)), joint_names=("a",))  # fmt: skip
    traj.save(tmp_path / "r.h5")
    with pytest.raises(FileFormatError, match=r"r.h5: holds a 'rollout', expected"):
        load_demonstrations(tmp_path / "r.h5")


# ----------------------------------------------------------------------------------------
# importers
# ----------------------------------------------------------------------------------------


def test_from_csv_default_time_column(tmp_path):
    p = tmp_path / "rec.csv"
    p.write_text("# recorded at 100 Hz\nTime,hip,knee\n0.00,0.1,1\n0.01,0.2,2\n\n0.02,0.3,3\n")
    d = from_csv(p)
    assert d.joint_names == ("hip", "knee") and d.source == "rec.csv"
    np.testing.assert_allclose(d.t, [0.0, 0.01, 0.02])
    np.testing.assert_allclose(d.positions, [[0.1, 1], [0.2, 2], [0.3, 3]])


def test_from_csv_named_time_column_semicolons_and_scale(tmp_path):
    p = tmp_path / "rec.csv"
    p.write_text("a;stamp_ms;b\n1;0;4\n2;10;5\n3;20;6\n")
    d = from_csv(p, time_column="stamp_ms", time_scale=1e-3, units="m")
    assert d.joint_names == ("a", "b") and d.units == ("m", "m")
    np.testing.assert_allclose(d.t, [0.0, 0.01, 0.02])
    np.testing.assert_allclose(d.positions[:, 1], [4, 5, 6])


@pytest.mark.parametrize(
    ("text", "pattern"),
    [
        ("t,a\n0,1\n0.1,x\n", r"line 3, column 'a': 'x' is not a number"),
        ("t,a\n0,1\n0.1,nan\n", r"line 3, column 'a': non-finite value nan"),
        ("t,a\n0,1\n0.1\n", r"line 3 has 1 fields, the header has 2"),
        ("s,a\n0,1\n0.1,2\n", r"no time column in the header \['s', 'a'\]"),
        ("t\n0\n1\n", r"has no joint column"),
        ("t,a\n0,1\n", r"1 data row\(s\); at least 2"),
        ("t,a\n0,1\n0,2\n", r"t: not strictly increasing at index 1 \(0 -> 0\)"),
        ("", r"no header row"),
        ("t,a,a\n0,1,1\n1,2,2\n", r"joint_names: 'a' appears more than once"),
    ],
)
def test_from_csv_errors_name_file_and_place(tmp_path, text, pattern):
    p = tmp_path / "bad.csv"
    p.write_text(text)
    with pytest.raises(FileFormatError, match=rf"bad.csv: .*{pattern}"):
        from_csv(p)


def test_from_npz(tmp_path):
    d = make_demo()
    p = tmp_path / "rec.npz"
    np.savez(p, t=d.t, positions=d.positions, joint_names=np.array(d.joint_names),
             velocities=d.velocities, units=np.array(d.units))  # fmt: skip
    got = from_npz(p)
    assert got.joint_names == d.joint_names and got.units == d.units
    np.testing.assert_array_equal(got.positions, d.positions)
    np.testing.assert_array_equal(got.velocities, d.velocities)
    np.savez(tmp_path / "bare.npz", t=d.t, positions=d.positions[:, 0])
    assert from_npz(tmp_path / "bare.npz").joint_names == ("q0",)


@pytest.mark.parametrize(
    ("arrays", "pattern"),
    [
        ({"t": [0.0, 1.0]}, r"array 'positions' is missing"),
        ({"t": ["a", "b"], "positions": [1.0, 2.0]}, r"array 't' has type <U1"),
        ({"t": [0.0, 1.0], "positions": [1.0, np.nan]}, r"positions: non-finite value .*nan"),
        (
            {"t": [0.0, 1.0], "positions": [1.0, 2.0], "joint_names": [1, 2]},
            r"'joint_names' must be 1-D",
        ),
    ],
)
def test_from_npz_errors(tmp_path, arrays, pattern):
    p = tmp_path / "bad.npz"
    np.savez(p, **{k: np.asarray(v) for k, v in arrays.items()})
    with pytest.raises(FileFormatError, match=rf"bad.npz: .*{pattern}"):
        from_npz(p)


def test_from_npz_refuses_pickled_objects(tmp_path):
    p = tmp_path / "obj.npz"
    np.savez(p, t=np.array([0.0, 1.0]), positions=np.array([{"a": 1}, None], dtype=object))
    with pytest.raises(FileFormatError, match=r"obj.npz: "):
        from_npz(p)


def test_from_h5_plain_demonstration_and_rollout(tmp_path):
    d = make_demo()
    plain = tmp_path / "plain.h5"
    with h5py.File(plain, "w") as f:
        g = f.create_group("trial1")
        g["t"] = d.t
        g["positions"] = d.positions
        g["joint_names"] = np.array(d.joint_names, dtype=object).astype(h5py.string_dtype())
    got = from_h5(plain, name="trial1")
    assert got.joint_names == d.joint_names and got.name == "trial1"
    np.testing.assert_array_equal(got.positions, d.positions)
    with pytest.raises(FileFormatError, match=r"plain.h5: dataset '/t' is missing"):
        from_h5(plain)

    d.save(tmp_path / "d.h5")
    assert from_h5(tmp_path / "d.h5") == d

    traj = Trajectory(t=d.t, y=d.positions, yd=d.velocities, ydd=np.zeros_like(d.positions),
                      joint_names=d.joint_names, speed=2.0)  # fmt: skip
    traj.save(tmp_path / "r.h5")
    got = from_h5(tmp_path / "r.h5")
    np.testing.assert_array_equal(got.positions, d.positions)
    np.testing.assert_array_equal(got.velocities, d.velocities)
    assert got.metadata["speed"] == 2.0


def test_missing_files_are_file_format_errors(tmp_path):
    for loader in (load_demonstrations, Demonstration.load, from_csv, from_npz, from_h5):
        with pytest.raises(FileFormatError, match=r"nothing.x: no such file"):
            loader(tmp_path / "nothing.x")
        with pytest.raises(FileFormatError, match=r"is a folder"):
            loader(tmp_path)


# ----------------------------------------------------------------------------------------
# corrupted files (property-based)
# ----------------------------------------------------------------------------------------

_VALID = tempfile.mkdtemp(prefix="dmp_lwppr_rec_")
_VALID_H5 = Path(_VALID) / "valid.h5"
save_demonstrations(_VALID_H5, [make_demo(n=20), make_demo(n=5, name="b", velocities=False)])
_VALID_BYTES = _VALID_H5.read_bytes()
_VALID_NPZ = Path(_VALID) / "valid.npz"
_d = make_demo(n=20)
np.savez(_VALID_NPZ, t=_d.t, positions=_d.positions, joint_names=np.array(_d.joint_names))
_VALID_NPZ_BYTES = _VALID_NPZ.read_bytes()

_FLOAT_DATASETS = [
    "demonstrations/demo/t",
    "demonstrations/demo/positions",
    "demonstrations/demo/velocities",
    "demonstrations/b/t",
    "demonstrations/b/positions",
]
_STRING_DATASETS = [
    "names",
    "demonstrations/demo/joint_names",
    "demonstrations/demo/units",
    "demonstrations/b/joint_names",
]
_ALL = _FLOAT_DATASETS + _STRING_DATASETS

# REC_EXAMPLES raises the number of examples for a longer local search (default 40).
_HYP = settings(
    max_examples=int(os.environ.get("REC_EXAMPLES", "40")),
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)


def _expect_format_error(loader, path: Path) -> None:
    """The loader must raise FileFormatError naming the file, and nothing else."""
    try:
        loader(path)
    except FileFormatError as exc:
        assert path.name in str(exc), str(exc)
        return
    raise AssertionError(f"{loader.__name__} accepted a corrupted file {path}")


def _loaders(name: str = "demo"):
    return (
        load_demonstrations,
        lambda p: Demonstration.load(p, name=name),
        lambda p: from_h5(p, name=name),
    )


@_HYP
@given(data=st.binary(min_size=0, max_size=600), with_signature=st.booleans())
def test_random_bytes(data, with_signature):
    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "random.h5"
        p.write_bytes((b"\x89HDF\r\n\x1a\n" if with_signature else b"") + data)
        for loader in (load_demonstrations, from_h5, from_npz, from_csv):
            _expect_format_error(loader, p)


@_HYP
@given(cut=st.integers(min_value=0, max_value=len(_VALID_BYTES) - 1))
def test_truncated_file(cut):
    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "truncated.h5"
        p.write_bytes(_VALID_BYTES[:cut])
        for loader in _loaders():
            _expect_format_error(loader, p)


@_HYP
@given(cut=st.integers(min_value=0, max_value=len(_VALID_NPZ_BYTES) - 1))
def test_truncated_npz(cut):
    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "truncated.npz"
        p.write_bytes(_VALID_NPZ_BYTES[:cut])
        _expect_format_error(from_npz, p)


def _mutate(path: Path, dataset: str, how: str, index: int) -> bool:
    """Apply one corruption; False when it does not apply to that dataset."""
    with h5py.File(path, "r+") as f:
        ds = f[dataset]
        values = ds[()]
        if how == "delete":
            if dataset.endswith("velocities"):
                return False  # optional: its absence is valid
            del f[dataset]
        elif how == "string":
            del f[dataset]
            f.create_dataset(dataset, data=np.array(["x"] * max(1, values.size), dtype=object),
                             dtype=h5py.string_dtype())  # fmt: skip
        elif how == "number":
            if ds.dtype.kind in "f":
                return False
            del f[dataset]
            f.create_dataset(dataset, data=np.arange(len(values), dtype=float))
        elif how == "shape":
            del f[dataset]
            f.create_dataset(dataset, data=values[..., :-1] if values.ndim == 2 else values[:-1])
        elif how == "nan":
            if ds.dtype.kind != "f":
                return False
            flat = values.reshape(-1).copy()
            flat[index % flat.size] = [np.nan, np.inf, -np.inf][index % 3]
            ds[...] = flat.reshape(values.shape)
        elif how == "repeat_time":
            if not dataset.endswith("/t"):
                return False
            i = 1 + index % (values.size - 1)
            values[i] = values[i - 1]
            ds[...] = values
        elif how == "attr":
            group = ds.parent
            if group.name == "/" or index % 2:
                del f.attrs[["kind", "format", "schema_version"][index % 3]]
            else:
                del group.attrs["source"]
        elif how == "schema":
            f.attrs["schema_version"] = 99 if index % 2 else "one"
    return True


@_HYP
@given(
    dataset=st.sampled_from(_ALL),
    how=st.sampled_from(
        ["delete", "string", "number", "shape", "nan", "repeat_time", "attr", "schema"]
    ),  # fmt: skip
    index=st.integers(min_value=0, max_value=10_000),
)
def test_mutated_file(dataset, how, index):
    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "mutated.h5"
        p.write_bytes(_VALID_BYTES)
        if not _mutate(p, dataset, how, index):
            return
        for loader in _loaders("b" if "/b/" in dataset else "demo"):
            _expect_format_error(loader, p)


# ----------------------------------------------------------------------------------------
# docs/formats.md documents every field the writers produce
# ----------------------------------------------------------------------------------------


def _field_names(path: Path) -> tuple[set[str], set[str]]:
    """Dataset / group names and attribute names of a file (user-chosen names excluded)."""
    nodes: set[str] = set()
    attrs: set[str] = set(h5py.File(path, "r").attrs)
    with h5py.File(path, "r") as f:

        def visit(name, obj):
            base = name.rsplit("/", 1)[-1]
            parent = name.rsplit("/", 1)[0] if "/" in name else ""
            user_named = base.isdigit() or base.startswith("output_") or parent == "demonstrations"
            if not user_named and not parent.endswith("metadata"):
                nodes.add(base)
            if not name.endswith("metadata"):
                # "<name>_is_none" flags are documented once, as a pattern
                attrs.update(a.replace("_is_none", "") for a in obj.attrs)

        f.visititems(visit)
    return nodes, attrs


def test_formats_doc_names_every_field(tmp_path):
    import re

    doc = (Path(__file__).resolve().parents[1] / "docs" / "formats.md").read_text()
    blocks = "\n".join(re.findall(r"```\n(.*?)```", doc, flags=re.S))
    make_demo().save(tmp_path / "d.h5")
    files = [tmp_path / "d.h5"]
    traj = Trajectory(t=[0.0, 1.0], y=np.zeros((2, 1)), yd=np.zeros((2, 1)),
                      ydd=np.zeros((2, 1)), joint_names=("a",), goal=[0.0], start=[0.0],
                      states={k: np.zeros((2, 1)) for k in "srvxzf"})  # fmt: skip
    traj.save(tmp_path / "r.h5")
    files.append(tmp_path / "r.h5")
    try:
        from dmp_lwppr.primitive.dmp import Primitive
    except ImportError:  # pragma: no cover - the primitive lands separately
        Primitive = None
    if Primitive is not None:
        t = np.linspace(0.0, 1.0, 101)
        prim = Primitive.fit(t, np.column_stack([t**2, np.sin(3 * t)]), joint_names=["a", "b"])
        prim.save(tmp_path / "p.h5")
        prim.regressors[0].save(tmp_path / "l.h5")
        files += [tmp_path / "p.h5", tmp_path / "l.h5"]
    root_attrs = {"format", "kind", "schema_version", "created_by"}
    for path in files:
        nodes, attrs = _field_names(path)
        # a dataset or group: its name as a word of a layout block (not after '@')
        missing = sorted(
            n for n in nodes if not re.search(rf"(?<![\w@]){re.escape(n)}(?!\w)", blocks)
        )
        # an attribute: '@name' in a layout block, or a parameter of the params/ list
        missing += sorted(
            f"@{a}"
            for a in attrs - root_attrs
            if f"@{a}" not in blocks and not re.search(rf"(?<![\w@]){re.escape(a)}\b", blocks)
        )
        assert not missing, f"{path.name}: fields not in docs/formats.md: {missing}"
        # and each dataset has a documented shape: same rank, same fixed lengths
        for name, shape in _dataset_shapes(path).items():
            documented = _documented_shapes(blocks, name)
            if not documented:
                continue  # documented in words (e.g. parameters of any shape)
            ok = any(
                len(doc_shape) == len(shape)
                and all(
                    not d.isdigit() or int(d) == n for d, n in zip(doc_shape, shape, strict=True)
                )
                for doc_shape in documented
            )
            assert ok, f"{path.name}: {name} has shape {shape}, documented {documented}"


def _dataset_shapes(path: Path) -> dict[str, tuple[int, ...]]:
    out: dict[str, tuple[int, ...]] = {}

    def visit(name, obj):  # returns None: a value would stop visititems
        if isinstance(obj, h5py.Dataset) and obj.dtype.kind == "f":
            out.setdefault(name.rsplit("/", 1)[-1], obj.shape)

    with h5py.File(path, "r") as f:
        f.visititems(visit)
    return out


def _documented_shapes(blocks: str, name: str) -> list[tuple[str, ...]]:
    import re

    pattern = rf"^\s*/?{re.escape(name)}\s+(?:\(optional\)\s+)?float64 \(([^)]*)\)"
    return [
        tuple(tok.strip() for tok in m.group(1).split(",") if tok.strip())
        for m in re.finditer(pattern, blocks, flags=re.M)
    ]


@_HYP
@given(
    row=st.integers(min_value=0, max_value=5),
    col=st.integers(min_value=0, max_value=2),
    cell=st.text(alphabet=st.characters(blacklist_categories=("Cs",)), max_size=8),
)
@example(row=1, col=0, cell="#")  # the row becomes a comment line
@example(row=1, col=2, cell="0\x1e")  # str.splitlines would break the line after "0"
@example(row=0, col=1, cell='"')  # an open quote swallows the line breaks after it
def test_csv_with_one_cell_replaced(row, col, cell):
    """A replaced cell either parses as the number it spells, or the file is refused."""
    rows = [["time", "a", "b"]] + [[f"{0.1 * i:.1f}", f"{i}", f"{2 * i}"] for i in range(5)]
    rows[row][col] = cell
    text = "\n".join(",".join(r) for r in rows) + "\n"
    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "cells.csv"
        p.write_text(text, encoding="utf-8")
        try:
            d = from_csv(p)
        except FileFormatError as exc:
            assert "cells.csv" in str(exc)
            return
    if col == 0 and cell.lstrip().startswith("#"):
        # the line became a comment ("#" lines are ignored): one row fewer, or the next
        # line is read as the header
        assert d.n_samples == 4
    elif row == 0:  # a renamed header: still a valid recording if it names a column
        assert d.n_samples == 5
    else:
        value = float(cell)
        got = d.t[row - 1] if col == 0 else d.positions[row - 1, col - 1]
        assert got == value
