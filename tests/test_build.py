"""Table builder: content equals the direct path, formats agree, parallel/dask/resume are exact."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

import lookup
from lookup import format as fmt
from lookup.similarity import creep_from_coordinates, magnitude_axis
from tablegen.cli import main
from tablegen.contact.placement import Placement
from tablegen.mechanics.direct import Material, pose_contacts
from tablegen.mechanics.fastsim import fastsim_normalised
from tablegen.profiles import load
from tablegen.table.build import BuildConfig, BuildError, build
from tablegen.table.grid import (
    DEFAULT_POSE,
    FASTSIM_SPIN_KINK,
    MM,
    MRAD,
    QUICK_POSE,
    Axis,
    CreepGrid,
    PoseGrid,
)

TINY_POSE = PoseGrid(ty=Axis("ty", -8 * MM, 8 * MM, 2 * MM),
                     roll=Axis("roll", -2 * MRAD, 2 * MRAD, 2 * MRAD),
                     yaw=Axis("yaw", 0.0, 10 * MRAD, 10 * MRAD), shear=0.46)
TINY_CREEP = CreepGrid(n_ab=3, n_s=5, n_t=3, n_sigma=5)


def tiny_config(**kw) -> BuildConfig:
    return BuildConfig(wheel=load("S1002"), rail=load("UIC60"), pose=TINY_POSE, creep=TINY_CREEP,
                       nx=16, ny=16, wheelset_y_step=0.5 * MM, **kw)


@pytest.fixture(scope="module")
def tiny_table(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("build") / "tiny.zarr"
    build(tiny_config(), out, progress=False)
    return out


def _arrays(path: Path) -> dict[str, np.ndarray]:
    """Every array of a complete (validated) table, read straight from its container."""
    t = lookup.open_table(path)
    if t.storage == "zarr":
        import zarr

        g = zarr.open_group(path, mode="r")
        return {name: g[name][...] for name in t.attrs["manifest"]}
    import h5py

    with h5py.File(path, "r") as f:  # text (creep/component) as str, not bytes
        return {name: (f[name].asstr() if h5py.check_string_dtype(f[name].dtype) else f[name])[
            ...] for name in t.attrs["manifest"]}


def test_attributes_and_completion_marker(tiny_table):
    attrs = fmt.read_root_attrs(tiny_table)
    assert attrs["complete"] is True
    assert attrs["format_version"] == fmt.FORMAT_VERSION
    assert attrs["wheel"] == "S1002" and attrs["rail"] == "UIC60"
    assert len(attrs["wheel_sha256"]) == 64
    assert attrs["placement"]["gauge"] == pytest.approx(1.435)
    assert attrs["material"]["G"] == pytest.approx(2.1e11 / 2.56)
    assert attrs["fastsim"] == {"scheme": "midpoint", "bound": "parabolic", "nx": 16, "ny": 16,
                                "grid": "adaptive"}
    assert "rail on the wheel" in attrs["sign_convention"]
    assert attrs["units"]["pose/gap"] == "m"
    assert set(fmt.RUNTIME_ARRAYS) <= set(attrs["manifest"])


def test_kalker_group_spans_every_contact_and_holds_kalkers_coefficients(tiny_table):
    """kalker/ is uniform in ln(a/b), covers the creep axis and every valid contact's a/b (so
    the forces never clamp it), holds Kalker's c_ij at its nodes, and interpolates the pose
    table's own c_ij (exact Kalker at each contact) to 1e-5."""
    from tablegen.mechanics.kalker import creep_coefficients

    arr = _arrays(tiny_table)
    x = arr["kalker/log_ab"]
    assert np.allclose(np.diff(x), x[1] - x[0], rtol=1e-9, atol=0)
    held = arr["pose/valid"] != fmt.VALID_NONE  # contacts and values continued from them
    assert x[0] <= min(np.log(arr["pose/a_over_b"][held]).min(), arr["creep/log_ab"][0])
    assert x[-1] >= max(np.log(arr["pose/a_over_b"][held]).max(), arr["creep/log_ab"][-1])
    valid = arr["pose/valid"] == fmt.VALID_CONTACT
    lab = np.log(arr["pose/a_over_b"][valid])
    c = creep_coefficients(np.exp(x), Material().nu)
    for name in ("c11", "c22", "c23"):
        np.testing.assert_array_equal(arr[f"kalker/{name}"], getattr(c, name))
    got = lookup.open_table(tiny_table).kalker(np.exp(lab))
    for name in ("c11", "c22", "c23"):
        np.testing.assert_allclose(got[name], arr[f"pose/{name}"][valid], rtol=1e-5,
                                   err_msg=name)


