"""CPU per frame from the camera's render to the processor's measurement, stage by stage.

    .venv/bin/python scripts/frame_chain_cpu.py [--robot buehgler|wall_arm] [--frames N]
        [--trees OLD NEW ...]

Drives the real node classes in one process, without DDS between them: the stereo_camera node
exposes a ball flying through the view (arm at home, the camera's own noise model), its four
messages are serialized as ``publish`` does (Python message -> C struct -> CDR) and
deserialized as the processor's ``take`` does (a processor that subscribes raw: its own views
of the bytes, ``StereoProcessorNode.view``), and the stereo_processor node (lockstep) measures
them with the true ball state as its window prior (what the observer gives it). Each stage is
timed by ``time.process_time`` (all threads: llvmpipe and OpenCV use several), medians in ms.
The DDS transport itself (the shared-memory copy of each image) is not in these figures; the
graph's per-process CPU (``juggler bench --graph``) has it.

With ``--trees``, each tree (a checkout) is run in turn in its own interpreter with its packages
first on PYTHONPATH, alternating, so the trees are compared side by side in one run.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import time

PACKAGES = ['juggler_sim', 'juggler_vision', 'juggler_control', 'juggler_bringup', 'juggler_msgs',
            'juggler_description']
STAGES = ('render', 'camera_messages', 'serialize', 'deserialize', 'processor', 'detect',
          'camera_total', 'processor_total', 'chain_total')


class _Timed:
    """Wraps a callable and adds its CPU time to ``self.spent``."""

    def __init__(self, fn):
        self.fn, self.spent = fn, 0.0

    def __call__(self, *args, **kwargs):
        t0 = time.process_time()
        try:
            return self.fn(*args, **kwargs)
        finally:
            self.spent += time.process_time() - t0


def measure(robot: str, frames: int) -> dict[str, float]:
    import numpy as np
    import rclpy
    from rclpy.parameter import Parameter
    from rclpy.serialization import deserialize_message, serialize_message
    from sensor_msgs.msg import CameraInfo, Image

    from juggler_interfaces import conversions as conv
    from juggler_sim.robots import get_robot
    from juggler_sim.stereo_camera_node import StereoCameraNode
    from juggler_sim.stereo_geometry import StereoGeometry
    from juggler_vision.stereo_processor_node import StereoProcessorNode

    rclpy.init()
    desc = get_robot(robot)
    geometry = StereoGeometry(desc.stereo)
    left = geometry.cameras[0]
    pose = [*left.position.tolist(), *left.quaternion_xyzw().tolist()]
    common = [Parameter('robot', value=robot)]
    camera = StereoCameraNode(parameter_overrides=common)
    processor = StereoProcessorNode(parameter_overrides=[
        Parameter('camera_pose', value=pose), Parameter('distance_range', value=[1.0, 5.0])])
    render = _Timed(camera.renderer.render_pair)
    camera.renderer.render_pair = render
    # the processor's detector is built at its first frame; wrapped then
    found = []
    publish = processor.pub.publish

    def counted(msg):
        found.append(len(msg.measurements))
        publish(msg)

    processor.pub.publish = counted
    q = np.zeros(len(desc.joint_names))
    start = np.array(desc.ball_start, float)
    rate, g = 60.0, 9.81
    t_flight = 2 * 3.0 / g                         # thrown up at 3 m/s from the start point
    kinds = [('left', 'info'), ('right', 'info'), ('left', 'image'), ('right', 'image')]
    types = {'info': CameraInfo, 'image': Image}
    rows: dict[str, list[float]] = {s: [] for s in STAGES}
    # a processor that subscribes raw (camera_views) decodes the bytes itself
    raw = hasattr(processor, 'view')
    detect = None
    for k in range(frames + 10):
        t = (k % int(t_flight * rate)) / rate
        x = start + np.array([0.0, 0.0, 3.0 * t - 0.5 * g * t * t])
        v = np.array([0.0, 0.0, 3.0 - g * t])
        stamp = int(1e9) + k * int(1e9 / rate)
        truth = conv.ball_state_array(stamp, [conv.Ball(0, x, v)])
        processor.priors = truth                   # the observer's state at the exposure
        render.spent = 0.0
        t0 = time.process_time()
        out = camera._expose(stamp, q, truth)
        t1 = time.process_time()
        blobs = [serialize_message(msg) for _, msg in out]
        t2 = time.process_time()
        if raw:        # the processor takes the bytes: its views are the deserialization
            msgs = [processor.view(side, kind, b) for b, (side, kind) in zip(blobs, kinds)]
        else:
            msgs = [deserialize_message(b, types[kind]) for b, (_, kind) in zip(blobs, kinds)]
        t3 = time.process_time()
        if detect is not None:
            detect.spent = 0.0
        for (side, kind), msg in zip(kinds, msgs):
            processor._take(side, kind, msg)
        t4 = time.process_time()
        if detect is None and processor.detector is not None:
            detect = _Timed(processor.detector.process)
            processor.detector.process = detect
        if k < 10:
            continue                               # warm-up: contexts, shaders, the rig
        rows['render'].append(render.spent)
        rows['camera_messages'].append(t1 - t0 - render.spent)
        rows['serialize'].append(t2 - t1)
        rows['deserialize'].append(t3 - t2)
        rows['detect'].append(detect.spent)
        rows['processor'].append(t4 - t3 - detect.spent)
        rows['camera_total'].append(t2 - t0)
        rows['processor_total'].append(t4 - t2)
        rows['chain_total'].append(t4 - t0)
    counts = processor.diag.counts
    windows = getattr(camera.renderer, 'windows_rendered', 0)
    culled = getattr(camera.renderer, 'geoms_culled', 0)
    camera.destroy_node()
    processor.destroy_node()
    rclpy.shutdown()
    result = {s: 1e3 * statistics.median(v) for s, v in rows.items()}
    # means too: the full-frame search (every 10th frame) is not in the medians
    for stage in ('detect', 'processor_total', 'chain_total'):
        result[f'mean_{stage}'] = 1e3 * statistics.fmean(rows[stage])
    result['frames'] = len(rows['chain_total'])
    # every frame measured (the warm-up's included), and how many found the ball
    result['processor_frames'] = counts['frames']
    result['full_frame_searches'] = counts['full_frame_searches']
    result['frames_with_ball'] = sum(1 for n in found if n)
    result['windows'] = windows
    result['geoms_culled_per_window'] = culled / max(windows, 1)
    return result


def _print(name: str, res: dict[str, float]) -> None:
    print(f'{name}: ' + ', '.join(f'{s} {res[s]:.3f}' for s in STAGES)
          + f' (ms CPU per frame, medians of {res["frames"]}; means: detect '
          f'{res.get("mean_detect", math.nan):.3f}, processor '
          f'{res.get("mean_processor_total", math.nan):.3f}, chain '
          f'{res["mean_chain_total"]:.3f}; ball measured in {res["frames_with_ball"]} of '
          f'{res["processor_frames"]} frames, {res["full_frame_searches"]} full-frame '
          f'searches; {res["windows"]} windows rendered, {res["geoms_culled_per_window"]:.1f} '
          'geoms culled per window)', flush=True)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--robot', default='buehgler')
    ap.add_argument('--frames', type=int, default=300)
    ap.add_argument('--trees', nargs='*', default=[])
    ap.add_argument('--rounds', type=int, default=2)
    ap.add_argument('--json', action='store_true', help=argparse.SUPPRESS)
    a = ap.parse_args()
    if not a.trees:
        res = measure(a.robot, a.frames)
        print('RESULT ' + json.dumps(res) if a.json else '', end='\n' if a.json else '')
        if not a.json:
            _print(a.robot, res)
        return 0
    runs: dict[str, list[dict[str, float]]] = {t: [] for t in a.trees}
    for _ in range(a.rounds):
        for tree in a.trees:
            env = dict(os.environ, PYTHONPATH=':'.join(f'{tree}/{p}' for p in PACKAGES))
            out = subprocess.run([sys.executable, __file__, '--robot', a.robot, '--frames',
                                  str(a.frames), '--json'], env=env, capture_output=True,
                                 text=True, check=True).stdout
            res = json.loads(next(ln for ln in out.splitlines() if ln.startswith('RESULT'))[7:])
            runs[tree].append(res)
            _print(tree, res)
    for tree, rs in runs.items():
        _print(f'{tree} (median of {len(rs)} rounds)',
               {k: statistics.median(r[k] for r in rs) for k in rs[0]})
    return 0


if __name__ == '__main__':
    sys.exit(main())
