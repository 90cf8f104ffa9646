"""tablegen bench runs and reports every field (speed is measured, never asserted here)."""

from __future__ import annotations

import json

from click.testing import CliRunner

from lookup import open_table
from tablegen.bench import (
    BENCH_FIELDS,
    COLD_BYTES_MAX,
    RATIOS,
    bench_table,
    cold_copies,
    format_bench,
    host_caches,
)
from tablegen.cli import main


def test_bench_reports_every_measurement(quick_table):
    r = bench_table(open_table(quick_table), n=2000, repeat=1, build_poses=2)
    assert set(r["seconds"]) == set(BENCH_FIELDS) - {"memory"}
    assert all(v > 0 for v in r["seconds"].values())
    assert r["memory"] > 0
    assert set(r["ratios"]) == set(RATIOS)
    assert r["cold_working_set"]["forces_contact_cold"] == (
        r["cold_copies"]["forces_contact_cold"] * r["memory"])
    assert min(r["cold_copies"].values()) >= 2
    text = format_bench(r)
    assert "L3" in text or "caches unknown" in text
    for description in BENCH_FIELDS.values():
        assert description in text


def test_bench_cli_json(quick_table, tmp_path):
    out = tmp_path / "bench.json"
    res = CliRunner().invoke(main, ["bench", str(quick_table), "--queries", "2000",
                                    "--json", str(out)])
    assert res.exit_code == 0, res.output
    assert "creep table lookup per query" in res.output
    r = json.loads(out.read_text())
    assert set(r["seconds"]) == set(BENCH_FIELDS) - {"memory"}


def test_host_caches_reads_the_sizes_lscpu_reads(tmp_path):
    """The data and unified caches of sysfs' cache index folders, in bytes by name; the
    instruction cache and unreadable sizes are left out; no folders, no caches."""
    entries = {"index0": ("1", "Data", "32K"), "index1": ("1", "Instruction", "32K"),
               "index2": ("2", "Unified", "512K"), "index3": ("3", "Unified", "32768K"),
               "index4": ("4", "Unified", "n/a")}
    for name, (level, kind, size) in entries.items():
        d = tmp_path / name
        d.mkdir()
        (d / "level").write_text(level + "\n")
        (d / "type").write_text(kind + "\n")
        (d / "size").write_text(size + "\n")
    assert host_caches(tmp_path) == {"L1d": 32 * 2**10, "L2": 512 * 2**10, "L3": 32 * 2**20}
    assert host_caches(tmp_path / "absent") == {}


def test_cold_copies_hold_twice_the_l3_in_what_the_kernel_reads():
    mib = 2**20
    for read, table, l3 in ((8 * mib, 51 * mib, 32 * mib), (51 * mib, 51 * mib, 32 * mib),
                            (1 * mib, 2 * mib, 480 * mib)):
        k = cold_copies(read, table, l3)
        assert k * read >= 2 * l3 and (k - 2) * read < 2 * l3
        assert k * table <= COLD_BYTES_MAX
    assert cold_copies(8 * mib, 51 * mib, None) == 2  # the L3 unknown
    k = cold_copies(8 * mib, 51 * mib, 480 * mib)  # capped by the copies' bytes
    assert k == COLD_BYTES_MAX // (51 * mib) and k * 8 * mib < 2 * 480 * mib
