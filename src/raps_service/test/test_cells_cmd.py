"""``raps cells`` (raps_service.cells_cmd): seed 000's battery-model comparison on the reference cell."""
from __future__ import annotations

import argparse
import json

import pytest

from raps_bms import hppc_fit
from raps_service import cells_cmd


def test_a_bad_test_file_is_one_line(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("time_s,current_a,voltage_v\n0,0,3.3\n1,x,3.3\n")
    with pytest.raises(ValueError, match="--hppc .*not a CSV"):
        hppc_fit.read_test(bad)
    no_cap = tmp_path / "nocap.csv"
    no_cap.write_text("time_s,current_a,voltage_v\n" + "".join(f"{k},0,3.3\n" for k in range(20)))
    with pytest.raises(ValueError, match="capacity_ah"):
        hppc_fit.read_test(no_cap)
    args = argparse.Namespace(hppc=str(bad), udds=None, json=False, regenerate=False)
    assert cells_cmd.main(args) == cells_cmd.USAGE_ERROR


def test_raps_cells_reproduces_the_seed_ordering_and_mean_bounds(capsys):
    """Seed 000 (its ref. [46]): HPPC max error Rint < 180 mV, Thevenin and DP < 40 mV, all means < 10 mV.
    On the PyBaMM Prada2013 cell (cached profiles) the ordering, Rint's bound and the means hold; the RC
    models' maxima (~65 mV) do not reach 40 mV (README: why)."""
    args = argparse.Namespace(hppc=None, udds=None, json=True, regenerate=False)
    assert cells_cmd.main(args) == 0
    doc = json.loads(capsys.readouterr().out)
    hppc, udds = doc["hppc"], doc["udds"]
    assert hppc["rint"]["max_error_mv"] < 180.0
    assert hppc["rint"]["max_error_mv"] > max(hppc["thevenin"]["max_error_mv"], hppc["dual_polarization"]["max_error_mv"])
    for name in ("rint", "thevenin", "dual_polarization"):
        assert hppc[name]["mean_error_mv"] < 10.0 and udds[name]["mean_error_mv"] < 10.0
    assert hppc["dual_polarization"]["mean_error_mv"] < hppc["thevenin"]["mean_error_mv"] < hppc["rint"]["mean_error_mv"]
    assert 40.0 < hppc["thevenin"]["max_error_mv"] < 80.0      # the measured departure, pinned
    assert "non-linear in the current" in doc["why_not"]        # and the output says why
