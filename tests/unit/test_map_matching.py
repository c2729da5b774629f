"""Map matching: moves that cross walls die; the track stays in the corridor."""

import dataclasses
import math

import numpy as np
import pytest

from pdr import settings
from pdr.pipeline.analyze import analyze, make_tracker
from pdr.pipeline.map_matching import MapMatcher, crosses
from pdr.pipeline.tracker import StepEvent
from pdr.settings import MapMatching
from pdr.synthetic import walk

WALL = np.array([[1.0, -1.0, 1.0, 1.0]])  # a wall on x = 1 from y = -1 to 1


def test_a_move_through_a_wall_crosses_it():
    x0, y0 = np.array([0.0, 0.0, 0.0]), np.array([0.0, 0.0, 2.0])
    x1, y1 = np.array([2.0, 0.5, 2.0]), np.array([0.0, 0.0, 2.0])
    assert crosses(x0, y0, x1, y1, WALL).tolist() == [True, False, False]


def test_no_walls_nothing_crosses():
    assert not crosses(np.zeros(2), np.zeros(2), np.ones(2), np.ones(2), np.empty((0, 4))).any()


def corridor(length=60.0, half_width=1.0):
    """Two long walls along y, at x = ±half_width."""
    return np.array([[-half_width, -1.0, -half_width, length],
                     [half_width, -1.0, half_width, length]])


def test_the_matched_track_stays_between_the_walls():
    matcher = MapMatcher(MapMatching(), corridor(), (0.0, 0.0))
    positions = [matcher.step(0.7, math.radians(8.0)) for _ in range(60)]  # drifts right
    assert all(abs(x) < 1.0 for x, _ in positions)
    assert positions[-1][1] == pytest.approx(60 * 0.7 * math.cos(math.radians(8.0)), rel=0.15)


def test_hindsight_keeps_the_early_track_nearer_the_corridor_axis():
    """Walking up a corridor's axis with the heading 8° off: the filtered mean learns which
    heading offsets survive only when the walls are reached, the smoothed track knows it
    from the start."""
    matcher = MapMatcher(MapMatching(), corridor(), (0.0, 0.0), history=True)
    filtered = np.array([matcher.step(0.7, math.radians(8.0)) for _ in range(60)])
    smoothed = matcher.smoothed()
    assert smoothed.shape == (60, 2)
    assert np.allclose(smoothed[-1], filtered[-1])  # the last step: the same particles
    assert np.abs(smoothed[:, 0]).mean() < 0.7 * np.abs(filtered[:, 0]).mean()
    assert np.all(np.abs(smoothed[:, 0]) < 1.0)


def test_without_walls_in_reach_hindsight_changes_nothing():
    far = np.array([[100.0, -1.0, 100.0, 1.0]])
    matcher = MapMatcher(MapMatching(), far, (0.0, 0.0), history=True)
    filtered = np.array([matcher.step(0.7, 0.3) for _ in range(20)])
    assert np.allclose(matcher.smoothed(), filtered)


def test_smoothing_needs_the_history():
    with pytest.raises(ValueError, match="history"):
        MapMatcher(MapMatching(), corridor(), (0.0, 0.0)).smoothed()


def test_a_dead_end_does_not_stop_the_track():
    matcher = MapMatcher(MapMatching(), np.array([[-5.0, 2.0, 5.0, 2.0]]), (0.0, 0.0))
    ys = [matcher.step(0.7, 0.0)[1] for _ in range(10)]
    assert ys[-1] > 2.0  # every particle had to cross: the step is taken without walls


def test_matching_is_reproducible_and_live_equals_batch():
    rec = walk(duration_s=40.0, turn_rate_dps=0.0, noise=0.2).recording
    rec = dataclasses.replace(rec, meta={**rec.meta})
    s = settings.with_changes(settings.preset("default"), {"tracking": {}})
    walls = corridor(length=100.0)
    batch = analyze(rec, s, heading_deg=5.0, walls=walls).steps
    again = analyze(rec, s, heading_deg=5.0, walls=walls).steps
    assert [(a.x, a.y) for a in batch] == [(b.x, b.y) for b in again]
    tracker = make_tracker(rec, s, heading_deg=5.0, walls=walls)
    live = []
    for begin in range(0, len(rec), 9):
        sl = slice(begin, begin + 9)
        live += tracker.feed(rec.t[sl], rec.acc[sl], rec.gyro[sl], rec.mag[sl])
    live = [e for e in live + tracker.finish() if isinstance(e, StepEvent)]
    assert len(live) == len(batch)
    for a, b in zip(batch, live, strict=True):
        assert (a.x, a.y) == pytest.approx((b.x, b.y), abs=1e-9)
    # dead reckoning walks out of the corridor, the matched track does not
    assert max(abs(st.dr_x) for st in batch) > 1.0 > max(abs(st.x) for st in batch)


def test_thesis_preset_does_not_match():
    rec = walk(duration_s=20.0).recording
    steps = analyze(rec, settings.preset("thesis"), heading_deg=30.0, walls=corridor()).steps
    assert all(st.x == st.dr_x and st.y == st.dr_y for st in steps)


def test_over_its_memory_budget_the_history_is_dropped(monkeypatch):
    from pdr.pipeline import map_matching

    monkeypatch.setattr(map_matching, "HISTORY_BYTES", 300 * 10 * 5)  # five steps' worth
    matcher = MapMatcher(MapMatching(), corridor(), (0.0, 0.0), history=True)
    for _ in range(5):
        matcher.step(0.7, 0.0)
    assert matcher.keeps_history and len(matcher.smoothed()) == 5
    matcher.step(0.7, 0.0)
    assert not matcher.keeps_history
