"""The benchmark runs and reports every figure."""

from juggler_vision.bench import bench


def test_bench_smoke():
    out = bench(repeats=3)
    assert set(out) >= {'stereo_window_us', 'stereo_full_frame_us', 'observer_update_us', 'observer_states_at_us',
                        'observer_states_at_striker_us'}
    assert all(v > 0 for v in out.values())
