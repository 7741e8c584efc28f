"""The stability checks on synthetic data with known answers."""

import math

import numpy as np
import pandas as pd
import pytest

from shearbox.reduction import stability as dg


def frames_from(forces_by_pair):
    """One frame per step from {(i, j): [f_step0, f_step1, ...]}."""
    steps = len(next(iter(forces_by_pair.values())))
    return [
        pd.DataFrame(
            {"id_i": [p[0] for p in forces_by_pair], "id_j": [p[1] for p in forces_by_pair],
             "fs": [f[k] for f in forces_by_pair.values()]}
        )
        for k in range(steps)
    ]


def test_chatter_counts_only_contacts_flipping_every_step():
    frames = frames_from({
        (1, 2): [1.0, -1.0, 1.0, -1.0],   # chatters
        (1, 3): [1.0, 1.0, 1.0, 1.0],     # steady
        (2, 3): [1.0, -1.0, -1.0, 1.0],   # flips, but not every step
        (4, 5): [-2.0, 2.0, -2.0, 2.0],   # chatters
    })
    assert dg.chatter_share(frames) == pytest.approx(0.5)


def test_chatter_matches_pairs_listed_in_either_order():
    # The same contact listed as (2, 1) reports the force on 2, i.e. minus that on 1:
    # a steady force must not look like chatter when the listing order changes.
    steady = [pd.DataFrame({"id_i": [1], "id_j": [2], "fs": [0.5]}),
              pd.DataFrame({"id_i": [2], "id_j": [1], "fs": [-0.5]}),
              pd.DataFrame({"id_i": [1], "id_j": [2], "fs": [0.5]})]
    assert dg.chatter_share(steady) == 0.0


def test_chatter_ignores_contacts_that_open_in_the_window():
    frames = frames_from({(1, 2): [1.0, -1.0, 1.0], (3, 4): [1.0, 1.0, 1.0]})
    frames[1] = frames[1][frames[1]["id_i"] != 1]  # contact (1,2) missing at step 1
    assert dg.chatter_share(frames) == 0.0


def test_chatter_needs_three_frames():
    with pytest.raises(ValueError, match="at least 3"):
        dg.chatter_share(frames_from({(1, 2): [1.0, -1.0]}))


def test_signed_tangential_force_follows_fig1_frame():
    # j directly to the right of i: n = +x, s = +y. A force on i along +y is +|f|.
    pairs = pd.DataFrame({"dx": [-1.0, 0.0], "dy": [0.0, -2.0], "fs_x": [0.0, 3.0], "fs_y": [2.0, 0.0]})
    # second pair: j directly above i: n = +y, s = -x; force +x on i is -|f|.
    assert dg.signed_tangential_force(pairs) == pytest.approx([2.0, -3.0])


def test_overlap_share_relative_to_smaller_diameter():
    shares = dg.overlap_shares(np.array([2.9e-3, 5e-3]), np.array([1e-3, 1e-3]), np.array([2e-3, 2e-3]))
    assert shares == pytest.approx([0.1e-3 / 2e-3, 0.0])


def test_energy_ratio_and_blow_up():
    mass, speed = 2.0, 0.01
    assert dg.energy_ratio(np.array([0.0, 1e-4, 5e-5]), mass, speed) == pytest.approx(1.0)
    assert dg.energy_ratio(np.array([1e-4, math.nan]), mass, speed) == math.inf


def test_assess_reports_each_failed_check_with_its_limit():
    quiet = dg.assess(max_overlap_share=0.001, chatter=0.0, energy=2.0)
    assert quiet.stable and quiet.warnings == ()
    loud = dg.assess(max_overlap_share=0.2, chatter=0.4, energy=1e6, lost_atoms=True)
    assert not loud.stable
    text = " ".join(loud.warnings)
    for word in ("lost atoms", "energy growth", "overlap", "chatter", "limit"):
        assert word in text
    assert dg.assess().stable  # nothing measured is not a failure
