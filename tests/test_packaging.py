"""The wheel carries everything the generator needs: an installed package finds its profiles.

Builds the project's wheel (no network: the pinned setuptools of the venv, no isolation),
unpacks it into a folder of its own and runs the profile library from there, in another working
directory, so nothing of the source checkout can stand in for a missing file.
"""

import json
import subprocess
import sys
import zipfile
from pathlib import Path

_ROOT = Path(__file__).resolve().parents[1]


def test_installed_wheel_lists_and_loads_the_profile_library_from_any_folder(tmp_path):
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation",
                    "-q", "-w", str(tmp_path / "dist"), str(_ROOT)], check=True,
                   capture_output=True)
    (wheel,) = (tmp_path / "dist").glob("wheelrail_tables-*.whl")
    packed = set(zipfile.ZipFile(wheel).namelist())
    index = json.loads((_ROOT / "profiles" / "library.json").read_text())
    entries = {k: e for k, e in index.items() if not k.startswith("_")}
    files = {e["file"] for e in entries.values()}
    assert {f"tablegen/library/{f}" for f in files | {"library.json"}} <= packed
    assert {"lookup/lookup.h", "tablegen/data/kalker_cij.csv"} <= packed

    site = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(site)
    code = ("import tablegen.profiles as p\n"
            f"assert p.LIBRARY_DIR == __import__('pathlib').Path({str(site)!r}) / 'tablegen' / "
            "'library', p.LIBRARY_DIR\n"
            "names = p.available()\n"
            "assert {'S1002', 'UIC60'} <= set(names), names\n"
            "w = [p.load(n) for n in names]\n"
            "print(len(w), w[names.index('S1002')].kind)\n")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    res = subprocess.run([sys.executable, "-c", code], cwd=elsewhere, capture_output=True,
                         text=True, env={"PYTHONPATH": str(site), "PATH": "/usr/bin:/bin"})
    assert res.returncode == 0, res.stdout + res.stderr
    assert res.stdout.split() == [str(len(entries)), "wheel"]
