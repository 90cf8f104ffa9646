"""`tablegen check` of a `--quick` table: said to be one, the quick sample counts, the
quick-table targets; its progress in a log without carriage returns."""

from __future__ import annotations

import json

from click.testing import CliRunner

from lookup import open_table
from tablegen.check import QUICK_SAMPLES, QUICK_TARGETS, TARGETS, check_table, is_quick
from tablegen.cli import main
from tablegen.profiles import load
from tablegen.table.build import BuildConfig
from tablegen.table.grid import DEFAULT_POSE, QUICK_CREEP, QUICK_POSE


def test_only_the_quick_grids_make_a_quick_table():
    def attrs(pose, creep):
        return BuildConfig(wheel=load("S1002"), rail=load("UIC60"), pose=pose,
                           creep=creep).describe()

    assert is_quick(attrs(QUICK_POSE, QUICK_CREEP))
    assert not is_quick(attrs(DEFAULT_POSE, QUICK_CREEP))
    assert not is_quick(BuildConfig(wheel=load("S1002"), rail=load("UIC60"),
                                    pose=QUICK_POSE).describe())
    # a quick table is held to looser creep and end-to-end targets, and to none of issue 17's
    assert QUICK_TARGETS.keys() < TARGETS.keys()
    assert all(QUICK_TARGETS[k] > TARGETS[k] for k in QUICK_TARGETS)


def test_check_of_a_quick_table_reports_the_quick_targets(tmp_path, quick_table):
    out = tmp_path / "check.json"
    res = CliRunner().invoke(main, ["check", str(quick_table), "--samples", "80",
                                    "--exact-samples", "4", "--json", str(out)])
    assert res.exit_code == 0, res.output
    assert "QUICK TABLE (built with --quick" in res.stdout
    assert "targets (quick table):" in res.stdout
    result = json.loads(out.read_text())
    assert result["quick"] is True
    assert {k: v["target"] for k, v in result["targets"].items()} == QUICK_TARGETS
    # every section's progress, as whole lines (stderr is not a terminal here)
    assert "\r" not in res.stderr
    for section in ("creep", "creep vs exact theory", "pose", "pose_near_jumps", "end_to_end",
                    "near_jumps"):
        assert f"check {section}: started" in res.stderr, res.stderr


def test_a_quick_table_gets_the_quick_sample_count(quick_table):
    result = check_table(open_table(quick_table), end_to_end_samples=0, exact_samples=0)
    assert result["creep"]["force"]["n"] == QUICK_SAMPLES


def test_check_help_states_the_defaults_it_uses():
    """The CLI's help hard-codes the check's default sample counts (it must not import the
    check's numerical modules): they are the constants `check_table` uses."""
    from click.testing import CliRunner

    from tablegen.check import (
        DEFAULT_SAMPLES,
        EXACT_SAMPLES,
        QUICK_EXACT_SAMPLES,
        QUICK_SAMPLES,
        QUICK_SWEEP_POINTS,
        SWEEP_POINTS,
    )
    from tablegen.cli import main

    text = " ".join(CliRunner().invoke(main, ["check", "--help"]).output.split())
    for a, b in ((DEFAULT_SAMPLES, QUICK_SAMPLES), (EXACT_SAMPLES, QUICK_EXACT_SAMPLES),
                 (SWEEP_POINTS, QUICK_SWEEP_POINTS)):
        assert f"[default: {a}, {b} for a --quick table]" in text
