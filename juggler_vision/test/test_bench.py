"""The benchmark reports every figure, each in a plausible range, and the window path beats the
full frame (the reason it exists)."""

import math

from juggler_vision.bench import bench, bench_image_path


def test_bench_figures_are_plausible():
    out = bench(repeats=3)
    assert set(out) >= {'stereo_window_us', 'stereo_full_frame_us', 'observer_update_cpu_us',
                        'observer_update_refit_cpu_us', 'observer_update_refit_max_cpu_us',
                        'observer_update_refit_striker_cpu_us',
                        'observer_states_at_us', 'observer_states_at_striker_us'}
    # medians of microseconds: above a clock tick, below half a second even on a loaded machine
    for name, us in out.items():
        assert math.isnan(us) or 0.5 < us < 5e5, (name, us)
    assert out['stereo_window_us'] < out['stereo_full_frame_us'], out


def test_image_path_figures_back_the_docstrings():
    """What lens_distortion and flight_batch say of their costs holds: one centroid is mapped
    for less than rectifying the image, and 32 batched candidates cost less than 32 single ones."""
    out = bench_image_path(repeats=20)
    assert set(out) == {'bayer_rggb8_to_mono8_cpu_us', 'rectify_image_remap_cpu_us',
                        'rectify_centroid_cpu_us', 'labels_16bit_cpu_us', 'labels_32bit_cpu_us',
                        'flight_batch_predict_1_cpu_us', 'flight_batch_predict_32_cpu_us'}
    for name, us in out.items():
        assert 0.5 < us < 5e5, (name, us)
    assert out['rectify_centroid_cpu_us'] < out['rectify_image_remap_cpu_us'], out
    assert out['flight_batch_predict_32_cpu_us'] < 32 * out['flight_batch_predict_1_cpu_us'], out
