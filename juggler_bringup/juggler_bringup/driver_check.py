"""The hardware contract as checks on what a driver sent (core of ``juggler check-driver``; no ROS).

A driver is anything that speaks the simulator's topics (DESIGN.md, "topic contract"): it
publishes ``joint_states``, the two cameras' ``image_raw`` + ``camera_info`` and its
``/diagnostics``, and applies ``joint_torque_cmd``. :mod:`driver_check_node` records what a
running driver sends while it commands a hold, bad commands and then silence; the functions here
turn those recordings into :class:`Check` lines (name, pass / fail, what was measured and, on a
failure, what was expected). Each check is a plain function of recorded samples, so the tests
feed them recordings with known faults.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import numpy as np


@dataclass(frozen=True)
class Check:
    name: str
    passed: bool
    detail: str


@dataclass
class Limits:
    """What the graph needs of a driver (defaults: the Buehgler graph at 500 Hz / 60 Hz)."""

    min_joint_rate: float = 200.0  # Hz: the torque loop's rate
    max_joint_jitter: float = 0.5  # p99 |period - median| / median
    min_camera_rate: float = 30.0  # Hz
    pair_tolerance: float = 0.0  # s: largest left/right stamp difference (stereo_processor)
    hold_tolerance: float = 0.05  # rad: |q - q_hold| after the hold settled
    command_timeout: float = 0.02  # s: a command older than this must give zero torque
    zero_effort: float = 1e-6  # N m: "zero" effort


def table(checks: Sequence[Check]) -> str:
    width = max(len(c.name) for c in checks)
    return '\n'.join(f'{"PASS" if c.passed else "FAIL"}  {c.name.ljust(width)}  {c.detail}'
                     for c in checks)


def _rate(stamps_ns: np.ndarray) -> tuple[float, float]:
    """(median rate Hz, p99 relative jitter) of a stamp sequence."""
    d = np.diff(stamps_ns.astype(np.int64)) * 1e-9
    if d.size < 2:
        return 0.0, float('inf')
    med = float(np.median(d))
    if med <= 0:
        return 0.0, float('inf')
    return 1.0 / med, float(np.percentile(np.abs(d - med), 99) / med)


def _monotonic(stamps_ns: np.ndarray, what: str) -> Check:
    d = np.diff(stamps_ns.astype(np.int64))
    bad = int(np.sum(d <= 0))
    return Check(f'{what} stamps increase', bad == 0 and stamps_ns.size > 1,
                 f'{stamps_ns.size} stamps, {bad} not after the previous one'
                 + ('' if stamps_ns.size > 1 else ' (expected a stream)'))


@dataclass
class JointStream:
    """What came on joint_states: one row per message."""

    names: list[list[str]] = field(default_factory=list)
    stamps_ns: list[int] = field(default_factory=list)
    positions: list[list[float]] = field(default_factory=list)
    velocities: list[list[float]] = field(default_factory=list)
    efforts: list[list[float]] = field(default_factory=list)

    def add(self, names, stamp_ns, position, velocity, effort) -> None:
        self.names.append(list(names))
        self.stamps_ns.append(int(stamp_ns))
        self.positions.append([float(x) for x in position])
        self.velocities.append([float(x) for x in velocity])
        self.efforts.append([float(x) for x in effort])


def check_joint_stream(js: JointStream, joints: Sequence[str], limits: Limits) -> list[Check]:
    if not js.stamps_ns:
        return [Check('joint_states', False, 'nothing received (is the driver running, on this '
                      'ROS_DOMAIN_ID, with reliable QoS?)')]
    out = []
    name_sets = {tuple(n) for n in js.names}
    ok = all(sorted(n) == sorted(joints) for n in name_sets)
    out.append(
        Check(
            "joint names",
            ok,
            f"got {sorted(map(list, name_sets))}, expected {list(joints)}"
            + ("" if ok else " (extra joints: run the ros2_control_bridge or filter)"),
        )
    )
    stamps = np.array(js.stamps_ns)
    out.append(_monotonic(stamps, 'joint_states'))
    rate, jitter = _rate(stamps)
    out.append(Check('joint_states rate', rate >= limits.min_joint_rate,
                     f'{rate:.1f} Hz median (expected >= {limits.min_joint_rate:g} Hz)'))
    out.append(Check('joint_states jitter', jitter <= limits.max_joint_jitter,
                     f'p99 |period - median| = {jitter:.2f} of the period '
                     f'(expected <= {limits.max_joint_jitter:g})'))
    n = [len(x) for x in js.names]
    lengths_ok = all(len(p) == k and len(v) == k for p, v, k in zip(js.positions, js.velocities, n))
    finite = all(np.all(np.isfinite(p)) and np.all(np.isfinite(v))
                 for p, v in zip(js.positions, js.velocities))
    out.append(Check('positions and velocities', lengths_ok and finite,
                     'one finite position and velocity per name' if lengths_ok and finite else
                     'expected one finite position and velocity per joint name in every message'))
    efforts_ok = all(len(e) == k and np.all(np.isfinite(e)) for e, k in zip(js.efforts, n))
    out.append(Check('efforts present', efforts_ok,
                     'one finite effort per name (the applied torque)' if efforts_ok else
                     'expected the applied effort of every joint in every message'))
    return out


@dataclass
class CameraStream:
    """One camera: (stamp, encoding, width, height) per image and the camera_info messages."""

    images: list[tuple[int, str, int, int]] = field(default_factory=list)
    info_stamps_ns: list[int] = field(default_factory=list)
    info: object | None = None  # the newest camera_info (duck-typed sensor_msgs/CameraInfo)


def check_camera(side: str, cam: CameraStream, limits: Limits) -> list[Check]:
    from juggler_vision.image_encoding import SUPPORTED_ENCODINGS
    from juggler_vision.lens_distortion import lens_from_camera_info

    if not cam.images or cam.info is None:
        return [Check(f'{side} camera', False, f'{len(cam.images)} images and '
                      f'{len(cam.info_stamps_ns)} camera_info received (expected both streams)')]
    out = []
    encodings = sorted({e for _, e, _, _ in cam.images})
    out.append(Check(f'{side} encoding', set(encodings) <= set(SUPPORTED_ENCODINGS),
                     f'{encodings} (supported: {", ".join(SUPPORTED_ENCODINGS)})'))
    sizes = sorted({(w, h) for _, _, w, h in cam.images})
    info = cam.info
    size_ok = sizes == [(info.width, info.height)] and info.width > 0
    out.append(Check(f'{side} size', size_ok, f'images {sizes}, camera_info '
                     f'{info.width}x{info.height}'))
    stamps = np.array([s for s, *_ in cam.images])
    out.append(_monotonic(stamps, f'{side} image'))
    rate, _ = _rate(stamps)
    out.append(Check(f'{side} rate', rate >= limits.min_camera_rate,
                     f'{rate:.1f} Hz (expected >= {limits.min_camera_rate:g} Hz)'))
    # images after the newest camera_info may have theirs still in flight when recording stops
    newest_info = max(cam.info_stamps_ns, default=-1)
    judged = [s for s in stamps.tolist() if s <= newest_info]
    unmatched = len(set(judged) - set(cam.info_stamps_ns))
    out.append(Check(f'{side} camera_info stamps', unmatched == 0 and bool(judged),
                     f'{unmatched} of {len(judged)} images without a camera_info of the identical '
                     'stamp' + ('' if unmatched == 0 else ' (expected one camera_info per image)')))
    try:
        p = np.asarray(info.p, float).reshape(3, 4)
        if not (p[0, 0] > 0 and p[1, 1] > 0 and p[2, 2] == 1.0):
            raise ValueError(f'P {p.ravel().tolist()} is not a calibrated projection '
                             '[fx 0 cx Tx; 0 fy cy Ty; 0 0 1 0]')
        lens = lens_from_camera_info(info, side)
        detail = (f'{info.distortion_model or "no model"}, D {np.round(lens.d, 4).tolist()}, '
                  f'fx {p[0, 0]:.1f}, Tx {p[0, 3]:.2f}')
        out.append(Check(f'{side} camera_info K D R P', True, detail))
    except ValueError as exc:
        out.append(Check(f'{side} camera_info K D R P', False, str(exc)))
    return out


def check_stereo_pair(left: CameraStream, right: CameraStream, limits: Limits) -> list[Check]:
    if not left.images or not right.images or left.info is None or right.info is None:
        return []
    out = []
    pl = np.asarray(left.info.p, float).reshape(3, 4)
    pr = np.asarray(right.info.p, float).reshape(3, 4)
    fx_baseline = float(pl[0, 3] - pr[0, 3])
    same_rows = bool(np.allclose(pl[1:], pr[1:]))
    out.append(Check('stereo P pair', fx_baseline > 0,
                     f'fx B = {fx_baseline:.1f} px m (left Tx {pl[0, 3]:.1f}, right Tx '
                     f'{pr[0, 3]:.1f}), ' + ('rows equal (rectified)' if same_rows else
                                             'rows differ (triangulated by reprojection)')
                     + ('' if fx_baseline > 0 else '; expected the right camera at +x of the left '
                        '(right Tx = -fx B < 0, both P in the left rectified frame)')))
    ls = np.array([s for s, *_ in left.images], np.int64)
    rs = np.array([s for s, *_ in right.images], np.int64)
    nearest = np.abs(rs[np.clip(np.searchsorted(rs, ls), 0, rs.size - 1)] - ls)
    before = np.abs(rs[np.clip(np.searchsorted(rs, ls) - 1, 0, rs.size - 1)] - ls)
    offset = np.minimum(nearest, before)[1:-1] if ls.size > 2 else np.minimum(nearest, before)
    worst = float(np.max(offset)) * 1e-9 if offset.size else float('inf')
    median = float(np.median(offset)) * 1e-9 if offset.size else float('inf')
    ok = worst <= limits.pair_tolerance + 1e-12
    advice = '' if ok else (f'; set stereo_processor pair_tolerance >= {worst * 1.5:.4f} s '
                            f'(and pass --pair-tolerance)' if worst < 0.5 / max(
                                _rate(ls)[0], 1e-9) else '; the cameras are not paired at all')
    out.append(Check('stereo pair stamps', ok,
                     f'left-right offset median {median * 1e3:.2f} ms, max {worst * 1e3:.2f} ms '
                     f'(tolerance {limits.pair_tolerance * 1e3:.2f} ms){advice}'))
    return out


def check_hold(q_hold: np.ndarray, q_end: np.ndarray, commanded: np.ndarray,
               reported: np.ndarray, limits: Limits, zero_share: float = 0.0) -> list[Check]:
    """The arm stayed at q_hold under the hold commands, and reports the effort it applied.

    zero_share: the share of joint states in the hold reporting zero effort everywhere (the
    driver found the newest command stale: the command path is slower than command_timeout).
    """
    err = float(np.max(np.abs(q_end - q_hold)))
    out = [Check('hold tracked', err <= limits.hold_tolerance,
                 f'max |q - q_hold| {err:.4f} rad after the hold (expected <= '
                 f'{limits.hold_tolerance:g}); {zero_share:.0%} of the states at zero effort')]
    if commanded.size and reported.size:
        gap = float(np.max(np.abs(commanded - reported)))
        scale = max(float(np.max(np.abs(commanded))), 1.0)
        out.append(Check('effort is the applied command', gap <= 0.05 * scale,
                         f'max |commanded - reported| {gap:.3f} N m over the hold (expected the '
                         'applied torque, clipped at the limits)'))
    return out


def check_refusals(counted: dict[str, int], sent: Sequence[str]) -> list[Check]:
    """Each bad command (by kind) raised the driver's rejected count on /diagnostics."""
    return [Check(f'refuses {kind}', counted.get(kind, 0) >= 1,
                  f'/diagnostics rejected count rose by {counted.get(kind, 0)}'
                  + ('' if counted.get(kind, 0) >= 1 else
                     ' (expected the driver to count a refused command)'))
            for kind in sent]


