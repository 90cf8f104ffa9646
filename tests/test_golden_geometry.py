"""Golden values of the default geometry: S1002 on UIC60 1:40, gauge 1435 mm, flange-back
1360 mm, r0 460 mm (the `tablegen geometry` / `tablegen build` defaults).

tests/golden/default_geometry.json holds the half play, the flange contacts, the contact jumps
and Δr at y = 1, 2, 3, 4 mm of the rigid wheelset (`tablegen.contact.wheelset`) on the grid of
`tablegen geometry S1002 UIC60` (y = -10 .. 10 mm every 0.1 mm, jumps bisected to 1 µm). The
values are deterministic (bit-identical between runs); the tolerances are far below any real
change of the geometry: 1e-6 m for positions (the jump bisection's resolution), 1e-6 relative
for Δr. Regenerate, after a change that is meant to move them, with

    PYTHONPATH=. python -m tests.test_golden_geometry --write
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

GOLDEN = Path(__file__).resolve().parent / "golden" / "default_geometry.json"
COMMAND = "PYTHONPATH=. python -m tests.test_golden_geometry --write"
POSITION_TOL = 1e-6  # m
DELTA_R_RTOL = 1e-6
DELTA_R_AT = (1e-3, 2e-3, 3e-3, 4e-3)  # m


def compute() -> dict:
    """The golden quantities from the code as it is (SI: m)."""
    from tablegen.contact.placement import Placement
    from tablegen.contact.wheelset import wheelset_functions
    from tablegen.profiles import load
    from tablegen.units import MM

    placement = Placement()
    y = 0.1 * MM * np.arange(-100, 101)  # `tablegen geometry` defaults: --y-max 10 --step 0.1
    wf = wheelset_functions(load("S1002"), load("UIC60"), y, placement=placement,
                            include_jumps=True)
    at = wheelset_functions(load("S1002"), load("UIC60"), np.array(DELTA_R_AT),
                            placement=placement)
    return {
        "half_play": wf.half_play,
        "flange_left": wf.flange_left,
        "flange_right": wf.flange_right,
        "jumps": [{"side": j.side, "y": j.y, "y_before": j.y_before, "y_after": j.y_after,
                   "to_flange": j.to_flange} for j in wf.jumps],
        "delta_r": {f"{1e3 * v:g} mm": float(d) for v, d in zip(DELTA_R_AT, at.delta_r,
                                                                  strict=True)},
    }


def write() -> None:
    from tablegen.contact.placement import Placement

    doc = {
        "_doc": "Rigid-wheelset geometry of S1002 on UIC60 (SI: m), default placement "
                f"{Placement()}; grid of `tablegen geometry S1002 UIC60` (y = -10 .. 10 mm "
                "every 0.1 mm, jumps bisected to 1 um); delta_r = r_left - r_right at the "
                "wheelset shift y. Checked by tests/test_golden_geometry.py.",
        "command": COMMAND,
        "tolerance": {"position_m": POSITION_TOL, "delta_r_relative": DELTA_R_RTOL},
        **compute(),
    }
    GOLDEN.parent.mkdir(parents=True, exist_ok=True)
    GOLDEN.write_text(json.dumps(doc, indent=1) + "\n")


@pytest.fixture(scope="module")
def golden() -> dict:
    return json.loads(GOLDEN.read_text())


@pytest.fixture(scope="module")
def now() -> dict:
    return compute()


def test_golden_file_is_the_default_geometry(golden):
    """The checked-in numbers are the ones the issue names (≈ 6.26 mm half play, tread jumps
    at ≈ 0.23 and 4.99 mm), so a regenerated file that moved them is noticed in review too."""
    assert golden["half_play"] == pytest.approx(6.26e-3, abs=0.01e-3)
    tread = sorted(j["y"] for j in golden["jumps"] if j["side"] == "left" and not j["to_flange"])
    assert tread == pytest.approx([0.23e-3, 4.99e-3], abs=0.01e-3)


def test_flange_contacts_and_half_play(golden, now):
    for key in ("half_play", "flange_left", "flange_right"):
        assert now[key] == pytest.approx(golden[key], abs=POSITION_TOL), key


def test_contact_jumps(golden, now):
    assert [(j["side"], j["to_flange"]) for j in now["jumps"]] == [
        (j["side"], j["to_flange"]) for j in golden["jumps"]]
    for got, want in zip(now["jumps"], golden["jumps"], strict=True):
        for key in ("y", "y_before", "y_after"):
            assert got[key] == pytest.approx(want[key], abs=POSITION_TOL), (want, key)


def test_delta_r(golden, now):
    assert now["delta_r"].keys() == golden["delta_r"].keys()
    for key, want in golden["delta_r"].items():
        assert now["delta_r"][key] == pytest.approx(want, rel=DELTA_R_RTOL), key


if __name__ == "__main__":
    if sys.argv[1:] != ["--write"]:
        sys.exit(f"usage: {COMMAND}")
    write()
    print(f"wrote {GOLDEN}")
