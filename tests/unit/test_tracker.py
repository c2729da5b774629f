"""The streaming tracker and the batch analysis: same math, same results."""

import dataclasses
import math

import numpy as np
import pytest

from pdr import settings
from pdr.errors import PipelineError
from pdr.pipeline.analyze import analyze, join_headings, make_tracker, summary, to_json
from pdr.pipeline.tracker import HeadingSeries, StepEvent
from pdr.samples import Recording
from pdr.synthetic import walk


def stream_events(recording, preset, sizes):
    """Feed the recording in chunks whose sizes cycle through ``sizes``."""
    tracker = make_tracker(recording, settings.preset(preset))
    events, begin, i = [], 0, 0
    while begin < len(recording):
        stop = min(begin + sizes[i % len(sizes)], len(recording))
        events += tracker.feed(recording.t[begin:stop], recording.acc[begin:stop],
                               recording.gyro[begin:stop], recording.mag[begin:stop])
        begin, i = stop, i + 1
    return events + tracker.finish()


def stream(recording, preset, sizes):
    return [e for e in stream_events(recording, preset, sizes) if isinstance(e, StepEvent)]


def assert_same_steps(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        for field in dataclasses.fields(x):
            u, v = getattr(x, field.name), getattr(y, field.name)
            if isinstance(u, float):
                assert v == pytest.approx(u, abs=1e-9, rel=0), field.name
            else:
                assert u == v, field.name


@pytest.mark.parametrize("preset", ["default", "thesis"])
@pytest.mark.parametrize("sizes", [[1], [7], [3, 50, 1, 128, 17]])
def test_streaming_equals_batch(preset, sizes):
    rec = walk(duration_s=40.0, turn_rate_dps=9.0, noise=0.3, seed=2,
               field_bump_uT=25.0).recording
    batch = analyze(rec, settings.preset(preset)).steps
    assert len(batch) > 60
    assert_same_steps(batch, stream(rec, preset, sizes))


@pytest.mark.parametrize("sizes", [[1], [3, 50, 1, 128, 17]])
def test_heading_series_streaming_equals_batch(sizes):
    rec = walk(duration_s=30.0, turn_rate_dps=12.0, noise=0.3, seed=4,
               field_bump_uT=25.0).recording
    batch = analyze(rec, settings.preset("default")).headings
    parts = [e for e in stream_events(rec, "default", sizes) if isinstance(e, HeadingSeries)]
    live = join_headings(parts, True, True)
    assert len(batch.t) > 250 and live.t == batch.t
    for name in ("heading_deg", "compass_deg", "gyro_deg"):
        assert np.allclose(getattr(live, name), getattr(batch, name), rtol=0, atol=1e-9)


def test_signal_series_streaming_equals_batch():
    from pdr.pipeline.tracker import SignalSeries

    rec = walk(duration_s=20.0, noise=0.3, seed=5).recording
    batch = analyze(rec, settings.preset("default")).signal
    parts = [e for e in stream_events(rec, "default", [3, 40, 7]) if isinstance(e, SignalSeries)]
    assert [v for p in parts for v in p.t] == batch.t and len(batch.t) == len(rec)  # 50 Hz
    live = [v for p in parts for v in p.vertical_acc]
    assert np.allclose(live, batch.vertical_acc, rtol=0, atol=1e-9)
    # the detector's signal swings around zero at the gait's amplitude
    assert -5 < min(batch.vertical_acc) < -1 and 1 < max(batch.vertical_acc) < 5


def test_heading_series_follows_the_turn_at_ten_hertz():
    w = walk(duration_s=30.0, turn_rate_dps=6.0, noise=0.0)
    series = analyze(w.recording, settings.preset("default")).headings
    assert np.diff(series.t) == pytest.approx(0.1, abs=0.021)
    truth = np.degrees(np.interp(series.t, w.recording.t, w.heading_rad))
    # within 3.5°: the first step's heading (0.25 s at 50 Hz is 13 samples of smoothing)
    assert np.abs(np.array(series.heading_deg) - truth).max() < 3.5
    assert np.abs(np.array(series.gyro_deg) - truth).max() < 3.5
    assert np.abs(np.array(series.compass_deg) - truth).max() < 3.5


def test_a_steady_walk_counts_its_steps_and_turns_with_the_gyro():
    w = walk(duration_s=60.0, cadence_hz=1.9, turn_rate_dps=3.0, noise=0.1)
    result = analyze(w.recording, settings.preset("default"))
    assert abs(len(result.steps) - len(w.step_times)) <= 1
    last = result.steps[-1]
    assert last.heading_deg == pytest.approx(math.degrees(w.heading_rad[-1]), abs=3.0)
    assert last.gyro_deg == pytest.approx(last.heading_deg, abs=3.0)


def test_the_rate_detector_flags_a_disturbance_the_gyro_does_not_see():
    w = walk(duration_s=60.0, turn_rate_dps=0.0, field_bump_uT=60.0)
    result = analyze(w.recording, settings.preset("thesis"))
    flagged = [s.t for s in result.steps if s.disturbed]
    assert flagged and all(27.0 < t < 33.5 for t in flagged)
    # gated at the swings, the filter strays far less than the compass (the plateau of the
    # disturbance goes undetected by this detector, as in the thesis's figure 4.13)
    def worst(values):
        return max(abs((v - values[0] + 180.0) % 360.0 - 180.0) for v in values)

    assert worst([s.compass_deg for s in result.steps]) > 60.0
    assert worst([s.heading_deg for s in result.steps]) < 0.6 * 60.0


def _put_away(w, seconds=4.0, roll_deg=60.0):
    """``w``'s recording with the phone rolled about its x axis by ``roll_deg`` at the
    start, straightening at a steady rate over ``seconds`` (as when it is slipped into a
    pocket), its gyro measuring the roll."""
    rec = w.recording
    rate = math.radians(roll_deg) / seconds
    theta = np.where(rec.t < seconds, rate * (seconds - rec.t), 0.0)
    c, s = np.cos(theta), np.sin(theta)

    def rolled(v):  # R_x(θ)ᵀ v, row by row
        return np.column_stack((v[:, 0], c * v[:, 1] + s * v[:, 2], -s * v[:, 1] + c * v[:, 2]))

    gyro = rolled(rec.gyro)
    gyro[:, 0] -= np.where(rec.t < seconds, rate, 0.0)  # θ shrinks
    return dataclasses.replace(rec, acc=rolled(rec.acc), gyro=gyro, mag=rolled(rec.mag))


def test_the_compass_is_kept_out_while_the_phone_changes_its_tilt():
    rec = _put_away(walk(duration_s=20.0, noise=0.1))
    on = analyze(rec, settings.preset("default")).steps
    off = analyze(rec, settings.with_changes(settings.preset("default"),
                                             {"disturbance": {"posture_rate_dps": 0.0}})).steps
    # the running gravity estimate (2 s) turns at more than 8 °/s from about halfway through
    # the roll to a second and a half after it
    gated = [s for s in on if s.kalman_gain == 0.0]
    assert len(gated) >= 4 and all(1.5 < s.t < 6.0 for s in gated)
    assert all(s.kalman_gain > 0.0 for s in off)
    # no magnetic disturbance is reported for them
    assert not any(s.disturbed for s in on)


def test_given_heading_and_start_are_used():
    w = walk(duration_s=20.0)
    result = analyze(w.recording, settings.preset("default"), start=(5.0, 2.0),
                     heading_deg=90.0)
    end = result.steps[-1]
    assert end.y == pytest.approx(2.0, abs=0.5) and end.x > 10.0


def test_accelerometer_only_still_counts_steps_and_says_what_it_cannot_do():
    w = walk(duration_s=30.0)
    rec = dataclasses.replace(w.recording, gyro=None, mag=None)
    result = analyze(rec, settings.preset("default"))
    data = to_json(result)
    assert data["summary"]["steps"] > 50 and data["summary"]["distance_m"] > 20
    assert any("no magnetometer and no gyroscope" in n for n in data["summary"]["notes"])
    assert all(s["compass_deg"] is None and s["gyro_deg"] is None for s in data["steps"])


def test_gyro_without_magnetometer_follows_the_gyro():
    w = walk(duration_s=30.0, turn_rate_dps=5.0)
    rec = dataclasses.replace(w.recording, mag=None)
    result = analyze(rec, settings.preset("default"), heading_deg=0.0)
    assert result.steps[-1].heading_deg == pytest.approx(math.degrees(w.heading_rad[-1]), abs=3)
    assert any("no magnetometer" in n for n in result.notes)


@pytest.mark.parametrize(("mounting", "note"), [
    ({"preset": "auto"}, None),
    ({"preset": "flu"}, None),  # the walk declares flu: the same, said once
    ({"preset": "android-flat"}, "'android-flat' from the settings, not the recording's 'flu'"),
    ({"preset": "matrix", "matrix": [[1, 0, 0], [0, -1, 0], [0, 0, 1]]},
     "a matrix from the settings, not the recording's 'flu'")])
def test_a_mounting_the_settings_choose_is_said_over_the_recordings(mounting, note):
    """The reader's note names the mounting the file declares; settings that choose
    another say so, or the notes contradict the analysis."""
    result = analyze(walk(duration_s=10.0).recording,
                     settings.with_changes(settings.preset("default"), {"mounting": mounting}))
    said = [n for n in result.notes if "from the settings" in n]
    assert said == ([] if note is None else [f"Mounting: {note}."])


def test_non_finite_and_out_of_order_samples_are_dropped_and_counted():
    w = walk(duration_s=10.0)
    tracker = make_tracker(w.recording, settings.preset("default"))
    rec = w.recording
    acc = rec.acc.copy()
    acc[5] = np.nan
    tracker.feed(rec.t[:100], acc[:100], rec.gyro[:100], rec.mag[:100])
    tracker.feed(rec.t[50:60], rec.acc[50:60], rec.gyro[50:60], rec.mag[50:60])
    assert tracker.dropped_samples == 11


def test_chunks_must_carry_the_sensors_the_tracker_started_with():
    w = walk(duration_s=5.0)
    tracker = make_tracker(w.recording, settings.preset("default"))
    with pytest.raises(PipelineError, match="sensors differ"):
        tracker.feed(w.recording.t, w.recording.acc)


def test_too_short_recording_is_a_clear_error():
    rec = Recording(t=np.array([0.0]), acc=np.zeros((1, 3)))
    with pytest.raises(PipelineError, match="fewer than two"):
        analyze(rec, settings.preset("default"))


def test_summary_counts_candidates_and_levels():
    w = walk(duration_s=20.0, noise=0.5)
    s = summary(analyze(w.recording, settings.preset("default")))
    assert s["steps"] > 30 and set(s["levels"]) == {"low", "medium", "high"}
    assert s["cadence_steps_per_min"] == pytest.approx(114, abs=6)


@pytest.mark.parametrize("yaw", ["body_z", "gravity", "forward"])
def test_a_gap_in_the_samples_does_not_turn_the_gyro_heading(yaw):
    """The integrated yaw took the rate of the first sample after a gap times the whole gap:
    a 0.3 °/s bias over a 10-minute gap turned the gyro heading by 172°, and the track after
    it walked the wrong way."""
    rec = walk(duration_s=60.0).recording
    gyro = rec.gyro + np.array([0.0, 0.0, 0.005])
    t = np.concatenate([rec.t[:1500], rec.t[1500:] + 600.0])
    changes = settings.with_changes(settings.preset("default"), {"gyro": {"yaw": yaw}})
    steps = analyze(dataclasses.replace(rec, t=t, gyro=gyro), changes).steps
    before = next(s for s in reversed(steps) if s.t < 30.0)
    after = next(s for s in steps if s.t > 600.0)
    assert after.gyro_deg == pytest.approx(before.gyro_deg, abs=1.0)
    assert abs(after.heading_deg - before.heading_deg) < 1.0


def _turning(scale_deg):
    return settings.with_changes(settings.preset("default"),
                                 {"step_length": {"turn_scale_deg": scale_deg}})


def test_the_turn_factor_shortens_each_step_by_the_gyro_turn_since_the_step_before():
    rec = walk(duration_s=30.0, turn_rate_dps=20.0, noise=0.1, seed=3).recording
    plain = analyze(rec, _turning(0.0)).steps
    turned = analyze(rec, _turning(40.0)).steps
    assert len(plain) == len(turned) > 40
    assert turned[0].length_m == plain[0].length_m  # no step before it
    for before, p, t in zip(turned, plain[1:], turned[1:], strict=False):
        turn = abs(t.gyro_deg - before.gyro_deg)
        assert 8.0 < turn < 13.0  # 20°/s at 1.9 steps a second
        assert t.length_m == pytest.approx(p.length_m / (1.0 + turn / 40.0), rel=1e-9)


def test_the_turn_factor_leaves_a_straight_walk_alone():
    rec = walk(duration_s=20.0, turn_rate_dps=0.0, noise=0.0).recording
    plain = analyze(rec, _turning(0.0)).steps
    turned = analyze(rec, _turning(40.0)).steps
    assert [s.length_m for s in turned] == pytest.approx([s.length_m for s in plain], rel=1e-3)


@pytest.mark.parametrize("sizes", [[1], [3, 50, 1, 128, 17]])
def test_the_turn_factor_streams_as_it_analyses(sizes):
    rec = walk(duration_s=30.0, turn_rate_dps=20.0, noise=0.3, seed=4).recording
    tracker = make_tracker(rec, _turning(40.0))
    events, begin, i = [], 0, 0
    while begin < len(rec):
        stop = min(begin + sizes[i % len(sizes)], len(rec))
        events += tracker.feed(rec.t[begin:stop], rec.acc[begin:stop], rec.gyro[begin:stop],
                               rec.mag[begin:stop])
        begin, i = stop, i + 1
    streamed = [e for e in events + tracker.finish() if isinstance(e, StepEvent)]
    assert_same_steps(analyze(rec, _turning(40.0)).steps, streamed)


def test_decimator_picks_the_same_one_sample_at_a_time():
    from pdr.pipeline.tracker import _Decimator

    t = 3.0 + np.arange(400) / 50.0 + np.random.default_rng(1).normal(0, 1e-4, 400)
    whole, single = _Decimator(0.5), _Decimator(0.5)
    expected = whole.pick(t).tolist()
    got = [i for i in range(len(t)) if len(single.pick(t[i:i + 1]))]
    assert got == expected and len(expected) == 16


def _with_rest_and_bias(w, rest_s=3.0, bias_dps=0.6):
    """``w``'s recording after ``rest_s`` of standing still, its yaw gyro off by
    ``bias_dps`` throughout."""
    rec = w.recording
    dt = rec.t[1] - rec.t[0]
    n = round(rest_s / dt)
    rest_acc = np.tile([0.0, 0.0, 9.80665], (n, 1))
    acc = np.vstack([rest_acc, rec.acc])
    gyro = np.vstack([np.zeros((n, 3)), rec.gyro]) + np.array([0.0, 0.0, math.radians(bias_dps)])
    mag = np.vstack([np.tile(rec.mag[0], (n, 1)), rec.mag])
    t = np.concatenate([np.arange(n) * dt, rec.t + n * dt])
    return dataclasses.replace(rec, t=t, acc=acc, gyro=gyro, mag=mag)


def test_the_bias_read_at_rest_keeps_the_gyro_heading_straight():
    rec = _with_rest_and_bias(walk(duration_s=60.0, noise=0.1, seed=7))
    default = analyze(rec, settings.preset("default")).steps
    unaided = analyze(rec, settings.with_changes(settings.preset("default"),
                                                 {"gyro": {"rest_window_s": 0.0}})).steps
    # 0.6 °/s over the minute's walk turns the gyro alone by 36°; read at rest, by under 1°
    assert abs(unaided[-1].gyro_deg - unaided[0].gyro_deg) > 30.0
    assert abs(default[-1].gyro_deg - default[0].gyro_deg) < 1.0


@pytest.mark.parametrize("sizes", [[1], [3, 50, 1, 128, 17]])
def test_the_bias_read_at_rest_streams_as_it_analyses(sizes):
    rec = _with_rest_and_bias(walk(duration_s=20.0, turn_rate_dps=9.0, noise=0.3, seed=8))
    batch = analyze(rec, settings.preset("default")).steps
    assert len(batch) > 30
    assert_same_steps(batch, stream(rec, "default", sizes))


def test_the_filter_trusts_the_gyro_more_once_its_bias_was_read():
    def gains(recording, q_bias_read):
        chosen = settings.with_changes(settings.preset("default"),
                                       {"kalman": {"q_bias_read_deg2_per_s": q_bias_read}})
        return [s.kalman_gain for s in analyze(recording, chosen).steps]

    rested = _with_rest_and_bias(walk(duration_s=150.0, noise=0.1, seed=9))
    # after the rest every step predicts with q_bias_read: a smaller q, smaller gains
    # (settled, about √(q Δt / r): 0.019 with 0.3 deg²/s, 0.008 with 0.05)
    assert np.mean(gains(rested, 0.05)[-20:]) < 0.6 * np.mean(gains(rested, 0.3)[-20:])
    # a walk never at rest keeps q_deg2_per_s whatever q_bias_read says
    unrested = walk(duration_s=30.0, noise=0.1, seed=9).recording
    assert gains(unrested, 0.05) == gains(unrested, 0.3)
