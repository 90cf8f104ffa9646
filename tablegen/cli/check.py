"""`tablegen check`, `bench`, `plot`, `info`: click layers over check, bench, plots and lookup."""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

import click

from tablegen.cli.paths import SafePath


def _open(path: Path):
    from lookup import TableError, open_table

    try:
        return open_table(path)
    except (TableError, OSError) as exc:
        raise click.ClickException(f"cannot open table {path}: {exc}") from None


def _writable(path: Path | None, option: str, folder: bool = False) -> None:
    """Refuse an output path that cannot be written (a file where a folder is needed, a
    read-only folder, a name too long) before any work is done: one-line message."""
    if path is None:
        return
    from tablegen.table.output import check_writable

    if folder and path.exists() and not path.is_dir():
        raise click.ClickException(f"cannot write {option} {path}: it is a file, not a folder")
    check_writable(path / "figure.png" if folder else path, option)  # BuildError: a message
    if not folder and path.is_dir():
        raise click.ClickException(f"cannot write {option} {path}: it is a folder")


_TABLE = click.argument("table", type=SafePath(exists=True, path_type=Path))

#: Exit code of `tablegen check --max-error` when the table fails the gate (an error is 1, a
#: command-line usage error 2, as for every command).
EXIT_GATE_FAILED = 3


@click.command("check")
@_TABLE
@click.option("--samples", type=click.IntRange(1, 10_000_000), default=None,
              help="random creep and pose samples (end to end: a quarter of them) [default: "
                   "4000, 800 for a --quick table]")
@click.option("--end-to-end-samples", type=click.IntRange(0, 1_000_000), default=None,
              help="random end-to-end samples, each one direct search + the table's creep "
                   "model [default: samples/4]")
@click.option("--seed", type=int, default=0, show_default=True, help="random seed")
@click.option("--exact-samples", type=click.IntRange(0, 1_000_000), default=None,
              help="creep samples of a FASTSIM table also compared with Kalker's exact theory "
                   "(~36 ms each and core; 0: none) [default: 300, 50 for a --quick table]")
@click.option("--sweep-points", type=click.IntRange(0, 100_000), default=None,
              help="points per pure-creepage sweep (pure xi, eta, spin, eta with spin at a/b "
                   "0.1-10; 0: none) [default: 400, 20 for a --quick table]")
@click.option("--at-nodes", is_flag=True,
              help="sample grid nodes instead (self-consistency of the build: pose errors 0)")
@click.option("--json", "json_path", type=SafePath(path_type=Path), default=None,
              help="write the result (schema: tablegen.check) to this file")
@click.option("--plot", "plot_dir", type=SafePath(path_type=Path), default=None,
              help="write the table's figures (as `tablegen plot`) and the check's error maps "
                   "(PNG) into this folder")
@click.option("--max-error", type=click.FloatRange(0, 100, min_open=True), default=None,
              help="gate [% of mu N]: exit 3 if the creep max or the end-to-end p99 away from "
                   "jumps exceeds it")
@click.option("--no-progress", is_flag=True, help="no progress bar")
def check_command(table, samples, end_to_end_samples, seed, exact_samples, sweep_points,
                  at_nodes, json_path, plot_dir, max_error, no_progress):
    """Accuracy of TABLE: table path (lookup) vs direct search + Hertz + Kalker + the table's
    creep model (FASTSIM or the exact theory).

    Errors are in % of mu N (creep forces), mm / mrad (geometry). The direct creep model runs
    at the table's own discretisation, so the numbers are interpolation errors of the table; a
    FASTSIM table's creep section also reports its deviation from the exact theory. A table
    built with --quick is said to be one, gets fewer samples and is compared against the
    quick-table targets (tablegen.check.QUICK_TARGETS), not the default table's.

    Exit code: 0 measured (and within --max-error), 3 measured and over --max-error, 1 an
    error (e.g. a table that cannot be opened), 2 a wrong command line.
    """
    _writable(json_path, "--json")
    _writable(plot_dir, "--plot", folder=True)
    from tablegen.check import check_table, failures, report, write_json

    t = _open(table)
    result = check_table(t, samples=samples, seed=seed, end_to_end_samples=end_to_end_samples,
                         at_nodes=at_nodes, progress=not no_progress,
                         exact_samples=exact_samples, sweep_points=sweep_points)
    click.echo(report(result))
    if json_path is not None:
        write_json(result, json_path)
        click.echo(f"wrote {json_path}")
    if plot_dir is not None:
        from tablegen.plots import plot_check_errors, plot_table

        for p in plot_table(t, plot_dir) + plot_check_errors(result, plot_dir):
            click.echo(f"wrote {p}")
    if max_error is not None:
        bad = failures(result, max_error / 100.0)
        if bad:
            for line in bad:
                click.echo(f"FAIL: {line}", err=True)
            raise SystemExit(EXIT_GATE_FAILED)
        click.echo(f"PASS: creep max and end-to-end p99 within {max_error:g} % of mu N")