def test_node_values_equal_direct_path(tiny_table):
    """A table node holds exactly what the direct search/Hertz/Kalker returns at that pose."""
    arr = _arrays(tiny_table)
    u, roll, yaw = (arr[f"pose/{n}"] for n in ("ty_eff", "roll", "yaw"))
    shear = fmt.read_root_attrs(tiny_table)["pose_shear"]
    i, j, k = 7, 0, 1  # ty_eff = +4 mm, roll = -2 mrad, yaw = 10 mrad
    ty = u - shear * roll[j]  # the roll line's poses: ty = ty_eff - shear roll = 4.92 mm at i
    assert shear == TINY_POSE.shear > 0 and np.isclose(ty[i], 4.92e-3)
    w, r = load("S1002"), load("UIC60")
    # The builder's task is one ty line: the same call gives bit-identical values ...
    line = pose_contacts(w, r, ty, np.full(ty.size, roll[j]), np.full(ty.size, yaw[k]),
                         Placement(), Material())
    # ... and a single-pose call agrees to rounding (vectorised reductions differ in the last bit).
    single = pose_contacts(w, r, ty[[i]], roll[[j]], yaw[[k]], Placement(), Material())
    for name in ("gap", "y_wheel", "gamma", "r", "a1", "b1", "k_hertz", "c11", "c23"):
        stored = arr[f"pose/{name}"][i, j, k]
        stored = np.sort(stored[arr["pose/valid"][i, j, k] == fmt.VALID_CONTACT])
        # the stored gap is the clearance gap - dz (smooth through the contact jumps)
        dz = (line["dz"][i], single["dz"][0]) if name == "gap" else (0.0, 0.0)
        for d, exact in ((line[name][i] - dz[0], True), (single[name][0] - dz[1], False)):
            d = np.sort(d[np.isfinite(d)])
            if exact:
                assert np.array_equal(stored, d), name
            else:
                np.testing.assert_allclose(stored, d, rtol=1e-12, atol=1e-15, err_msg=name)
    # The creep table node equals the direct normalised FASTSIM at the unmapped creepages.
    F, lab = arr["creep/F"], arr["creep/log_ab"]
    attrs = fmt.read_root_attrs(tiny_table)
    j = attrs["creep_s_split"]
    cmap = tuple(attrs[k] for k in ("creep_scale", "creep_spin_exponent",
                                    "creep_magnitude_exponent", "creep_s_power")) + (
        arr["creep/s"][j], attrs["creep_s_warp"])
    # a FASTSIM table's map: spin weight (a/b)^0.75 above a/b = 1, the magnitude's (a/b)^1,
    # s power 4/3, FASTSIM's spin kink at the split node (of 5 s nodes, the nearest to 0.4),
    # the s axis warped about it (strength 2)
    assert cmap[1:4] == (0.75, 1.0, 4.0 / 3.0) and cmap[5] == 2.0
    assert j == 2
    assert magnitude_axis(FASTSIM_SPIN_KINK, cmap[0], cmap[3]) == pytest.approx(
        arr["creep/s"][j], rel=1e-12)
    # (ln a/b, s, t, sigma) indices; s = 1: sliding; a/b < 1, = 1 and > 1 (the two weights)
    for node in [(1, 2, 1, 1), (2, 4, 2, 0), (0, 1, 1, 1), (2, 2, 1, 3)]:
        s, t, sigma = (arr[f"creep/{n}"][i] for n, i in zip(("s", "t", "sigma"), node[1:],
                                                               strict=True))
        ab = float(np.exp(lab[node[0]]))
        u = creep_from_coordinates(s, t, sigma, ab, cmap)
        ref = fastsim_normalised(*u, ab, nx=16, ny=16, grid="adaptive")
        assert np.array_equal(F[node], np.array(ref))


def test_creep_symmetry_reconstruction(tiny_table):
    """Creepages outside the stored quarter come from the odd and mirror symmetries."""
    t = lookup.open_table(tiny_table)
    lab = t.log_ab
    for ab, node, signs in [(float(np.exp(lab[1])), (0.5, 0.5, -0.5), (-1, 1, -1)),
                            (float(np.exp(lab[1])), (0.25, 1.0, 0.5), (1, -1, 1)),
                            (float(np.exp(lab[1])), (0.75, 0.0, 0.0), (-1, -1, 1)),
                            (float(np.exp(lab[0])), (0.5, 0.5, -0.5), (1, -1, -1)),
                            (float(np.exp(lab[2])), (0.5, 0.5, -0.5), (1, -1, -1))]:
        u = [sg * v for sg, v in zip(signs, creep_from_coordinates(*node, ab, t.creep_map),
                                     strict=True)]
        got = t.creep(ab, *u)
        ref = fastsim_normalised(*u, ab, nx=16, ny=16, grid="adaptive")
        # at a node: the int16 rounding of the packed block (Table.creep_resolution)
        np.testing.assert_allclose([got.fx, got.fy, got.mz], ref, rtol=0,
                                   atol=t.creep_resolution.max() + 1e-6)
        assert not got.outside


