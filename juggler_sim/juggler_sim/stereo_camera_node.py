"""stereo_camera: the simulated stereo cameras (on hardware, the camera driver takes its place).

Renders both cameras from the state the simulator publishes at each exposure instant, its
camera trigger (``sim/exposure/joint_states`` + ``sim/exposure/ball_truth``, at the simulator's
``camera_rate``), with its own copy of the model, so physics and rendering run on different
cores. Publishes ``stereo/{left,right}/image_raw`` (mono8) and ``stereo/{left,right}/camera_info``,
all four stamped with the exposure time, as soon as the pair is rendered; in lockstep the two
camera_info go out as soon as the camera is triggered, before rendering: the observer's
exposure notice (ball_observer ``exposure_topic``). (Lockstep has no
delivery latency to model: the observer's ``vision_delay`` decides which frames count at a tick;
in real time the latency is the real render and transport time.) A dropped frame is published as its
two camera_info messages and two *empty* images (0 x 0, no data) with the exposure stamp: a
triggered camera knows it fired, and the stereo processor turns that into an empty measurement array
marked ``frame_dropped``, which keeps the lockstep observer from waiting for a frame that will never
come (docs/architecture.md). A hardware driver in real time simply publishes nothing for a lost
frame; nothing waits there.

Real time (``lockstep`` false): frames are stamped at exposure (the trigger's wall-clock stamp)
and delivered when rendered, as a camera driver delivers after read-out. A trigger that is
already older than ``max_trigger_age`` when the renderer gets to it (the renderer fell behind)
is skipped, as a camera drops a frame it cannot read out in time: counted as
``frames_skipped_late``, nothing published.
"""

from __future__ import annotations

import array

import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import CameraInfo, Image, JointState

from juggler_interfaces import conversions as conv
from juggler_interfaces import qos, topics
from juggler_interfaces.diagnostics import NodeDiagnostics
from juggler_interfaces.node_main import run_node
from juggler_interfaces.parameters import describe as _d
from juggler_interfaces.stamps import from_ns, sec_to_ns, to_ns
from juggler_msgs.msg import BallStateArray
from juggler_sim.scene import SceneOptions, get_robot
from juggler_sim.stereo_rig import CameraModel, CameraNoise, StereoConfig, StereoRenderer
from juggler_sim.window_render import DEFAULT_WINDOW, WindowedStereoRenderer


def camera_info_msg(camera: CameraModel, stamp_ns: int) -> CameraInfo:
    fields = camera.camera_info()
    msg = CameraInfo(width=fields['width'], height=fields['height'],
                     distortion_model=fields['distortion_model'])
    msg.header.stamp = from_ns(stamp_ns)
    msg.header.frame_id = fields['frame_id']
    msg.d, msg.k, msg.r, msg.p = fields['d'], fields['k'], fields['r'], fields['p']
    return msg


def image_msg(image: np.ndarray, frame_id: str, stamp_ns: int, msg: Image | None = None
              ) -> Image:
    """A mono8 Image of ``image``: a new message, or ``msg`` refilled (publish serializes
    before it returns, so a published message can be refilled for the next frame)."""
    msg = msg if msg is not None else Image(encoding='mono8', is_bigendian=0)
    msg.height, msg.width = image.shape
    msg.step = image.shape[1]
    conv.set_stamp(msg.header.stamp, stamp_ns)
    msg.header.frame_id = frame_id
    # One copy of the pixels into the array the message holds (``data = image.tobytes()`` made
    # two: the bytes, then the field's array.array from them)
    data = array.array('B')
    data.frombytes(np.ascontiguousarray(image, np.uint8))
    msg.data = data
    return msg


