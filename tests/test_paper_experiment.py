"""The paper's experiment (Section 4.3) simulated as it was flown (studies/paper_experiment.py): the Section 4.2
scenario and its pushes on the Crazyflie with Loco Positioning two-way ranging, Fig. 3 and Fig. 5 redrawn."""
from __future__ import annotations

import numpy as np
import pytest

from flatquat.studies import paper_experiment as pe


def test_without_the_tree_the_model_estimate_flies_it_and_recovers_from_each_push(tmp_path, capsys):
    """With the filter's fitted LPS model: every push moves the flight off the same flight without the pushes
    (same draws), and within a second it is back within 10 mm of it; the figures are written and the report names
    the estimate it flew."""
    assert pe.main(["--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "fitted model on LPS TWR" in out and "NOT FINITE" not in out
    assert (tmp_path / "paper_experiment_position.png").stat().st_size > 10_000
    assert (tmp_path / "paper_experiment_3d.png").stat().st_size > 10_000
    _, (pushed, m) = pe.experiment(None)
    _, (calm, _) = pe.experiment(None, pushes=False)
    rec = pe.push_recovery(pushed, calm)
    assert len(rec) == 3 and m["finite"]
    for r in rec:
        assert r["peak_m"] > 0.01 and 0.0 < r["back_within_s"] < 1.0, r


def test_push_recovery_measures_the_pushes_own_effect():
    """The same flight twice: no push moves it; the calm flight against itself is within 10 mm at once."""
    _, (calm, _) = pe.experiment(None, pushes=False)
    calm.info["pushes"] = pe.experiment(None)[1][0].info["pushes"]
    assert all(r["peak_m"] == 0.0 and r["back_within_s"] == 0.0 for r in pe.push_recovery(calm, calm))


def test_a_bad_bindings_folder_is_one_line_and_exit_2(tmp_path, capsys):
    assert pe.main(["--bindings", str(tmp_path / "none")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("paper_experiment: ")


@pytest.mark.firmware
@pytest.mark.slow
def test_with_the_filter_on_the_paper_anchors_it_is_stable_through_the_pushes(bindings):
    """The firmware's filter on the paper's 6 anchors: a finite, upright flight whose tracking error in the second
    after each push stays within 1.5 times its error before the pushes (the pushes are small beside Loco's own
    error, as the paper's Fig. 3 shows them)."""
    _, (run, m) = pe.experiment(str(bindings))
    assert m["finite"] and m["max_tilt_deg"] < 45.0 and m["estimate"]["finite"]
    before = pe.error_rms(run, 5.0, run.info["pushes"][0].t0)
    for p in run.info["pushes"]:
        assert pe.error_rms(run, p.t0, p.t0 + 1.0) < 1.5 * before, p
    assert np.isfinite(before)