def test_zarr_and_hdf5_hold_identical_data(tiny_table, tmp_path):
    out = tmp_path / "tiny.h5"
    build(tiny_config(), out, fmt_name="hdf5", progress=False)
    a, b = _arrays(tiny_table), _arrays(out)
    assert a.keys() == b.keys()
    for name in a:
        np.testing.assert_array_equal(a[name], b[name], err_msg=name)
    import h5py

    with h5py.File(out, "r") as fh:  # CF: a flag's values have the flag's type
        valid = fh["pose/valid"]
        assert valid.attrs["flag_values"].dtype == valid.dtype == np.uint8
        assert list(valid.attrs["flag_values"]) == [0, 1, 2]


def test_dask_local_cluster_equals_serial(tiny_table, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        out = tmp_path / "dask.zarr"
        build(tiny_config(), out, scheduler=client, progress=False)
    a, b = _arrays(tiny_table), _arrays(out)
    for name in a:
        np.testing.assert_array_equal(a[name], b[name], err_msg=name)


def test_killed_build_is_refused_then_resumed_exactly(tiny_table, tmp_path):
    out = tmp_path / "killed.zarr"
    script = (
        f"import sys; sys.path.insert(0, {str(Path(__file__).parents[1])!r})\n"
        "from tests.test_build import tiny_config\n"
        "from tablegen.table.build import build\n"
        f"build(tiny_config(), {str(out)!r}, progress=False)\n"
    )
    proc = subprocess.Popen([sys.executable, "-c", script])
    work = Path(str(out) + ".work")
    deadline = time.time() + 120
    while time.time() < deadline and len(list(work.glob("pose_*.npz"))) < 2:
        time.sleep(0.05)
    proc.kill()
    proc.wait()
    assert len(list(work.glob("*.npz"))) >= 2, "the build finished or never started"
    with pytest.raises(lookup.TableError, match="incomplete|complete"):
        lookup.open_table(out)
    with pytest.raises(BuildError, match="--resume"):
        build(tiny_config(), out, progress=False)
    summary = build(tiny_config(), out, resume=True, progress=False)
    assert summary.tasks_reused >= 2
    a, b = _arrays(tiny_table), _arrays(out)
    for name in a:
        np.testing.assert_array_equal(a[name], b[name], err_msg=name)


def test_resume_with_other_configuration_is_refused(tmp_path):
    out = tmp_path / "t.zarr"
    work = Path(str(out) + ".work")
    work.mkdir()
    (work / "config.json").write_text('{"identity": "something else"}')
    from tablegen.table.writer import TableWriter

    TableWriter.create(out, attrs={}).close()
    with pytest.raises(BuildError, match="another configuration"):
        build(tiny_config(), out, resume=True, progress=False)


def test_creep_table_is_reused_across_profile_pairs(tiny_table, tmp_path):
    """A second table in the same folder takes the creep table from the cache (it depends on
    neither profiles nor material); its content equals a fresh computation. The first table
    is `tiny_table` (its build left the cache in its folder; copied here with it, instead of
    a third build of the same configuration)."""
    import shutil

    assert list((tiny_table.parent / ".creep-cache").glob("*.npz"))
    shutil.copytree(tiny_table.parent / ".creep-cache", tmp_path / ".creep-cache")
    other = BuildConfig(wheel=load("MBench_S1002"), rail=load("UIC60"), pose=TINY_POSE,
                        creep=TINY_CREEP, nx=16, ny=16, wheelset_y_step=0.5 * MM)
    summary = build(other, tmp_path / "b.zarr", progress=False)
    assert summary.tasks_reused == TINY_CREEP.n_ab
    np.testing.assert_array_equal(_arrays(tmp_path / "b.zarr")["creep/F"],
                                  _arrays(tiny_table)["creep/F"])


def test_complete_table_not_overwritten_without_force(tiny_table):
    with pytest.raises(BuildError, match="--force"):
        build(tiny_config(), tiny_table, progress=False)


def test_xarray_sees_named_dimensions(tiny_table):
    xr = pytest.importorskip("xarray")
    ds = xr.open_zarr(tiny_table, group="pose", consolidated=False)
    assert ds["gap"].dims == ("ty_eff", "roll", "yaw", "slot")
    np.testing.assert_allclose(ds["ty_eff"].values, TINY_POSE.ty_eff())
    assert ds["gap"].attrs["units"] == "m"
    creep = xr.open_zarr(tiny_table, group="creep", consolidated=False)
    assert creep["F"].dims == ("log_ab", "s", "t", "sigma", "component")


def test_cli_quick_build_and_bad_input(tmp_path):
    runner = CliRunner()
    out = tmp_path / "q.zarr"
    res = runner.invoke(main, ["build", "S1002", "UIC60", "--quick", "--out", str(out),
                               "--workers", "1", "--no-progress"])
    assert res.exit_code == 0, res.output
    assert "poses" in res.output and "MB on disk" in res.output
    assert lookup.open_table(out).attrs["complete"] is True
    before = fmt.read_root_attrs(out)["manifest"]
    res = runner.invoke(main, ["build", "S1002", "UIC60", "--quick", "--out", str(out), "--resume"])
    assert res.exit_code == 0 and "nothing to resume" in res.output  # `make demo` run twice
    assert fmt.read_root_attrs(out)["manifest"] == before
    meta = out / "zarr.json"  # a complete table an older tablegen wrote: rebuild, not "done"
    doc = json.loads(meta.read_text())
    doc["attributes"]["format_version"] = fmt.FORMAT_VERSION - 1
    meta.write_text(json.dumps(doc))
    res = runner.invoke(main, ["build", "S1002", "UIC60", "--quick", "--out", str(out), "--resume"])
    assert res.exit_code == 1 and f"format_version {fmt.FORMAT_VERSION - 1}" in res.output
    assert "--force" in res.output and "nothing to resume" not in res.output
    res = runner.invoke(main, ["build", "S1002", "NOPE", "--quick", "--out", str(tmp_path / "x")])
    assert res.exit_code != 0 and "UIC60" in res.output  # lists what exists
    res = runner.invoke(main, ["build", "S1002", "UIC60", "--ty", "5:-5:1",
                               "--out", str(tmp_path / "y")])
    assert res.exit_code != 0 and "inverted" in res.output
    res = runner.invoke(main, ["build", "S1002", "UIC60", "--ty", "-10:10:0.0001",
                               "--roll", "-50:50:0.01", "--out", str(tmp_path / "z")])
    assert res.exit_code != 0 and "GiB" in res.output


def test_the_sheared_axis_holds_the_box_at_every_roll_on_the_ty_nodes():
    """PoseGrid.ty_eff extends ty's nodes by whole steps (the same doubles: the centred pose
    stays a node) until ty_eff - shear roll covers the box at every roll node; the defaults'
    shear is the default placement's r0."""
    assert DEFAULT_POSE.shear == QUICK_POSE.shear == Placement().r0
    for grid in (DEFAULT_POSE, QUICK_POSE, TINY_POSE):
        u, ty = grid.ty_eff(), grid.ty.values()
        i = int(np.flatnonzero(u == ty[0])[0])
        assert np.array_equal(u[i:i + ty.size], ty)
        assert np.allclose(np.diff(u), grid.ty.step, rtol=1e-9, atol=0)
        for r in grid.roll.values():
            nodes = grid.ty_nodes(float(r))
            assert nodes[0] <= ty[0] + 1e-15 and nodes[-1] >= ty[-1] - 1e-15
        # and no further than one step beyond the box at the extreme rolls
        k = grid.shear * np.array([grid.roll.values()[0], grid.roll.values()[-1]])
        assert u[0] > ty[0] + k.min() - grid.ty.step and u[-1] < ty[-1] + k.max() + grid.ty.step


def _failing_task() -> None:
    raise ValueError("this task failed")


def _slow_task(path: str) -> int:
    time.sleep(0.3)
    Path(path).touch()
    return 1


def test_a_failed_task_stops_a_parallel_build_at_once(tmp_path):
    """A task that raises in the process pool is reported when it fails, and the tasks still
    queued are cancelled, not run first (the pool's exit waited for all of them: a failing
    exact creep task surfaced only after the whole creep phase)."""
    from tablegen.table.build import _Runner

    tasks = [("fail", _failing_task, ())] + [(f"slow{i}", _slow_task, (str(tmp_path / str(i)),))
                                             for i in range(40)]
    with pytest.raises(ValueError, match="this task failed"):
        for _ in _Runner(2, None).run(tasks):
            pass
    assert len(list(tmp_path.iterdir())) < 10  # the few the pool had handed out already


def test_a_failed_task_stops_a_dask_build_at_once(tmp_path):
    """The same on a dask cluster: the failure is reported when it happens and the tasks not
    yet run are cancelled on the cluster (they ran on, after the build had stopped)."""
    distributed = pytest.importorskip("distributed")
    from tablegen.table.build import _Runner

    tasks = [("fail", _failing_task, ())] + [(f"slow{i}", _slow_task, (str(tmp_path / str(i)),))
                                             for i in range(40)]
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        with pytest.raises(ValueError, match="this task failed"):
            for _ in _Runner(2, client).run(tasks):
                pass
        time.sleep(3.0)  # ten tasks' time on the two workers, had they run on
    assert len(list(tmp_path.iterdir())) < 10
