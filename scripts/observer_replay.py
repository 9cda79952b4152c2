"""The ball observer's core on a recorded run, two trees side by side: CPU per frame and output.

    .venv/bin/python scripts/observer_replay.py BAG [OLD_TREE] [--rounds N] [--realtime MS]
                                                [--per-tick]

Feeds a lockstep bag's ``/ball/measurements`` and ``/joint_states`` to `BallTracker` and
`StrikerContact` as ball_observer_node does, with the observer's parameters of the bag's run
(robot, vision_delay, restitutions): lockstep, each frame releases the states of the ticks
t < stamp + vision_delay, each tick fed the frames exposed by t - vision_delay first (the joint
states up to each frame's stamp); ``--realtime MS``, each frame arrives MS ms after its
exposure, is fed with the joint states up to then and releases the ticks from one tick before
its arrival to realtime_horizon (22 ms) after it. A burst's states come from
`BallTracker.states_over` where the tree has it (``--per-tick``: this tree's `states_at` tick by
tick). Once with this tree's juggler_vision and once with OLD_TREE's (a copy of its
juggler_vision package imported under another name), alternating N rounds. Prints, per tree,
the CPU time (`time.process_time`) of a plain frame's feed and of a frame that runs an impact
re-fit (median, p90, max), the states per tick (each burst's time over its ticks), the feed
and the states per frame; whether the two trees' states and committed impacts are
bit-identical (else the largest differences), and, lockstep, whether the first tree's states
are the bag's own ``/ball/states`` (the replay is the node).
"""

from __future__ import annotations

import argparse
import importlib
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState

from juggler_bringup.bag_reader import BagReader
from juggler_interfaces import conversions as conv
from juggler_interfaces.stamps import to_ns
from juggler_msgs.msg import BallMeasurementArray

TICK_NS = 2_000_000  # 500 Hz
HORIZON_NS = 22_000_000  # real time: realtime_horizon


def load(bag: str):
    """Frames (stamp ns, measurements, exposures), joint states (stamp ns, q) and the observer's
    settings (robot, vision_delay ns, restitution table) of the bag's run."""
    from juggler_bringup.bag_scenario import scenario_from_bag
    from juggler_description.striker_surface import striker_model
    params = scenario_from_bag(bag)[0].parameters.get('ball_observer', {}).get(
        'ros__parameters', {})
    model = striker_model(params.get('robot', 'buehgler'))
    names = list(model.joint_names)
    striker = model.surface(np.zeros(len(names))).name
    settings = (model.robot, int(round(params.get('vision_delay', 0.02) * 1e9)),
                ((striker, params.get('restitution', 0.8)),
                 *((s.name, params.get('wall_restitution', 0.91)) for s in model.static)))
    frames, joints = [], []
    with BagReader(bag) as reader:
        for m in reader.messages(['/ball/measurements', '/joint_states']):
            if m.topic == '/joint_states':
                msg = deserialize_message(m.data, JointState)
                joints.append((to_ns(msg.header.stamp), conv.joint_positions_from_msg(msg, names)))
                continue
            msg = deserialize_message(m.data, BallMeasurementArray)
            left, right = to_ns(msg.left_stamp), to_ns(msg.right_stamp)
            exposures = (left * 1e-9, right * 1e-9) if left and right and left != right else None
            frames.append((to_ns(msg.header.stamp), conv.measurements_from_msg(msg), exposures))
    frames.sort(key=lambda f: f[0])
    joints.sort(key=lambda j: j[0])
    return frames, joints, settings


def synthetic(striker: bool):
    """`python -m juggler_vision.bench`'s 6 s juggle at 60 Hz as frames of one exposure each;
    striker: with its paddle's joint states and surface (the graph's re-fit, with contact
    candidates), else vision only (the re-fit's peak search by Laplace's method)."""
    from types import SimpleNamespace

    from juggler_vision.bench import PADDLE_E, PADDLE_Z, juggle_paddle
    from juggler_vision.synthetic import bouncing_ball, make_rig, noisy_measurements
    rig = make_rig()[0]
    times = np.arange(0.0, 6.0, 1.0 / 60.0)
    p0 = np.array([0.0, 0.0, 0.8])
    truth = bouncing_ball(p0, np.array([0.05, -0.03, 0.0]), times, PADDLE_Z, PADDLE_E)
    meas = noisy_measurements(rig, truth.position, 0.5, np.random.default_rng(0))
    frames = [(int(round(t * 1e9)), [SimpleNamespace(position=z, covariance=r, id=-1,
                                                     velocity_sensitivity=None)], None)
              for t, (z, r) in zip(times, meas)]
    if not striker:
        return frames, None, None
    surface, ticks, heights = juggle_paddle(p0[2], truth.impact_times)
    return frames, [(int(round(t * 1e9)), [h]) for t, h in zip(ticks, heights)], surface