@click.command("bench")
@click.argument("table", type=SafePath(path_type=Path), required=False)
@click.option("--queries", type=click.IntRange(1000, 10_000_000), default=200_000,
              show_default=True, help="random queries per batched measurement")
@click.option("--json", "json_path", type=SafePath(path_type=Path), default=None,
              help="write the measurements (seconds per operation) to this file")
def bench_command(table, queries, json_path):
    """Speed of TABLE's lookup vs direct FASTSIM and scipy RGI, build cost, memory.

    Without TABLE (or if it does not exist) a --quick S1002/UIC60 table is built in a
    temporary folder first.
    """
    _writable(json_path, "--json")
    from tablegen.bench import bench_table, format_bench

    with tempfile.TemporaryDirectory(prefix="tablegen-bench-") as tmp:
        if table is None or not Path(table).exists():
            table = _quick_table(Path(tmp), table)
        result = bench_table(_open(table), n=queries)
    click.echo(format_bench(result))
    if json_path is not None:
        Path(json_path).parent.mkdir(parents=True, exist_ok=True)
        Path(json_path).write_text(json.dumps(result, indent=1))
        click.echo(f"wrote {json_path}")


def _quick_table(tmp: Path, wanted: Path | None) -> Path:
    from tablegen.profiles import load
    from tablegen.table.build import BuildConfig, build
    from tablegen.table.grid import QUICK_CREEP, QUICK_POSE

    why = "no table given" if wanted is None else f"{wanted} does not exist"
    out = tmp / "S1002_UIC60_quick.zarr"
    click.echo(f"{why}: building a --quick S1002/UIC60 table in {out} (timings of a coarse grid)")
    build(BuildConfig(wheel=load("S1002"), rail=load("UIC60"), pose=QUICK_POSE,
                      creep=QUICK_CREEP), out, progress=False)
    return out


@click.command("plot")
@_TABLE
@click.option("--out", "out_dir", type=SafePath(path_type=Path), required=True,
              help="folder for the PNG figures")
@click.option("--check", "check_json", type=SafePath(exists=True, path_type=Path),
              default=None, help="a `tablegen check --json` result of TABLE (its build identity "
              "is compared): also plot its error maps")
def plot_command(table, out_dir, check_json):
    """PNG figures of TABLE: contact angle with jumps, Δr and conicity, contact points on the
    profiles, creep saturation curves (and error maps with --check)."""
    _writable(out_dir, "--out", folder=True)
    from tablegen.plots import plot_check_errors, plot_table

    t = _open(table)
    result = None
    if check_json is not None:
        result = json.loads(Path(check_json).read_text())
        ident = str(t.attrs.get("build_identity", ""))
        if not isinstance(result, dict) or result.get("build_identity") != ident:
            raise click.ClickException(
                f"{check_json} is not a check of {table} (build_identity "
                f"{str(result.get('build_identity') if isinstance(result, dict) else None)[:16]}"
                f"... against the table's {ident[:16]}...): run `tablegen check {table} "
                "--json ...` first")
    paths = plot_table(t, out_dir)
    if result is not None:
        paths += plot_check_errors(result, out_dir)
    for p in paths:
        click.echo(f"wrote {p}")


@click.command("info")
@_TABLE
@click.option("--toml", "as_toml", is_flag=True,
              help="print TABLE's build configuration as the TOML file of `tablegen build "
                   "--config` instead (it rebuilds the same table)")
def info_command(table, as_toml):
    """Print TABLE's metadata: profiles, placement, material, FASTSIM, grids and ranges."""
    t = _open(table)
    if as_toml:
        from tablegen.cli.config import config_toml

        click.echo(config_toml(t.attrs, f"build configuration of {table}"), nl=False)
        return
    click.echo(t.info())
