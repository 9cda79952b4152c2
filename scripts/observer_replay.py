"""The ball observer's core on a recorded run, two trees side by side: CPU per frame and output.

    .venv/bin/python scripts/observer_replay.py BAG [OLD_TREE] [--rounds N]

Feeds a lockstep bag's ``/ball/measurements`` and ``/joint_states`` to `BallTracker` and
`StrikerContact` as ball_observer_node does in lockstep (the joint states up to each frame's
stamp, then the frame; after each frame the states of the control ticks it releases, with the
striker), once with this tree's juggler_vision and once with OLD_TREE's (a copy of its
juggler_vision package imported under another name), alternating N rounds. Prints, per tree,
the CPU time (`time.process_time`) of a plain frame and of a frame that runs an impact re-fit
(median, p90, max), of `states_at` per tick, and whether the two trees' published states and
committed impacts are bit-identical (else the largest differences).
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
DELAY_NS = 20_000_000  # vision_delay


def load(bag: str):
    """Frames (stamp ns, measurements, exposures) and joint states (stamp ns, q) of the bag."""
    from juggler_description.striker_surface import striker_model
    names = list(striker_model('buehgler').joint_names)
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
    return frames, joints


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


def run(vision: str, frames, joints, surface=None):
    """One pass of the core; returns (plain, refit, states_at CPU s lists, outputs)."""
    obs = importlib.import_module(f'{vision}.ball_observer')
    sc = importlib.import_module(f'{vision}.striker_contact')
    from dataclasses import replace

    from juggler_description.striker_surface import striker_model
    model = striker_model('buehgler')
    striker = model.surface(np.zeros(len(model.joint_names))).name
    fcfg = obs.FilterConfig()
    fcfg = replace(fcfg, restitution=((striker, 0.8), *((s.name, 0.91) for s in model.static)))
    tracker = obs.BallTracker(obs.TrackerConfig(filter=fcfg))
    contact = None if joints is None else sc.StrikerContact(model.surface, len(model.joint_names),
                                                            model.static, sc.BALL_RADIUS)
    if surface is not None:  # the bench juggle's paddle
        contact = sc.StrikerContact(surface, 1)
    plain, refit, states_t, out, impacts, nth = [], [], [], [], [], []
    j, next_tick = 0, 0
    for stamp, ms, exposures in frames:
        while joints is not None and j < len(joints) and joints[j][0] <= stamp:
            contact.add_joint_state(joints[j][0] * 1e-9, joints[j][1])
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
        impacts += [(i, e.time, e.hypothesis, e.probability) for i, e in rep.impacts]
        while next_tick < stamp + DELAY_NS:
            t0 = time.process_time()
            states = tracker.states_at(next_tick * 1e-9, contact)
            states_t.append(time.process_time() - t0)
            for s in states:
                out.append(np.concatenate([[next_tick, s.id], s.position, s.velocity,
                                           s.covariance.ravel()]))
            next_tick += TICK_NS
    return plain, refit, states_t, np.array(out), impacts, nth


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
    args = ap.parse_args(argv)
    surface = None
    if args.bag.startswith('synthetic'):
        frames, joints, surface = synthetic(args.bag == 'synthetic-striker')
    else:
        frames, joints = load(args.bag)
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
            plain, refit, states_t, out, impacts, nth = run(pkg, frames, joints, surface)
            for lst, new in zip(acc[name], (plain, refit, states_t, nth)):
                lst.extend(new)
            outputs[name] = (out, impacts)
    print(f'{len(frames)} frames, {len(joints or ())} joint states, {args.rounds} rounds')
    for name, (plain, refit, states_t, nth) in acc.items():
        print(f'{name}: plain frame   {stats(plain)}')
        print(f'{name}: re-fit frame  {stats(refit)}')
        for k in sorted(set(nth)):
            print(f'{name}:   its frame {k}  {stats([d for d, j in zip(refit, nth) if j == k])}')
        print(f'{name}: states_at     {stats(states_t)}')
        cpu = sum(plain) + sum(refit) + sum(states_t)
        sim = (frames[-1][0] - frames[0][0]) * 1e-9
        print(f'{name}: core CPU-s per sim-s {cpu / args.rounds / sim:.4f} '
              f'(updates {(sum(plain) + sum(refit)) / args.rounds / sim:.4f})')
    if 'old' in outputs:
        (o_old, i_old), (o_new, i_new) = outputs['old'], outputs['new']
        same = o_old.shape == o_new.shape and np.array_equal(o_old, o_new) and i_old == i_new
        print(f'states {o_new.shape[0]}, impacts {len(i_new)}: '
              f'{"bit-identical" if same else "DIFFER"}')
        if not same and o_old.shape == o_new.shape:
            d = np.abs(o_old - o_new)
            print(f'  max |d| position {d[:, 2:5].max():.3g} m, velocity {d[:, 5:8].max():.3g} '
                  f'm/s, covariance {d[:, 8:].max():.3g}; impacts old {len(i_old)} new '
                  f'{len(i_new)}, max |d t| '
                  f'{max((abs(a[1] - b[1]) for a, b in zip(i_old, i_new)), default=0):.3g} s')


if __name__ == '__main__':
    main()