def run(vision: str, frames, joints, settings, surface=None, realtime_ns: int | None = None,
        per_tick: bool = False):
    """One pass of the core as the node runs it; returns (plain, refit frame CPU s, per-tick
    states CPU s, outputs, impacts, the re-fit frames' numbers).

    Lockstep: each frame releases the ticks t < stamp + vision_delay, a tick fed the frames
    exposed at or before t - vision_delay first (with the joint states up to each frame's
    stamp). Real time (realtime_ns = the frame's age on arrival): the frame is fed with the
    joint states up to its arrival, then the ticks from one tick before the arrival to
    HORIZON_NS after it, on the newest joint state's grid. The states of a burst's ticks come
    from `BallTracker.states_over` when the tree has it (unless per_tick), else from
    `states_at` tick by tick.
    """
    obs = importlib.import_module(f'{vision}.ball_observer')
    sc = importlib.import_module(f'{vision}.striker_contact')
    from collections import deque
    from dataclasses import replace

    from juggler_description.striker_surface import striker_model
    robot, delay_ns, e_table = settings
    model = striker_model(robot)
    fcfg = replace(obs.FilterConfig(), restitution=e_table)
    tracker = obs.BallTracker(obs.TrackerConfig(filter=fcfg))
    contact = None if joints is None else sc.StrikerContact(model.surface, len(model.joint_names),
                                                            model.static, sc.BALL_RADIUS)
    if surface is not None:  # the bench juggle's paddle
        contact = sc.StrikerContact(surface, 1)
    over = None if per_tick else getattr(tracker, 'states_over', None)
    plain, refit, states_t, out, impacts, nth = [], [], [], [], [], []
    j, next_tick, queue, newest = 0, 0, deque(), -1

    def feed(frame, joints_until: int) -> None:
        nonlocal j, newest
        stamp, ms, exposures = frame
        while joints is not None and j < len(joints) and joints[j][0] <= joints_until:
            contact.add_joint_state(joints[j][0] * 1e-9, joints[j][1])
            newest = joints[j][0]
            j += 1
        meas = [obs.Measurement(m.position, m.covariance, m.id, m.velocity_sensitivity)
                for m in ms]
        before = any(tr.filt.refitting for tr in tracker._tracks)
        t0 = time.process_time()
        rep = tracker.update(stamp * 1e-9, meas, contact, exposures)
        dt = time.process_time() - t0
        after = [tr.filt._n_after_flag for tr in tracker._tracks if tr.filt.refitting]
        if before or after:
            refit.append(dt)
            # which frame of its re-fit (1 opens it; the last, impact_refit_frames + 1, ends it)
            nth.append(after[0] if after else fcfg.impact_refit_frames + 1)
        else:
            plain.append(dt)
        impacts.extend((i, e.time, e.hypothesis, e.probability) for i, e in rep.impacts)

    def burst(ticks: list[int]) -> None:
        if not ticks:
            return
        ts = [t * 1e-9 for t in ticks]
        t0 = time.process_time()
        per = over(ts, contact) if over else [tracker.states_at(t, contact) for t in ts]
        dt = time.process_time() - t0
        states_t.extend([dt / len(ticks)] * len(ticks))
        for tick, states in zip(ticks, per):
            for s in states:
                out.append(np.concatenate([[tick, s.id, int(s.status), s.last_measurement_time],
                                           s.position, s.velocity, s.covariance.ravel()]))

    for frame in frames:
        stamp = frame[0]
        if realtime_ns is not None:
            now = stamp + realtime_ns
            feed(frame, now)
            phase = newest % TICK_NS if newest >= 0 else 0
            first = now - TICK_NS
            t = first + (phase - first) % TICK_NS
            burst(list(range(t, now + HORIZON_NS + 1, TICK_NS)))
            continue
        queue.append(frame)
        ticks = []
        while next_tick < stamp + delay_ns:
            if queue and queue[0][0] <= next_tick - delay_ns:
                burst(ticks)  # the tracker changes: the ticks so far are one burst
                ticks = []
                while queue and queue[0][0] <= next_tick - delay_ns:
                    f = queue.popleft()
                    feed(f, f[0])
            ticks.append(next_tick)
            next_tick += TICK_NS
        burst(ticks)
    return plain, refit, states_t, np.array(out), impacts, nth


def bag_states(bag: str) -> np.ndarray:
    """The bag's own /ball/states (the node's output) as run's output rows (a bag of one
    BallStateTrajectory a frame, or of one BallStateArray a tick from before them)."""
    from juggler_msgs.msg import BallStateArray, BallStateTrajectory
    rows = []
    with BagReader(bag) as reader:
        per_tick = reader.topics['/ball/states'].type.endswith('BallStateArray')
        messages = [m for r in reader.messages(['/ball/states'])
                    for m in ([deserialize_message(r.data, BallStateArray)] if per_tick else
                              deserialize_message(r.data, BallStateTrajectory).states)]
        for msg in messages:
            for b in conv.balls_from_msg(msg):
                if b.status == 2:  # LOST: the node's own entry, not a tracker state
                    continue
                rows.append(np.concatenate([[to_ns(msg.header.stamp), b.id, b.status,
                                             b.last_measurement_ns * 1e-9], b.position,
                                            b.velocity, b.covariance.ravel()]))
    return np.array(rows)