def sustained_zero(stamps_ns: Sequence[int], efforts: Sequence[Sequence[float]], after_ns: int,
                   zero: float) -> int | None:
    """Stamp from which every reported effort stays zero, among the states after ``after_ns``
    (a single zero row is not it: a driver that gets commands late zeroes now and then)."""
    found = None
    for stamp, e in zip(stamps_ns, efforts):
        if stamp <= after_ns:
            continue
        if e and max(map(abs, e)) <= zero:
            found = stamp if found is None else found
        else:
            found = None
    return found


def check_stale(last_command_ns: int | None, zero_stamp_ns: int | None, limits: Limits,
                joint_period_ns: int, stamps_ns: Sequence[int]) -> Check:
    """Silence after a command gives zero effort within command_timeout (+ two periods).

    What is checked is the driver's output: every joint state it published for a tick after
    the deadline (the last command's stamp + command_timeout + two periods: the tick the
    timeout falls in, and the one the zero torque is reported at) reports zero effort. A
    driver that skips cycles under load (a missed tick is never published) shows its first
    zero at the first state it publishes after the deadline, which is on time: so the zero
    may come after the deadline only if no state was published between the two.
    """
    if last_command_ns is None:
        return Check('stale command -> zero effort', False, 'no command was sent')
    if zero_stamp_ns is None:
        return Check('stale command -> zero effort', False, 'the reported effort never went to '
                     'zero after the commands stopped (expected a command timeout)')
    delay = (zero_stamp_ns - last_command_ns) * 1e-9
    deadline = last_command_ns + round((limits.command_timeout + 2 * joint_period_ns * 1e-9) * 1e9)
    published = [s for s in stamps_ns if deadline <= s < zero_stamp_ns]
    skipped = ''
    if delay * 1e9 > deadline - last_command_ns and not published:
        skipped = ' (no state published between the deadline and the zero: skipped cycles)'
    return Check('stale command -> zero effort', not published,
                 f'zero {delay * 1e3:.1f} ms after the last command\'s stamp (expected <= '
                 f'command_timeout {limits.command_timeout * 1e3:.0f} ms + 2 periods, or the '
                 f'first state published after that){skipped}'
                 + (f'; {len(published)} states after the deadline with effort'
                    if published else ''))
