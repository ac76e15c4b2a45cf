"""Issue 22: the safety filter's activity per recorded row is written to trajectory.npz
(``filter_active``) only when the run had a filter, and read back; an unfiltered run's
files hold what they always held."""

from __future__ import annotations

import io
import zipfile

import numpy as np

from circnav_phys.results.load import _record
from circnav_phys.results.summary import summary_dict, write_results
from circnav_phys.scenario.model import scenario_from_mapping
from circnav_phys.sim.world import simulate
from tests.sim.test_filter_activity import _grazing


def test_the_activity_is_in_the_trajectory_file_only_with_a_filter(tmp_path):
    """Unfiltered, trajectory.npz holds the arrays it always held; filtered, also
    ``filter_active``, read back by Result.load's reader."""
    for filter_, extra in (("none", set()), ("cbf", {"filter_active"})):
        data = _grazing(filter_)
        s = scenario_from_mapping(data)
        r = simulate(s)
        out = tmp_path / filter_
        write_results(r, out, "test", s)
        with zipfile.ZipFile(io.BytesIO((out / "trajectory.npz").read_bytes())) as z:
            names = {n.removesuffix(".npy") for n in z.namelist()}
        assert names == {"t", "x", "y", "gamma", "u", "ids", "out_neighbour"} | extra
        back = _record(out, summary_dict(r, "test", s), s)
        assert np.array_equal(back.filter_active, r.filter_active)
