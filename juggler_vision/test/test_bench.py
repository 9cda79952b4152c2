"""The benchmark reports every figure, each in a plausible range, and the window path beats the
full frame (the reason it exists)."""

import math

from juggler_vision.bench import bench


def test_bench_figures_are_plausible():
    out = bench(repeats=3)
    assert set(out) >= {'stereo_window_us', 'stereo_full_frame_us', 'observer_update_us',
                        'observer_states_at_us', 'observer_states_at_striker_us'}
    # medians of microseconds: above a clock tick, below half a second even on a loaded machine
    for name, us in out.items():
        assert math.isnan(us) or 0.5 < us < 5e5, (name, us)
    assert out['stereo_window_us'] < out['stereo_full_frame_us'], out
