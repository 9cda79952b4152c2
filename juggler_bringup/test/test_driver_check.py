"""driver_check: each contract check on recordings with a known fault."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from juggler_bringup.driver_check import (
    CameraStream,
    JointStream,
    Limits,
    check_camera,
    check_hold,
    check_joint_stream,
    check_refusals,
    check_stale,
    check_stereo_pair,
    sustained_zero,
    table,
)

J = ['joint1', 'joint2', 'joint3']
MS = 1_000_000


def stream(n=200, period=2 * MS, names=J, effort=True, jitter=0.0, seed=0) -> JointStream:
    rng = np.random.default_rng(seed)
    js = JointStream()
    for k in range(n):
        stamp = int(k * period + rng.uniform(-jitter, jitter) * period)
        js.add(names, stamp, [0.0] * len(names), [0.0] * len(names),
               [1.0] * len(names) if effort else [])
    return js


def by_name(checks):
    return {c.name: c for c in checks}


def test_a_good_joint_stream_passes_and_faults_fail_by_name():
    assert all(c.passed for c in check_joint_stream(stream(), J, Limits()))
    bad = by_name(check_joint_stream(stream(names=['j1', 'joint2', 'joint3']), J, Limits()))
    assert not bad['joint names'].passed and 'j1' in bad['joint names'].detail
    assert not by_name(check_joint_stream(stream(period=10 * MS), J, Limits()))[
        'joint_states rate'].passed
    assert not by_name(check_joint_stream(stream(jitter=0.45), J, Limits()))[
        'joint_states jitter'].passed
    assert not by_name(check_joint_stream(stream(effort=False), J, Limits()))[
        'efforts present'].passed
    js = stream()
    js.stamps_ns[50] = js.stamps_ns[49]
    assert '1 not after' in by_name(check_joint_stream(js, J, Limits()))[
        'joint_states stamps increase'].detail
    assert not check_joint_stream(JointStream(), J, Limits())[0].passed


def _info(tx=0.0, d=(0.0,) * 5, model='plumb_bob', width=640, p00=600.0):
    return SimpleNamespace(width=width, height=480, distortion_model=model, d=list(d),
                           k=[600.0, 0, 320, 0, 600.0, 240, 0, 0, 1], r=list(np.eye(3).ravel()),
                           p=[p00, 0, 320, tx, 0, 600.0, 240, 0, 0, 0, 1, 0])


def camera(offset_ns=0, encoding='mono8', info=None, n=60) -> CameraStream:
    cam = CameraStream(info=info or _info())
    for k in range(n):
        s = k * 16_666_667 + offset_ns
        cam.images.append((s, encoding, 640, 480))
        cam.info_stamps_ns.append(s)
    return cam


def test_camera_checks():
    assert all(c.passed for c in check_camera('left', camera(), Limits()))
    assert not by_name(check_camera('left', camera(encoding='yuv422'), Limits()))[
        'left encoding'].passed
    assert not by_name(check_camera('left', camera(info=_info(width=320)), Limits()))[
        'left size'].passed
    lens = by_name(check_camera('left', camera(info=_info(model='fisheye', d=(0.1, 0, 0, 0))),
                                Limits()))['left camera_info K D R P']
    assert not lens.passed and 'fisheye' in lens.detail
    assert not by_name(check_camera('left', camera(info=_info(p00=0.0)), Limits()))[
        'left camera_info K D R P'].passed
    late = camera()
    late.info_stamps_ns = late.info_stamps_ns[:-2]  # the last two still in flight: fine
    assert by_name(check_camera('left', late, Limits()))['left camera_info stamps'].passed
    del late.info_stamps_ns[10]
    assert '1 of 58 images' in by_name(check_camera('left', late, Limits()))[
        'left camera_info stamps'].detail


def test_pair_stamps_offset_gets_the_tolerance_advice():
    left, right = camera(), camera(offset_ns=3 * MS, info=_info(tx=-120.0))
    checks = by_name(check_stereo_pair(left, right, Limits()))
    assert checks['stereo P pair'].passed
    assert not checks['stereo pair stamps'].passed
    assert 'pair_tolerance >= 0.0045' in checks['stereo pair stamps'].detail
    assert by_name(check_stereo_pair(left, right, Limits(pair_tolerance=0.004)))[
        'stereo pair stamps'].passed
    assert not by_name(check_stereo_pair(left, camera(info=_info(tx=120.0)), Limits()))[
        'stereo P pair'].passed


def test_hold_refusals_and_stale():
    ok = check_hold(np.zeros(3), np.full(3, 0.01), np.ones(3), np.ones(3), Limits())
    assert all(c.passed for c in ok)
    sag = check_hold(np.zeros(3), np.array([0.0, 0.2, 0.0]), np.ones(3), np.zeros(3), Limits())
    assert not any(c.passed for c in sag)
    refusals = by_name(check_refusals({'NaN': 1, 'wrong names': 0}, ['NaN', 'wrong names']))
    assert refusals['refuses NaN'].passed and not refusals['refuses wrong names'].passed
    stamps = [k * 2 * MS for k in range(40)]
    efforts = [[1.0] * 3] * 5 + [[0.0] * 3] + [[1.0] * 3] * 6 + [[0.0] * 3] * 29
    zero = sustained_zero(stamps, efforts, 0, 1e-6)
    assert zero == stamps[12]  # the lone zero row at 10 ms is not it
    assert check_stale(0, zero, Limits(), 2 * MS, stamps).passed
    assert not check_stale(0, 60 * MS, Limits(), 2 * MS, stamps).passed
    assert not check_stale(0, None, Limits(), 2 * MS, stamps).passed
    # skipped cycles under load: no state published from 22 ms to 40 ms, the first one after
    # the deadline (20 ms + 2 periods) is the zero: on time
    gap = [2 * MS * k for k in range(12)] + [40 * MS, 42 * MS]
    assert check_stale(0, 40 * MS, Limits(), 2 * MS, gap).passed
    # ... but a state published after the deadline still with effort is late
    late = [2 * MS * k for k in range(14)] + [40 * MS]
    assert not check_stale(0, 40 * MS, Limits(), 2 * MS, late).passed
    assert table(ok).startswith('PASS  hold tracked')
