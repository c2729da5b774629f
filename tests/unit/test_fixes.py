"""Position fixes (a beacon crossed, an operator's word): the track restarts from them, the
same way whether the tracker is told live or the analysis is given them afterwards."""

import math

import numpy as np
import pytest

from pdr import settings
from pdr.errors import PipelineError
from pdr.pipeline.analyze import analyze, make_tracker, to_json
from pdr.pipeline.map_matching import MapMatcher
from pdr.pipeline.tracker import FixEvent, StepEvent
from pdr.settings import MapMatching
from pdr.synthetic import walk

DEFAULT = settings.preset("default")


def straight_walk():
    return walk(duration_s=30.0, turn_rate_dps=0.0, noise=0.2, seed=3).recording


def test_the_first_step_ending_after_the_fix_starts_from_it():
    rec = straight_walk()
    plain = analyze(rec, DEFAULT, heading_deg=0.0)
    t_fix = plain.steps[20].t - 0.01  # just before step 20 ends
    fixed = analyze(rec, DEFAULT, heading_deg=0.0, fixes=[(t_fix, 50.0, -7.0)])
    before, after = fixed.steps[19], fixed.steps[20]
    assert (before.x, before.y) == (plain.steps[19].x, plain.steps[19].y)
    # step 20 starts at the fix and goes on as it did (same length and heading)
    moved = (plain.steps[20].x - plain.steps[19].x, plain.steps[20].y - plain.steps[19].y)
    assert (after.x, after.y) == pytest.approx((50.0 + moved[0], -7.0 + moved[1]), abs=1e-9)
    [fix] = fixed.fixes
    assert isinstance(fix, FixEvent) and fix.index == 20 and fix.t == t_fix
    assert fix.moved_m == pytest.approx(math.hypot(before.x - 50.0, before.y + 7.0))
    # headings and lengths are untouched: a fix moves the track, it does not turn it
    assert [s.heading_deg for s in fixed.steps] == [s.heading_deg for s in plain.steps]
    assert to_json(fixed)["fixes"] == [{"t": t_fix, "index": 20, "x": 50.0, "y": -7.0,
                                        "moved_m": fix.moved_m}]


def test_the_latest_of_several_fixes_before_a_step_wins_and_later_ones_wait():
    rec = straight_walk()
    plain = analyze(rec, DEFAULT, heading_deg=0.0)
    t = plain.steps[10].t_start
    fixed = analyze(rec, DEFAULT, heading_deg=0.0,
                    fixes=[(plain.steps[30].t_start, 0.0, 100.0), (t, 5.0, 5.0),
                           (t + 0.01, 9.0, 9.0)])
    assert [(f.index, f.x) for f in fixed.fixes] == [(10, 9.0), (30, 0.0)]


def test_of_two_fixes_at_the_same_time_the_one_told_last_wins_live_and_in_the_analysis():
    rec = straight_walk()
    t = analyze(rec, DEFAULT, heading_deg=0.0).steps[10].t_start
    told = [(t, 50.0, 0.0), (t, 10.0, 0.0)]  # a correction of the first
    assert [(f.x, f.y) for f in analyze(rec, DEFAULT, heading_deg=0.0, fixes=told).fixes] \
        == [(10.0, 0.0)]
    tracker = make_tracker(rec, DEFAULT, heading_deg=0.0)
    for fix in told:
        tracker.fix(*fix)
    events = tracker.feed(rec.t, rec.acc, rec.gyro, rec.mag) + tracker.finish()
    assert [(e.x, e.y) for e in events if isinstance(e, FixEvent)] == [(10.0, 0.0)]


def test_a_fix_told_live_equals_the_same_fix_given_to_the_analysis():
    rec = straight_walk()
    tracker = make_tracker(rec, DEFAULT, heading_deg=10.0)
    live, told = [], None
    for k in range(len(rec)):
        live += tracker.feed(rec.t[k:k + 1], rec.acc[k:k + 1], rec.gyro[k:k + 1],
                             rec.mag[k:k + 1])
        if k == 700:  # an operator's word arrives after sample 700: it holds from then
            told = float(rec.t[k])
            tracker.fix(told, -3.0, 4.0)
    live += tracker.finish()
    batch = analyze(rec, DEFAULT, heading_deg=10.0, fixes=[(told, -3.0, 4.0)])
    live_steps = [e for e in live if isinstance(e, StepEvent)]
    assert len(live_steps) == len(batch.steps) > 40
    for a, b in zip(live_steps, batch.steps, strict=True):
        assert (a.x, a.y) == pytest.approx((b.x, b.y), abs=1e-9)
    assert [e for e in live if isinstance(e, FixEvent)] == list(batch.fixes)
    # and the step that took it had not been reported before the word came
    assert batch.steps[batch.fixes[0].index].t > told


def test_a_fix_gathers_the_map_matchers_particles_and_keeps_what_they_learned():
    walls = np.array([[-1.0, -1.0, -1.0, 200.0], [1.0, -1.0, 1.0, 200.0]])
    matcher = MapMatcher(MapMatching(), walls, (0.0, 0.0))
    for _ in range(20):
        matcher.step(0.7, math.radians(4.0))
    offsets = matcher._p.heading_offset.copy()
    matcher.relocate(0.2, 50.0)
    spread = MapMatching().start_spread_m
    assert np.hypot(matcher._p.x - 0.2, matcher._p.y - 50.0).max() < 5 * spread
    assert np.array_equal(matcher._p.heading_offset, offsets)
    x, y = matcher.step(0.7, 0.0)
    assert abs(x) < 1.0 and y == pytest.approx(50.7, abs=0.5)


def test_a_matched_analysis_continues_from_the_fix_inside_the_walls():
    rec = straight_walk()
    walls = np.array([[-1.0, -5.0, -1.0, 200.0], [1.0, -5.0, 1.0, 200.0]])
    plain = analyze(rec, DEFAULT, heading_deg=0.0, walls=walls)
    t = plain.steps[15].t_start
    fixed = analyze(rec, DEFAULT, heading_deg=0.0, walls=walls, fixes=[(t, 0.0, 40.0)])
    assert fixed.steps[15].y == pytest.approx(40.0 + plain.steps[15].length_m, abs=0.6)
    assert all(abs(s.x) < 1.0 for s in fixed.steps)


@pytest.mark.parametrize("bad", [(math.nan, 0.0, 0.0), (1.0, math.inf, 0.0), (1.0, 0.0, -math.inf)])
def test_a_fix_must_be_finite(bad):
    tracker = make_tracker(straight_walk(), DEFAULT)
    with pytest.raises(PipelineError, match="finite"):
        tracker.fix(*bad)
