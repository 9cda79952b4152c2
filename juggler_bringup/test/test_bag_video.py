"""`juggler analyze --video`: a small bag (joint states + ball truth, no images) to an MP4."""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np
import pytest
from builtin_interfaces.msg import Time
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState

from juggler_bringup import cli
from juggler_bringup.bag_metadata import QosProfile
from juggler_bringup.bag_video import VideoError, read_run, render_bag_video
from juggler_bringup.bag_writer import BagWriter
from juggler_description.robot_models import home_pose
from juggler_msgs.msg import BallState, BallStateArray, ImpactEvent

G = 9.81
RATE = 500
SECONDS = 2.0
#: Buehgler arm at its home pose: paddle level, its centre at (-0.45, 0.12, 0.05)
HOME_Q = (0.0, -math.pi / 2, 0.0)
BALL_XY = (-0.45, 0.12)
REST_Z, APEX_Z = 0.07, 0.5          # ball centre on the paddle / at the apex
V0 = math.sqrt(2 * G * (APEX_Z - REST_Z))
PERIOD = 2 * V0 / G
SIZE = (400, 300)


def _stamp(t: float) -> Time:
    ns = round(t * 1e9)
    return Time(sec=ns // 10**9, nanosec=ns % 10**9)


def ball_z(t: float) -> float:
    """Bounces on the paddle, apex APEX_Z; released at the apex at t = 0."""
    phase = (t + PERIOD / 2) % PERIOD
    return REST_Z + V0 * phase - 0.5 * G * phase * phase


def write_bag(bag_dir: Path, joint_names: tuple[str, ...] = ('joint1', 'joint2', 'joint3'),
              q: tuple[float, ...] = HOME_Q, custom: dict[str, str] | None = None,
              joint_states: bool = True) -> None:
    qos = [QosProfile(depth=50)]
    with BagWriter(bag_dir, custom_data=custom or {}) as bag:
        if joint_states:
            bag.add_topic('/joint_states', 'sensor_msgs/msg/JointState', qos)
        bag.add_topic('/sim/ball_truth', 'juggler_msgs/msg/BallStateArray', qos)
        bag.add_topic('/sim/impacts', 'juggler_msgs/msg/ImpactEvent', qos)
        next_impact = PERIOD / 2
        for k in range(int(SECONDS * RATE) + 1):
            t = k / RATE
            if joint_states:
                # (velocity and effort filled as the simulator does: rclpy serializes a
                # JointState whose trailing sequences are empty with extra bytes, which
                # rosbags rejects as a size mismatch)
                zeros = [0.0] * len(q)
                js = JointState(name=list(joint_names), position=list(q), velocity=zeros,
                                effort=zeros)
                js.header.stamp = _stamp(t)
                bag.write('/joint_states', serialize_message(js), k * 2_000_000)
            ball = BallState(id=0)
            ball.position.x, ball.position.y, ball.position.z = (*BALL_XY, ball_z(t))
            msg = BallStateArray(balls=[ball])
            msg.header.stamp = _stamp(t)
            bag.write('/sim/ball_truth', serialize_message(msg), k * 2_000_000)
            if t >= next_impact:
                impact = ImpactEvent(ball_id=0, body='paddle')
                impact.header.stamp = _stamp(next_impact)
                bag.write('/sim/impacts', serialize_message(impact), k * 2_000_000)
                next_impact += PERIOD


@pytest.fixture(scope='module')
def bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp('video') / 'bag'
    write_bag(path, custom={'scenario': 'one_ball'})
    return path


def read_frames(path: Path) -> list[np.ndarray]:
    cap = cv2.VideoCapture(str(path))
    assert cap.isOpened(), f'cannot open {path}'
    frames = []
    while True:
        ok, frame = cap.read()
        if not ok:
            break
        frames.append(frame)
    cap.release()
    return frames


def test_video_of_a_bag_plays_back_with_the_ball_in_view(bag: Path, tmp_path: Path) -> None:
    out = tmp_path / 'run.mp4'
    result = render_bag_video(bag, out, fps=30, width=SIZE[0], height=SIZE[1], progress=None)
    assert result.robot == 'buehgler'
    # 0 .. 2 s of sim time at 30 fps, both ends included
    assert result.frames == 61
    cap = cv2.VideoCapture(str(out))
    assert cap.get(cv2.CAP_PROP_FPS) == pytest.approx(30.0)
    cap.release()
    frames = read_frames(out)
    assert len(frames) == 61
    assert all(f.shape == (SIZE[1], SIZE[0], 3) for f in frames)

    # The ball where the camera projects it: a frame with the ball in mid flight vs a frame with
    # it on the paddle (the arm does not move). Around the flying ball's pixel the first is
    # orange, the second shows the background there.
    z = np.array([ball_z(k / 30) for k in range(61)])
    high, low = int(np.argmin(np.abs(z - 0.4))), int(np.argmin(z))
    assert z[high] - z[low] > 0.3
    (u, v), = result.camera.project(np.array([[*BALL_XY, z[high]]]), *SIZE)
    assert 20 < u < SIZE[0] - 20 and 40 < v < SIZE[1] - 40, 'ball out of view or under the text'
    r = 2
    patch = (slice(round(v) - r, round(v) + r + 1), slice(round(u) - r, round(u) + r + 1))
    with_ball = frames[high][patch].reshape(-1, 3).astype(float).mean(axis=0)
    background = frames[low][patch].reshape(-1, 3).astype(float).mean(axis=0)
    assert np.abs(with_ball - background).sum() > 120, (with_ball, background)
    b, g, rr = with_ball
    assert rr > 150 and rr > b + 80, f'not the orange ball: BGR {with_ball}'
    # and the rest of the picture barely changes between the two frames (same arm, same view)
    diff = np.abs(frames[high].astype(int) - frames[low].astype(int)).sum(axis=2)
    assert (diff > 60).mean() < 0.02


def test_start_and_duration_pick_the_window(bag: Path, tmp_path: Path) -> None:
    result = render_bag_video(bag, tmp_path / 'part.mp4', fps=20, start=0.5, duration=0.5,
                              width=160, height=120, progress=None)
    assert (result.frames, result.t_start, result.t_end) == (11, 0.5, 1.0)
    assert len(read_frames(result.path)) == 11


def test_cli_wires_the_video_option(bag: Path, tmp_path: Path,
                                    capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / 'cli.mp4'
    assert cli.main(['analyze', str(bag), '--video', str(out), '--video-fps', '10',
                     '--video-size', '160x120', '--video-duration', '1']) == 0
    frames = read_frames(out)
    assert len(frames) == 11 and frames[0].shape == (120, 160, 3)
    captured = capsys.readouterr()
    assert 'strikes' in captured.out            # the analysis summary is still printed
    assert f'wrote {out}' in captured.err       # the video's progress goes to stderr


def test_robot_from_joint_names_metadata_or_a_clear_error(tmp_path: Path) -> None:
    wall = tmp_path / 'wall'
    write_bag(wall, ('joint1', 'joint2', 'joint3', 'joint5', 'joint6'),
              home_pose('wall_arm'))
    assert read_run(wall).robot.name == 'wall_arm'

    unnamed = tmp_path / 'unnamed'
    write_bag(unnamed, ('a', 'b', 'c'), custom={'scenario': 'wall'})
    # the scenario's juggler_sim.robot decides, but the joints the arm needs are not there
    with pytest.raises(VideoError, match=r"no joints \['joint1'"):
        read_run(unnamed)
    unknown = tmp_path / 'unknown'
    write_bag(unknown, ('a', 'b', 'c'))
    with pytest.raises(VideoError, match='cannot tell which robot.*--robot'):
        read_run(unknown)
    no_joints = tmp_path / 'no_joints'
    write_bag(no_joints, joint_states=False)
    with pytest.raises(VideoError, match='has no /joint_states'):
        render_bag_video(no_joints, tmp_path / 'x.mp4', progress=None)
    assert cli.main(['analyze', str(no_joints), '--video', str(tmp_path / 'x.mp4')]) == 2
