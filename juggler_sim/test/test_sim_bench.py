"""bench.py runs and reports sane numbers (tiny sizes: a smoke test, not a measurement)."""

from juggler_sim import bench


def test_bench_runs(capsys):
    bench.main(['--repeats', '1', '--steps', '200', '--pairs', '2', '--balls', '1'])
    out = capsys.readouterr().out
    assert 'steps/s' in out and 'stereo pairs/s' in out