def stats(xs: list[float]) -> str:
    a = 1e3 * np.array(xs)
    return (f'n {len(a):4d}  median {np.median(a):6.3f}  p90 {np.percentile(a, 90):6.3f}  '
            f'max {a.max():6.3f} ms')


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('bag', help="a lockstep bag, or 'synthetic' / 'synthetic-striker' (the "
                    "bench's juggle, vision only / with its paddle)")
    ap.add_argument('old_tree', nargs='?', help='a checkout whose juggler_vision to compare')
    ap.add_argument('--rounds', type=int, default=2)
    ap.add_argument('--realtime', type=float, metavar='MS', help="the node's real-time bursts, "
                    'each frame arriving MS ms after its exposure (default: lockstep)')
    ap.add_argument('--per-tick', action='store_true',
                    help="this tree's states_at tick by tick, not states_over per burst")
    args = ap.parse_args(argv)
    surface = None
    settings = ('buehgler', 20_000_000, (('paddle', 0.8),))  # the bench's juggle
    if args.bag.startswith('synthetic'):
        frames, joints, surface = synthetic(args.bag == 'synthetic-striker')
    else:
        frames, joints, settings = load(args.bag)
    realtime = None if args.realtime is None else int(round(args.realtime * 1e6))
    trees = {'new': 'juggler_vision'}
    if args.old_tree:
        tmp = Path(tempfile.mkdtemp(prefix='observer_replay_'))
        shutil.copytree(Path(args.old_tree) / 'juggler_vision' / 'juggler_vision',
                        tmp / 'juggler_vision_old')
        sys.path.insert(0, str(tmp))
        trees = {'old': 'juggler_vision_old', **trees}
    acc = {name: ([], [], [], []) for name in trees}
    outputs = {}
    for _ in range(args.rounds):
        for name, pkg in trees.items():
            plain, refit, states_t, out, impacts, nth = run(
                pkg, frames, joints, settings, surface, realtime,
                args.per_tick and name == 'new')
            for lst, new in zip(acc[name], (plain, refit, states_t, nth)):
                lst.extend(new)
            outputs[name] = (out, impacts)
    sim = (frames[-1][0] - frames[0][0]) * 1e-9
    print(f'{len(frames)} frames, {len(joints or ())} joint states, {settings[0]}, '
          f'{"lockstep" if realtime is None else f"real time, frames {args.realtime} ms old"}, '
          f'{args.rounds} rounds')
    for name, (plain, refit, states_t, nth) in acc.items():
        print(f'{name}: plain frame   {stats(plain)}')
        print(f'{name}: re-fit frame  {stats(refit)}')
        for k in sorted(set(nth)):
            print(f'{name}:   its frame {k}  {stats([d for d, j in zip(refit, nth) if j == k])}')
        n_frames = len(plain) + len(refit)
        print(f'{name}: states / tick {stats(states_t)}  ({len(states_t) / n_frames:.2f} ticks '
              f'per frame)')
        feed, states = sum(plain) + sum(refit), sum(states_t)
        print(f'{name}: per frame: feed {1e3 * feed / n_frames:.3f} ms + states '
              f'{1e3 * states / n_frames:.3f} ms; core CPU-s per sim-s '
              f'{(feed + states) / args.rounds / sim:.4f} (feed {feed / args.rounds / sim:.4f})')
    if realtime is None and not args.bag.startswith('synthetic'):
        first, theirs = next(iter(trees)), bag_states(args.bag)
        mine = outputs[first][0]
        mine = mine[mine[:, 0] <= theirs[:, 0].max()]  # the recording ends at the bag's end
        same = mine.shape == theirs.shape and np.array_equal(
            np.delete(mine, 3, 1), np.delete(theirs, 3, 1)) and np.abs(
            mine[:, 3] - theirs[:, 3]).max() < 1e-9
        print(f'{first} vs the bag\'s /ball/states ({theirs.shape[0]} states): '
              f'{"identical" if same else "DIFFER"}')
    if 'old' in outputs:
        (o_old, i_old), (o_new, i_new) = outputs['old'], outputs['new']
        same = o_old.shape == o_new.shape and np.array_equal(o_old, o_new) and i_old == i_new
        print(f'states {o_new.shape[0]}, impacts {len(i_new)}: '
              f'{"bit-identical" if same else "DIFFER"}')
        if not same and o_old.shape == o_new.shape:
            d = np.abs(o_old - o_new)
            print(f'  max |d| position {d[:, 4:7].max():.3g} m, velocity {d[:, 7:10].max():.3g} '
                  f'm/s, covariance {d[:, 10:].max():.3g}; impacts old {len(i_old)} new '
                  f'{len(i_new)}, max |d t| '
                  f'{max((abs(a[1] - b[1]) for a, b in zip(i_old, i_new)), default=0):.3g} s')


if __name__ == '__main__':
    main()