class StereoCameraNode(Node):
    def __init__(self, **kwargs) -> None:
        super().__init__('stereo_camera', **kwargs)
        p = self.declare_parameter
        self.lockstep = p('lockstep', True, _d('render every trigger (false: real time)')).value
        self.max_age_ns = sec_to_ns(p('max_trigger_age', 0.02,
                                      _d('real time: skip a trigger older than this, s')).value)
        robot = get_robot(p('robot', 'buehgler', _d('robot model: buehgler or wall_arm')).value)
        default = robot.stereo
        n_balls = p('ball_count', 1, _d('ball slots in the scene (as the simulator)')).value
        seed = p('seed', 0, _d('noise seed')).value
        config = StereoConfig(
            width=p('width', default.width, _d('image width, px')).value,
            height=p('height', default.height, _d('image height, px')).value,
            fx=p('fx', default.fx, _d('focal length, px')).value,
            baseline=p('baseline', default.baseline, _d('stereo baseline, m')).value,
            position=tuple(p('position', list(default.position),
                             _d('midpoint of the optical centres, world, m')).value),
            target=tuple(p('target', list(default.target),
                           _d('point the cameras look at, world, m')).value),
            off_axis=p('off_axis', default.off_axis,
                       _d('shift the principal points so the target is centred in both')).value,
            noise=CameraNoise(
                pixel_sigma=p('pixel_sigma', default.noise.pixel_sigma,
                              _d('image jitter per axis, px')).value,
                intensity_sigma=p('intensity_sigma', default.noise.intensity_sigma,
                                  _d('grey-level noise, 0-255 units')).value,
                drop_probability=p('drop_probability', default.noise.drop_probability,
                                   _d('probability a frame is lost')).value))
        window = p('render_window', DEFAULT_WINDOW,
                   _d('render only a square of this many px around each ball (the same image: '
                      'all else is black; juggler_sim.window_render); 0: the full frame')).value
        options = SceneOptions(robot=robot, n_balls=int(n_balls), stereo=config)
        self.renderer = (WindowedStereoRenderer(options, seed=int(seed), window=int(window))
                         if window > 0 else StereoRenderer(options, seed=int(seed)))
        self.joint_names = list(robot.joint_names)
        self.cameras = self.renderer.geometry.cameras

        self.diag = NodeDiagnostics(self)
        # real time: where the frames' latency accumulates (trigger taken, frame published)
        self.ages = (None if self.lockstep else
                     (self.diag.frame_age('trigger'), self.diag.frame_age('published')))
        self.info_pubs = [self.create_publisher(CameraInfo, t, qos.SENSOR)
                          for t in (topics.LEFT_CAMERA_INFO, topics.RIGHT_CAMERA_INFO)]
        self.image_pubs = [self.create_publisher(Image, t, qos.IMAGE)
                           for t in (topics.LEFT_IMAGE, topics.RIGHT_IMAGE)]
        # refilled each frame (the calibration is fixed: only the stamp of camera_info changes;
        # building the two camera_info and two images cost ~0.6 ms a frame)
        self._infos = [camera_info_msg(cam, 0) for cam in self.cameras]
        self._images = [Image(encoding='mono8', is_bigendian=0) for _ in self.cameras]
        self.create_subscription(JointState, topics.SIM_EXPOSURE_JOINT_STATES, self._on_joints,
                                 qos.SENSOR)
        self.create_subscription(BallStateArray, topics.SIM_EXPOSURE_BALL_TRUTH, self._on_truth,
                                 qos.SENSOR)
        self.joints: dict[int, np.ndarray] = {}
        self.truth: dict[int, BallStateArray] = {}
        self.last_exposed: int | None = None   # stamp of the newest frame rendered
        self.last_frame: list = []             # its messages, (publisher, message), as sent
        self.max_lead_ns = sec_to_ns(p('max_stamp_lead', 2.0, _d(
            'a trigger stamped further ahead of this node\'s clock is refused, s (its frame '
            'would make every real frame after it late)')).value)
        left, right = self.cameras
        self.get_logger().info(
            f'{config.width}x{config.height}, fx {config.fx:g} px, '
            f'baseline {config.baseline:g} m; left optical frame at {left.position.round(4)} '
            f'(xyzw {left.quaternion_xyzw().round(6)}) in world')

    def _refused(self, stamp: int, what: str) -> bool:
        """Whether a trigger is refused: stamped far ahead of the clock, or for a frame already
        exposed (the lockstep simulator's resend of a stalled tick: rendering it again would
        publish the frame twice and draw its noise again, which shifts every later frame's
        noise; seen: a run with resends diverged at its 2nd impact)."""
        lead = stamp - self.get_clock().now().nanoseconds
        if lead > self.max_lead_ns:
            self.diag.reject('future_trigger', f'{what} stamped {stamp * 1e-9:.4f} s, '
                             f'{lead * 1e-9:.3g} s ahead of the clock; expected at most '
                             f'{self.max_lead_ns * 1e-9:g} s')
            return True
        if self.last_exposed is None or stamp > self.last_exposed:
            return False
        if stamp == self.last_exposed and what == 'joint_states':
            # The simulator's resend of a stalled tick: a reader that matched late may have
            # lost this frame, so it goes out again as it was (not rendered again).
            for pub, msg in self.last_frame:
                pub.publish(msg)
            self.diag.count('frames_resent')
            return True
        if stamp == self.last_exposed:
            return True
        self.diag.reject('repeated_trigger', f'{what} stamped {stamp * 1e-9:.4f} s: that frame '
                         f'is exposed (newest {self.last_exposed * 1e-9:.4f} s)')
        return True

    def _on_joints(self, msg: JointState) -> None:
        if self._refused(to_ns(msg.header.stamp), 'joint_states'):
            return
        try:
            q, _ = conv.joint_state_from_msg(msg, self.joint_names)
        except ValueError as exc:
            self.diag.reject('bad_joint_state', str(exc))
            return
        self.joints[to_ns(msg.header.stamp)] = q
        self._advance()

    def _on_truth(self, msg: BallStateArray) -> None:
        if self._refused(to_ns(msg.header.stamp), 'ball_truth'):
            return
        try:
            conv.balls_from_msg(msg)
        except ValueError as exc:
            self.diag.reject('bad_ball_truth', str(exc))
            return
        self.truth[to_ns(msg.header.stamp)] = msg
        self._advance()

    def _advance(self) -> None:
        """Expose and publish every frame whose two trigger messages have both arrived."""
        for stamp in sorted(set(self.joints) & set(self.truth)):
            q, truth = self.joints.pop(stamp), self.truth.pop(stamp)
            self.last_exposed = stamp
            if not self.lockstep:
                now = self.get_clock().now().nanoseconds
                self.ages[0].at(now, stamp)
                if now - stamp > self.max_age_ns:
                    self.diag.count('frames_skipped_late')
                    continue
            for info in self._infos:
                conv.set_stamp(info.header.stamp, stamp)
            infos = list(zip(self.info_pubs, self._infos))
            if self.lockstep:
                # the exposure notice: the lockstep observer releases the ticks this frame
                # proves decided (none of which use its content) while the pair is rendered
                for pub, msg in infos:
                    pub.publish(msg)
            images = self._expose(stamp, q, truth)
            self.last_frame = infos + images
            for pub, msg in (images if self.lockstep else self.last_frame):
                pub.publish(msg)
            if self.ages is not None:
                self.ages[1].at(self.get_clock().now().nanoseconds, stamp)
        # A trigger whose partner never comes (a lost message) must not pile up.
        for buffer in (self.joints, self.truth):
            for old in sorted(buffer)[:-50]:
                self.diag.reject('unpaired_trigger', f'exposure state {old * 1e-9:.4f} s '
                                 f'never got its partner message; frame skipped')
                del buffer[old]

    def _expose(self, stamp: int, q: np.ndarray, truth: BallStateArray) -> list:
        """Render the pair: the two images' (publisher, message)."""
        positions = np.full((self.renderer.options.n_balls, 3), np.nan)
        for ball in truth.balls:
            if 0 <= ball.id < len(positions):
                positions[ball.id] = conv.xyz(ball.position)
            else:  # not rendered: the cameras would silently miss a ball the simulator has
                self.diag.reject(
                    "ball_without_slot",
                    f"ball {ball.id} is in the exposure state but "
                    f"the camera scene has {len(positions)} ball slot(s); set "
                    f"stereo_camera ball_count as the simulator's",
                )
        frame = self.renderer.render_pair(q, positions)
        if frame.dropped:
            self.diag.count('frames_dropped')
            images = (np.zeros((0, 0), np.uint8),) * 2
        else:
            self.diag.count('frames')
            images = (frame.left, frame.right)
        return [(pub, image_msg(img, cam.frame_id, stamp, msg))
                for pub, img, cam, msg in zip(self.image_pubs, images, self.cameras,
                                              self._images)]

    def destroy_node(self) -> None:
        self.renderer.close()
        super().destroy_node()


NODE_CLASS = StereoCameraNode


def main(args: list[str] | None = None) -> None:
    run_node(StereoCameraNode, args)


if __name__ == '__main__':
    main()
