"""The runtime stays small: `lookup` imports neither the generator nor plotting/analysis libs."""

import subprocess
import sys


def test_lookup_imports_without_tablegen_matplotlib_xarray_dask():
    # (scipy is not listed: numba itself imports it when it is installed.)
    code = (
        "import sys, lookup, lookup.table, lookup.kernels, lookup.kinematics\n"
        "bad = sorted(m for m in sys.modules if m.split('.')[0] in "
        "('tablegen', 'matplotlib', 'xarray', 'dask'))\n"
        "print(bad)\n"
        "sys.exit(1 if bad else 0)\n"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert res.returncode == 0, res.stdout + res.stderr


_BLOCKER = """
import importlib.abc, sys

class Unavailable(importlib.abc.MetaPathFinder):
    # What a dynamics code that only reads tables may lack: the generator and its libraries.
    NAMES = ("tablegen", "dask", "distributed", "matplotlib", "click", "tqdm", "scipy",
             "xarray")

    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in self.NAMES:
            raise ModuleNotFoundError(f"No module named {name!r} (blocked by the test)")
        return None

sys.meta_path.insert(0, Unavailable())
"""


def test_runtime_opens_and_evaluates_a_table_without_the_generator_libraries(quick_table):
    # lookup with tablegen, dask, matplotlib, click, tqdm, scipy and xarray unimportable: a
    # table opens (verified), and geometry, creep and forces are served; the forces satisfy
    # the load balance sum N_k = N, which a broken runtime would not.
    code = _BLOCKER + (
        "import numpy as np, lookup\n"
        f"t = lookup.open_table({str(quick_table)!r})\n"
        "geo = t.geometry(0.002, 0.0, 0.0)\n"
        "c = t.creep(1.0, 0.5, 0.2, 0.0)\n"
        "r = t.forces(0.002, 0.0, 0.0, xi=1e-3, eta=0.0, phi=0.0, mu=0.3, N=60e3)\n"
        "n = np.where(r['valid'], r['N'], 0.0).sum()\n"
        "assert abs(n - 60e3) < 1e-6 * 60e3, n\n"
        "assert np.all(np.isfinite(np.asarray(c.fx)))\n"
        "bad = sorted(m for m in sys.modules if m.split('.')[0] in Unavailable.NAMES)\n"
        "print('ok', bad)\n"
        "sys.exit(1 if bad else 0)\n"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert res.returncode == 0 and res.stdout.startswith("ok"), res.stdout + res.stderr
