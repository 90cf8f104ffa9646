"""Hostile inputs, concurrent builds (issue 20, item 3): a build holds an exclusive lock on its
output for its whole life; a second build of the same --out is refused at once with one clear
line naming the first one's pid, never mixes its results in, and never dies of a traceback.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

from lookup import open_table
from tablegen.cli import main
from tablegen.table.output import BuildLockedError, OutputLock, lock_path

ROOT = Path(__file__).resolve().parents[1]


def tiny_config(gauge: float = 1.435):
    from tablegen.contact.placement import Placement
    from tablegen.profiles import load
    from tablegen.table.build import BuildConfig
    from tablegen.table.grid import Axis, CreepGrid, PoseGrid

    return BuildConfig(
        wheel=load("S1002"), rail=load("UIC60"), placement=Placement(gauge=gauge),
        pose=PoseGrid(Axis("ty", -1e-3, 1e-3, 1e-3), Axis("roll", 0, 0, 1), Axis("yaw", 0, 0, 1)),
        creep=CreepGrid(n_ab=2, n_s=3, n_t=2, n_sigma=3), nx=8, ny=8, wheelset_y_step=1e-3)


def _python(code: str) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get(
        "PYTHONPATH", "")])}
    return subprocess.Popen([sys.executable, "-c", code], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def _wait_for(path: Path, proc: subprocess.Popen, seconds: float = 60.0) -> None:
    deadline = time.time() + seconds
    while not path.exists():
        assert proc.poll() is None, proc.communicate()
        assert time.time() < deadline, f"{path} never appeared"
        time.sleep(0.02)


@pytest.fixture
def holder(tmp_path):
    """A process holding the lock of tmp_path/t.zarr (as a running build does)."""
    out = tmp_path / "t.zarr"
    proc = _python("import sys, time\n"
                   "from tablegen.table.output import OutputLock\n"
                   f"lock = OutputLock({str(out)!r}); lock.acquire()\n"
                   "print('locked', flush=True); time.sleep(120)\n")
    assert proc.stdout.readline().strip() == "locked", proc.stderr.read()
    yield out, proc
    if proc.poll() is None:
        proc.kill()
    proc.communicate()


def test_a_second_build_is_refused_naming_the_first_ones_pid(holder):
    from tablegen.table.build import build

    out, proc = holder
    with pytest.raises(BuildLockedError, match=f"pid {proc.pid}"):
        build(tiny_config(), out, progress=False, force=True)
    assert not out.exists() and not Path(str(out) + ".work").exists()  # nothing written


def test_the_cli_refusal_is_one_line(holder):
    out, proc = holder
    res = CliRunner().invoke(main, ["build", "S1002", "UIC60", "--quick", "--workers", "1",
                                    "--no-progress", "--out", str(out), "--force"])
    assert res.exit_code == 1 and isinstance(res.exception, SystemExit), res.output
    lines = [line for line in res.output.splitlines() if line.strip()]
    assert len(lines) == 1 and f"pid {proc.pid}" in lines[0] and "another build" in lines[0]


def test_a_killed_builds_lock_is_released_by_the_kernel(holder):
    out, proc = holder
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert lock_path(out).exists()  # the stale file stays...
    with OutputLock(out):  # ...and is simply locked again
        assert f"pid {os.getpid()}" in lock_path(out).read_text()
    assert not lock_path(out).exists()  # removed on release


def test_a_file_that_is_not_a_lock_is_not_overwritten(tmp_path):
    out = tmp_path / "t.zarr"
    lock_path(out).write_text("my notes")
    with pytest.raises(Exception, match="not a tablegen lock file"):
        OutputLock(out).acquire()
    assert lock_path(out).read_text() == "my notes"


def test_concurrent_builds_of_one_output_never_mix(tmp_path):
    """The issue's two cases in one run (a build costs seconds): two identical builds started
    together (once: a FileNotFoundError traceback) give one table and one clear refusal; while
    they run, `... --gauge 1440 --force` on the same --out (once: a "complete", verified table
    labelled gauge 1.435 holding the 1440 build's poses) is refused naming the running build's
    pid; the table is the 1.435 build's, complete and verified."""
    from tablegen.table.build import build

    out = tmp_path / "t.zarr"
    code = ("import sys\n"
            "from tests.test_hostile_concurrency import tiny_config\n"
            "from tablegen.table.build import build\n"
            "from tablegen.errors import TablegenError\n"
            "try:\n"
            f"    build(tiny_config(), {str(out)!r}, progress=False)\n"
            "except TablegenError as exc:\n"
            "    print('refused:', exc); sys.exit(3)\n")
    procs = [_python(code) for _ in range(2)]
    _wait_for(lock_path(out), procs[0])
    with pytest.raises(BuildLockedError, match="another build [(]pid [0-9]+") as info:
        build(tiny_config(gauge=1.44), out, progress=False, force=True)
    assert any(f"pid {p.pid}" in str(info.value) for p in procs)
    results = [(p.wait(180), *p.communicate()) for p in procs]
    assert sorted(r[0] for r in results) == [0, 3], results  # one table, one clear refusal
    refused = next(r for r in results if r[0] == 3)
    assert "Traceback" not in refused[2] and "refused:" in refused[1]
    table = open_table(out)
    assert table.attrs["complete"] is True
    assert table.attrs["placement"]["gauge"] == pytest.approx(1.435)
    assert not lock_path(out).exists()


def test_two_spellings_of_one_output_share_one_lock(tmp_path):
    real = tmp_path / "real"
    real.mkdir()
    (tmp_path / "link").symlink_to(real)
    with OutputLock(real / "t.zarr"):
        for other in (tmp_path / "link" / "t.zarr", real / "." / "t.zarr"):
            with pytest.raises(BuildLockedError, match=f"pid {os.getpid()}"):
                OutputLock(other).acquire()


def test_a_file_system_without_flock_warns_and_builds(tmp_path, monkeypatch):
    import errno
    import fcntl

    def no_flock(fd, op):
        raise OSError(errno.ENOLCK, "No locks available")

    monkeypatch.setattr(fcntl, "flock", no_flock)
    with pytest.warns(RuntimeWarning, match="cannot lock files"):
        with OutputLock(tmp_path / "t.zarr"):
            pass
    assert not lock_path(tmp_path / "t.zarr").exists()


# -- found by this campaign in tablegen/table/build.py, fixed there ------------------------------
def test_a_truncated_work_identity_is_a_build_error_not_a_traceback(tmp_path):
    from tablegen.table.build import BuildError, _attributes, build
    from tablegen.table.writer import TableWriter

    out = tmp_path / "t.zarr"
    config = tiny_config()
    TableWriter.create(out, attrs=_attributes(config, config.identity())).close()
    work = Path(str(out) + ".work")
    work.mkdir()
    (work / "config.json").write_text('{"ident')  # killed mid-write
    with pytest.raises(BuildError, match="--force"):
        build(config, out, resume=True, progress=False)


def test_a_one_node_ty_axis_gives_a_wheelset_axis_of_two_nodes_at_least():
    from dataclasses import replace

    from tablegen.table.build import _wheelset_y
    from tablegen.table.grid import Axis, PoseGrid

    config = tiny_config()
    one = PoseGrid(Axis("ty", 0, 0, 1), config.pose.roll, config.pose.yaw)
    assert _wheelset_y(replace(config, pose=one)).size >= 2
