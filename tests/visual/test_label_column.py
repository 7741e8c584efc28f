"""The column of names beside a crowded chart (plots.spread_labels): names keep their
points' order, never overlap, and stand where their points are when there is room."""

import numpy as np
from hypothesis import given, settings, strategies as st

from shearbox.output import plots

GAP = 0.04


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-0.5, 1.5, allow_nan=False), min_size=0, max_size=24))
def test_names_keep_their_order_and_never_overlap(targets):
    heights = plots.spread_labels(targets, GAP)
    clipped = np.clip(targets, 0.0, 1.0)
    order = np.argsort(-clipped, kind="stable")
    ranked = heights[order]
    # each name at least one gap below the name above it (a little slack for rounding)
    assert np.all(np.diff(ranked) <= -GAP + 1e-12)
    assert np.all(ranked >= -1e-12)          # 24 names x 0.04 fit in [0, 1]
    assert np.all(ranked <= 1.0 + 1e-12)


def test_names_with_room_stand_at_their_points():
    assert np.allclose(plots.spread_labels([0.9, 0.1, 0.5], GAP), [0.9, 0.1, 0.5])


def test_a_crowd_at_the_foot_is_lifted_evenly():
    heights = plots.spread_labels([0.0, 0.0, 0.0], GAP)
    assert np.allclose(sorted(heights), [0.0, GAP, 2 * GAP])


def test_a_crowd_in_the_middle_is_pushed_down_from_its_top():
    heights = plots.spread_labels([0.5, 0.5], GAP)
    assert np.allclose(heights, [0.5, 0.5 - GAP])
