import numpy as np
import pytest

from pdr.pipeline.buffer import SampleBuffer
from pdr.pipeline.step_detection import SIGNAL, TIME, StepDetector
from pdr.settings import StepDetection


def detect(signal, rate=10.0, **overrides):
    settings = StepDetection(**{"min_interval_s": 0.3, "max_duration_s": 1.5,
                                "min_amplitude": 1.0, **overrides})
    buf = SampleBuffer()
    t = np.arange(len(signal)) / rate if len(signal) else np.empty(0)
    buf.append({TIME: t, SIGNAL: np.asarray(signal, dtype=float)})
    detector = StepDetector(settings)
    steps, cands = detector.scan(buf)
    more_steps, more_cands = detector.finish(buf)
    return steps + more_steps, cands + more_cands


def test_empty():
    assert detect([]) == ([], [])


def test_flat():
    steps, cands = detect(np.zeros(50))
    assert steps == [] and cands == []


def test_two_crossings_make_one_step_with_its_extremes():
    #            0   1   2   3   4   5   6   7   8
    signal = [-1, 1, 2, 1, -1, -2, -1, 1, 1]
    steps, cands = detect(signal)
    assert (steps[0].start, steps[0].stop) == (1, 7)
    assert steps[0].a_max == 2 and steps[0].a_min == -2
    assert [c.verdict for c in cands][:2] == ["start", "step"]


def test_fast_false_crossing_is_rejected_as_too_soon():
    # a dip below zero right after the start (figure 3.2) crosses up again at index 3
    signal = [-1, 1, -0.1, 1, 2, 1, -1, -2, -1, 1]
    steps, cands = detect(signal)
    verdicts = [(c.verdict, round(c.value, 3)) for c in cands]
    assert ("too_soon", 0.2) in verdicts
    assert steps[0].start == 1 and steps[0].stop == 9


def test_weak_stretch_is_no_step():
    signal = [-0.1, 0.1, 0.2, -0.2, -0.1, 0.1, 0.1, -0.1, 0.1]
    steps, cands = detect(signal)
    assert steps == []
    assert "too_weak" in [c.verdict for c in cands]


def test_open_stretch_is_closed_by_time_out():
    signal = [-1, 1, 2, 1, -1, -2, -1] + [-0.5] * 30
    steps, _ = detect(signal)
    assert len(steps) == 1 and steps[0].closed_by == "timeout"
    assert steps[0].t_end == pytest.approx(1.5, abs=0.11)


def test_last_stretch_is_closed_at_the_end():
    signal = [-1, 1, 2, 1, -1, -2, -1]
    steps, _ = detect(signal)
    assert len(steps) == 1 and steps[0].closed_by == "end"


def test_chunked_scan_finds_the_same_steps():
    rng = np.random.default_rng(3)
    t = np.arange(1500) / 50.0
    signal = 2 * np.sin(2 * np.pi * 1.8 * t) + 0.3 * rng.normal(size=t.size)
    settings = StepDetection(min_interval_s=0.3, max_duration_s=1.5, min_amplitude=1.0)
    whole, whole_c = detect(signal, rate=50.0)
    buf, det = SampleBuffer(), StepDetector(settings)
    steps, cands = [], []
    for a in range(0, t.size, 13):
        buf.append({TIME: t[a:a + 13], SIGNAL: signal[a:a + 13]})
        s, c = det.scan(buf)
        steps += s
        cands += c
        buf.drop_before(det.keep_from)
    s, c = det.finish(buf)
    assert steps + s == whole and cands + c == whole_c
