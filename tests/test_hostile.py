"""Hostile files against every loader and every subcommand (issue 15, items 1-4).

The fuzz target builds files a stranger could send: HDF5 files whose datasets are
external links (to a file, to a FIFO), soft links through an external link, virtual
datasets, datasets with external raw storage, huge declared shapes (contiguous without
data: a sparse file; chunked gzip with one chunk written: a gzip bomb), thousands of
attributes, LWPPR dimension attributes that would allocate terabytes; ``.npz`` archives
with a huge ``.npy`` header or a zip bomb; a FIFO, ``/dev/zero`` and a sparse 8 GiB file
as inputs. Every subcommand that reads the file runs against it in a subprocess with
``RLIMIT_AS`` and a per-case alarm (``tests/_hostile_driver.py``), and must exit 2 with
one line on stderr, write nothing, and stay within the time and memory limits. The
Python loaders are checked in-process: a :class:`FileFormatError` naming the file.

(Random byte flips are not tested here: some corrupt files make the HDF5 library itself
hang or crash inside ``H5Fopen``/``H5Dread``, which no check before reading can prevent;
see the issue-15 report.)
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import h5py
import numpy as np
import pytest

from dmp_lwppr import LWPPR, Demonstration, FileFormatError, Primitive
from dmp_lwppr.primitive.trajectory import Trajectory
from dmp_lwppr.recording.demonstration import from_csv, from_h5, from_npz, load_demonstrations

DRIVER = Path(__file__).with_name("_hostile_driver.py")
#: Address space of the driver: the interpreter with every library (~0.5 GB) plus 1.5 GB;
#: each hostile file declares more than that.
MAX_AS = 2 << 30
HUGE_ROWS = 600_000_000  # x 8 bytes: 4.8 GB declared by one column


# ---------------------------------------------------------------------------- valid files


@pytest.fixture(scope="module")
def valid(tmp_path_factory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("valid")
    t = np.linspace(0.0, 1.0, 101)
    y = np.column_stack([np.sin(2 * t), 0.5 * t**2])
    demo = Demonstration(t, y, ["a", "b"], metadata={"note": "x"})
    demo.save(d / "demo.h5")
    prim = Primitive.fit(t, y, joint_names=["a", "b"])
    prim.save(d / "prim.h5")
    prim.rollout().save(d / "roll.h5")
    prim.regressors[0].save(d / "lwppr.h5")
    # what an external link, external storage or a soft link would smuggle in
    with h5py.File(d / "secret.h5", "w") as f:
        f["data"] = np.full((101, 2), 42.0)
        f["t"] = t
    np.full((101, 2), 42.0).tofile(d / "secret.raw")
    return {"demo": d / "demo.h5", "prim": d / "prim.h5", "roll": d / "roll.h5",
            "lwppr": d / "lwppr.h5", "secret": d / "secret.h5",
            "raw": d / "secret.raw"}  # fmt: skip


#: The dataset each hostile edit replaces, per kind of file.
TARGET = {
    "demo": "/demonstrations/demo/positions",
    "prim": "/demo_t",
    "roll": "/y",
    "lwppr": "/output_0/C",
}
#: The group given thousands of attributes, per kind.
ATTR_GROUP = {"demo": "/demonstrations/demo/metadata", "prim": "/", "roll": "/", "lwppr": "/"}


def _replace(f: h5py.File, path: str, make) -> None:
    shape, dtype = f[path].shape, f[path].dtype
    del f[path]
    make(f, path, shape, dtype)


def _external_link(valid, fifo):
    def make(f, path, shape, dtype):
        f[path] = h5py.ExternalLink(str(valid["secret"]), "/data")

    return make


def _external_fifo(valid, fifo):
    def make(f, path, shape, dtype):
        f[path] = h5py.ExternalLink(str(fifo), "/data")

    return make


def _soft_link(valid, fifo):
    def make(f, path, shape, dtype):
        f["/elsewhere"] = h5py.ExternalLink(str(valid["secret"]), "/")
        f[path] = h5py.SoftLink("/elsewhere/data")

    return make


def _virtual(valid, fifo):
    def make(f, path, shape, dtype):
        layout = h5py.VirtualLayout(shape=shape, dtype=dtype)
        layout[...] = h5py.VirtualSource(str(valid["secret"]) + ".missing", "data", shape=shape)
        f.create_virtual_dataset(path, layout, fillvalue=7.0)

    return make


def _external_storage(valid, fifo):
    def make(f, path, shape, dtype):
        n = int(np.prod(shape)) * dtype.itemsize
        f.create_dataset(path, shape=shape, dtype=dtype, external=[(str(valid["raw"]), 0, n)])

    return make


def _huge_contiguous(valid, fifo):  # declared, never written: the file stays small
    def make(f, path, shape, dtype):
        f.create_dataset(path, shape=(HUGE_ROWS,) + tuple(shape[1:]), dtype=dtype)

    return make


def _gzip_bomb(valid, fifo):  # one chunk of zeros written: kilobytes that declare gigabytes
    def make(f, path, shape, dtype):
        rows = (HUGE_ROWS,) + tuple(shape[1:])
        ds = f.create_dataset(path, shape=rows, dtype=dtype, compression="gzip",
                              chunks=(1 << 16,) + tuple(shape[1:]), fillvalue=0.0)  # fmt: skip
        ds[: 1 << 16] = 0.0

    return make


def _huge_shape(valid, fifo):  # 10^12 rows, chunked, nothing written
    def make(f, path, shape, dtype):
        f.create_dataset(path, shape=(10**12,) + tuple(shape[1:]), dtype=dtype,
                         chunks=(1024,) + tuple(shape[1:]))  # fmt: skip

    return make


EDITS = {
    "external_link": _external_link,
    "external_fifo": _external_fifo,
    "soft_link_to_other_file": _soft_link,
    "virtual_dataset": _virtual,
    "external_storage": _external_storage,
    "huge_contiguous": _huge_contiguous,
    "gzip_bomb": _gzip_bomb,
    "huge_shape": _huge_shape,
}


def _many_attributes(src: Path, dst: Path, kind: str) -> None:
    shutil.copy(src, dst)
    with h5py.File(dst, "r+") as f:
        g = f[ATTR_GROUP[kind]]
        for i in range(3000):
            g.attrs[f"k{i}"] = i


def _lwppr_dims(src: Path, dst: Path, kind: str) -> None:
    shutil.copy(src, dst)
    with h5py.File(dst, "r+") as f:
        g = f["/regressors/0"] if kind == "prim" else f["/"]
        g.attrs["n_features_in"] = np.int64(100_000)  # 8 RFs of 4 dx^2 doubles: 2.6 TB


@pytest.fixture(scope="module")
def hostile(valid, tmp_path_factory) -> dict[str, tuple[str, Path]]:
    """``{case id: (kind, path)}`` for every hostile file."""
    d = tmp_path_factory.mktemp("hostile")
    fifo = d / "fifo"
    os.mkfifo(fifo)
    files: dict[str, tuple[str, Path]] = {}
    for kind, target in TARGET.items():
        for name, edit in EDITS.items():
            if kind == "lwppr" and name in ("huge_contiguous", "gzip_bomb", "huge_shape"):
                target_ = "/output_0/S"  # (K, NS): the row count is free
            else:
                target_ = target
            p = d / f"{kind}-{name}.h5"
            shutil.copy(valid[kind], p)
            with h5py.File(p, "r+") as f:
                _replace(f, target_, edit(valid, fifo))
            files[f"{kind}-{name}"] = (kind, p)
        p = d / f"{kind}-many_attributes.h5"
        _many_attributes(valid[kind], p, kind)
        files[f"{kind}-many_attributes"] = (kind, p)
    for kind in ("prim", "lwppr"):
        p = d / f"{kind}-lwppr_dims.h5"
        _lwppr_dims(valid[kind], p, kind)
        files[f"{kind}-lwppr_dims"] = (kind, p)
    # plain HDF5 (record --h5): t and positions at the root, positions hostile
    for name, edit in EDITS.items():
        p = d / f"plain-{name}.h5"
        with h5py.File(p, "w") as f:
            f["t"] = np.linspace(0, 1, 101)
            f["positions"] = np.zeros((101, 2))
            _replace(f, "/positions", edit(valid, fifo))
        files[f"plain-{name}"] = ("plain", p)
    # npz: a .npy header declaring 10^12 rows (no data), and a zip bomb
    p = d / "huge_header.npz"
    with zipfile.ZipFile(p, "w") as zf:
        zf.writestr("t.npy", _npy_bytes(np.linspace(0, 1, 101)))
        header = np.lib.format.header_data_from_array_1_0(np.zeros((2, 2)))
        header["shape"] = (10**12, 2)
        with zf.open("positions.npy", "w") as fh:
            np.lib.format.write_array_header_1_0(fh, header)
    files["npz-huge_header"] = ("npz", p)
    p = d / "bomb.npz"
    n = 20_000_000  # 160 MB of zeros, ~160 KB compressed; refused below a 64 MB limit
    with zipfile.ZipFile(p, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("t.npy", _npy_bytes(np.linspace(0, 1, 101)))
        zf.writestr("positions.npy", _npy_bytes(np.zeros(n)), compresslevel=1)
    files["npz-bomb"] = ("npz", p)
    # CSV-like inputs that never end or are mostly holes
    files["fifo"] = ("any", fifo)
    files["dev_zero"] = ("any", Path("/dev/zero"))
    p = d / "sparse.csv"
    with open(p, "w") as fh:
        fh.write("t,a\n0,0\n1,1\n")
    os.truncate(p, 8 << 30)
    files["sparse_csv"] = ("csv", p)
    return files


def _npy_bytes(a: np.ndarray) -> bytes:
    import io

    buf = io.BytesIO()
    np.save(buf, a)
    return buf.getvalue()


# -------------------------------------------------------------------- the command lines


def _commands(kind: str, path: Path, out: Path) -> dict[str, list[str]]:
    p = str(path)
    if kind == "npz":
        return {"record": ["record", "--npz", p, "-o", str(out / "d.h5")]}
    if kind == "csv":
        return {"record": ["record", "--csv", p, "-o", str(out / "d.h5")]}
    cmds = {
        "info": ["info", p],
        "record-h5": ["record", "--h5", p, "-o", str(out / "d.h5")],
        "fit": ["fit", p, "-o", str(out / "p.h5")],
        "replay": ["replay", p, "-o", str(out / "r.h5"), "--csv", str(out / "r.csv")],
        "view": ["view", p, "--rrd", str(out / "v.rrd")],
        "append": ["record", "--h5", p, "--append", "--name", "x", "-o", str(out / "d.h5")],
    }
    if kind == "any":
        cmds["record-csv"] = ["record", "--csv", p, "-o", str(out / "d.h5")]
        cmds["record-npz"] = ["record", "--npz", p, "-o", str(out / "d.h5")]
        cmds["demo"] = ["demo", "--demo", p, "--out", str(out / "demo"), "--balls", "1"]
    if kind == "demo":
        cmds["demo"] = ["demo", "--demo", p, "--out", str(out / "demo"), "--balls", "1"]
    return cmds


def _run_driver(cases: list[dict], tmp: Path) -> dict[str, dict]:
    (tmp / "cases.json").write_text(json.dumps(cases))
    results = tmp / "results.json"
    env = dict(os.environ, MUJOCO_GL="egl", OMP_NUM_THREADS="1", NUMBA_NUM_THREADS="1")
    env.pop("DMP_LWPPR_MAX_BYTES", None)
    try:
        subprocess.run(
            [sys.executable, str(DRIVER), str(tmp / "cases.json"), str(results), str(MAX_AS)],
            capture_output=True, text=True, timeout=120, env=env,
        )  # fmt: skip
    except subprocess.TimeoutExpired:
        pass  # a case hung: the cases after it are reported missing
    return {r["id"]: r for r in json.loads(results.read_text())} if results.exists() else {}


def test_every_subcommand_refuses_every_hostile_file(hostile, tmp_path):
    cases, outs = [], {}
    for fid, (kind, path) in sorted(hostile.items()):
        for cmd in _commands(kind, path, tmp_path):
            cid = f"{fid}:{cmd}"
            out = tmp_path / f"out{len(cases)}"
            out.mkdir()
            argv = _commands(kind, path, out)[cmd]
            env = {"DMP_LWPPR_MAX_BYTES": "64M"} if fid == "npz-bomb" else {}
            cases.append({"id": cid, "argv": argv, "env": env})
            outs[cid] = out
    results = _run_driver(cases, tmp_path)
    failures = []
    for case in cases:
        cid = case["id"]
        r = results.get(cid)
        if r is None:
            failures.append(f"{cid}: the driver died before it (memory or time)")
            continue
        lines = r["stderr"].strip().splitlines()
        written = sorted(p.name for p in outs[cid].iterdir())
        problem = []
        if r["crash"]:
            problem.append(f"raised {r['crash'][:300]}")
        if r["rc"] != 2:
            problem.append(f"exit {r['rc']}")
        if len(lines) != 1 or not lines[0].startswith("dmp-lwppr: error: "):
            problem.append(f"stderr {r['stderr'][:300]!r}")
        if r["stdout"]:
            problem.append(f"stdout {r['stdout'][:200]!r}")
        if written:
            problem.append(f"wrote {written}")
        if r["seconds"] > 10:
            problem.append(f"took {r['seconds']:.1f} s")
        if problem:
            failures.append(f"{cid}: " + "; ".join(problem))
    assert not failures, f"{len(failures)} of {len(cases)} cases:\n" + "\n".join(failures)


# ------------------------------------------------------------------ the Python loaders

LOADERS = {
    "demo": [Demonstration.load, load_demonstrations, from_h5],
    "prim": [Primitive.load],
    "roll": [Trajectory.load, from_h5],
    "lwppr": [LWPPR.load],
    "plain": [from_h5],
}


def test_every_loader_refuses_every_hostile_file(hostile):
    checked = 0
    for fid, (kind, path) in hostile.items():
        if kind not in LOADERS or "fifo" in fid:  # FIFO cases: in the subprocess test
            continue
        for load in LOADERS[kind]:
            with pytest.raises(FileFormatError) as info:
                load(path)
            assert str(path) in str(info.value), (fid, str(info.value))
            checked += 1
    for fid in ("npz-huge_header",):
        with pytest.raises(FileFormatError, match="declares"):
            from_npz(hostile[fid][1])
    for fid in ("sparse_csv", "dev_zero"):
        with pytest.raises(FileFormatError, match=str(hostile[fid][1])):
            from_csv(hostile[fid][1])
    assert checked >= 40


def test_messages_name_the_field_and_value(hostile):
    msgs = {}
    for fid in ("demo-external_link", "demo-virtual_dataset", "demo-external_storage",
                "demo-huge_shape", "demo-many_attributes", "lwppr-lwppr_dims",
                "demo-soft_link_to_other_file"):  # fmt: skip
        with pytest.raises(FileFormatError) as info:
            Demonstration.load(hostile[fid][1]) if fid.startswith("demo") else LWPPR.load(
                hostile[fid][1]
            )
        msgs[fid] = str(info.value)
    assert "external link" in msgs["demo-external_link"]
    assert "secret.h5" in msgs["demo-external_link"]
    assert "virtual dataset" in msgs["demo-virtual_dataset"]
    assert "external file" in msgs["demo-external_storage"]
    assert "/demonstrations/demo/positions" in msgs["demo-huge_shape"]
    assert "--max-bytes" in msgs["demo-huge_shape"]
    assert "3001 attributes" in msgs["demo-many_attributes"]
    assert "n_features_in" in msgs["lwppr-lwppr_dims"]
    assert "elsewhere" in msgs["demo-soft_link_to_other_file"]


def test_the_limit_can_be_raised(valid, tmp_path, monkeypatch):
    """A large file within a raised limit loads; the same file is refused below it."""
    t = np.linspace(0, 1, 200_001)
    Demonstration(t, np.zeros((t.size, 4)), list("abcd")).save(tmp_path / "big.h5")
    monkeypatch.setenv("DMP_LWPPR_MAX_BYTES", "4M")
    with pytest.raises(FileFormatError, match="above the limit of 4 MiB"):
        Demonstration.load(tmp_path / "big.h5")
    monkeypatch.setenv("DMP_LWPPR_MAX_BYTES", "64M")
    assert Demonstration.load(tmp_path / "big.h5").n_samples == t.size
    from dmp_lwppr.cli import main

    monkeypatch.delenv("DMP_LWPPR_MAX_BYTES")
    assert main(["info", str(tmp_path / "big.h5"), "--max-bytes", "4M"]) == 2
    assert main(["info", str(tmp_path / "big.h5"), "--max-bytes", "64M"]) == 0
