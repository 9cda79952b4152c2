"""drawn_camera: a stand-in for a real camera pair, in place of ``stereo_camera``.

Takes the simulator's exposure trigger (``sim/exposure/ball_truth``: the ball state at each
exposure instant, as ``stereo_camera`` does; it is the "hardware" side, where ground truth is
the world being filmed) and publishes what two free-running real cameras would
(drawn_camera.py): ``bayer_rggb8`` images through a ``plumb_bob`` lens, camera_info with that
D, the left camera stamped with the exposure time and the right one ``right_offset`` later.

The right image shows the world as the simulator has it at the right exposure: the truth of
that tick (``sim/ball_truth``), so ``right_offset`` is a whole number of control periods
(checked at start). It used to be the left exposure's truth flown on by eq. (2) over the
offset, which draws a ball struck within those ms on its pre-impact flight, through the
paddle: that frame's two images then disagree about the impact, and the observer's velocity
1 frame after an impact was 172 cm/s RMS off (14 with the MuJoCo render; docs/results.md).
Frame 0 has both images at the first exposure (one start trigger): a right image after the
first tick would need the world past it, which in lockstep waits for the first pair's states.
From then on the right image goes out when the simulator publishes its tick, ``right_offset``
after the left one: the previous pair's states cover the ticks until then if
``right_offset`` + a frame period < the observer's ``vision_delay`` (4 + 16.7 < 20 ms here).
Camera namespaces ``left_namespace`` / ``right_namespace`` (default ``stereo/left``,
``stereo/right``).
"""

from __future__ import annotations

import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import CameraInfo, Image

from juggler_interfaces import conversions as conv
from juggler_interfaces import qos, topics
from juggler_interfaces.ballistics import predict_ball
from juggler_interfaces.diagnostics import NodeDiagnostics
from juggler_interfaces.node_main import run_node
from juggler_interfaces.parameters import describe as _d
from juggler_interfaces.stamps import from_ns, sec_to_ns, to_ns
from juggler_msgs.msg import BallStateArray
from juggler_sim.drawn_camera import DEFAULT_DISTORTION, DrawnCamera, DrawnStereo
from juggler_sim.robots import get_robot
from juggler_sim.stereo_geometry import StereoGeometry


class DrawnCameraPair:
    """The drawn pair's parameters and publishers on ``node`` (this node's and the numpy
    driver's cameras): ``right_offset``, ``distortion``, ``pixel_sigma``, the namespaces."""

    def __init__(self, node: Node, robot: str, seed: int, offset: float = 0.004) -> None:
        p = node.declare_parameter
        self.offset = p('right_offset', offset, _d('right exposure after the left, s')).value
        distortion = p('distortion', list(DEFAULT_DISTORTION), _d('plumb_bob k1 k2 p1 p2 k3')).value
        sigma = p('pixel_sigma', 0.5, _d('drawn centre jitter per axis, px')).value
        left_ns = p('left_namespace', topics.LEFT_CAMERA_NAMESPACE, _d('left camera ns')).value
        right_ns = p('right_namespace', topics.RIGHT_CAMERA_NAMESPACE, _d('right camera ns')).value
        self.stereo = DrawnStereo(StereoGeometry(get_robot(robot).stereo), distortion,
                                  pixel_sigma=sigma, seed=int(seed))
        self.info_pubs = [node.create_publisher(CameraInfo, f'{ns}/camera_info', qos.SENSOR)
                          for ns in (left_ns, right_ns)]
        self.image_pubs = [node.create_publisher(Image, f'{ns}/image_raw', qos.IMAGE)
                           for ns in (left_ns, right_ns)]

    def frame(self, index: int, stamp_ns: int, positions_world: np.ndarray
              ) -> list[tuple[object, object]]:
        """Camera ``index``'s image of balls at ``positions_world``, exposed at ``stamp_ns``:
        (publisher, message) for its camera_info and image."""
        info, img = camera_messages(self.stereo.cameras[index],
                                    self.stereo.draw(index, positions_world), stamp_ns)
        return [(self.info_pubs[index], info), (self.image_pubs[index], img)]


def camera_messages(cam: DrawnCamera, image: np.ndarray, stamp_ns: int
                    ) -> tuple[CameraInfo, Image]:
    """camera_info and the bayer_rggb8 image of one drawn camera's exposure at ``stamp_ns``."""
    fields = cam.camera_info()
    info = CameraInfo(width=fields['width'], height=fields['height'],
                      distortion_model=fields['distortion_model'], d=fields['d'],
                      k=fields['k'], r=fields['r'], p=fields['p'])
    img = Image(width=image.shape[1], height=image.shape[0], encoding='bayer_rggb8',
                step=image.shape[1], data=image.tobytes())
    img.header.stamp = info.header.stamp = from_ns(stamp_ns)
    img.header.frame_id = info.header.frame_id = fields['frame_id']
    return info, img


class DrawnCameraNode(Node):
    def __init__(self, **kwargs) -> None:
        super().__init__('drawn_camera', **kwargs)
        p = self.declare_parameter
        robot = p('robot', 'buehgler', _d('robot model: buehgler or wall_arm')).value
        control_rate = p('control_rate', 500.0, _d('the simulator tick, Hz (offset check)')).value
        seed = p('seed', 0, _d('noise seed')).value
        self.cameras = DrawnCameraPair(self, robot, int(seed))
        self.offset_ns = sec_to_ns(self.cameras.offset)
        tick_ns = sec_to_ns(1.0 / control_rate)
        if self.offset_ns < 0 or self.offset_ns % tick_ns:
            raise ValueError(f'right_offset must be a whole number >= 0 of control periods '
                             f'({tick_ns * 1e-9:g} s: the right image is the truth of a tick), '
                             f'got {self.cameras.offset}')
        self.diag = NodeDiagnostics(self)
        self.create_subscription(BallStateArray, topics.SIM_EXPOSURE_BALL_TRUTH, self._on_truth,
                                 qos.SENSOR)
        if self.offset_ns:
            self.create_subscription(BallStateArray, topics.SIM_BALL_TRUTH, self._on_tick,
                                     qos.SENSOR)
        self.last_exposed = -1
        self.right_due: int | None = None   # the stamp of the right exposure awaited
        self.last_frame: dict[object, object] = {}   # publisher -> its newest message

    def _on_truth(self, msg: BallStateArray) -> None:
        stamp = to_ns(msg.header.stamp)
        if stamp == self.last_exposed:
            # The lockstep simulator's resend of a stalled tick: a reader that matched late may
            # have lost this frame, and the chain waits for it, so it goes out again as it was
            # (not drawn again: that would draw its noise again). Ignoring it stalled a run.
            for pub, out in self.last_frame.items():
                pub.publish(out)
            self.diag.count('frames_resent')
            return
        if stamp < self.last_exposed:
            self.diag.reject('repeated_trigger', f'trigger stamped {stamp * 1e-9:.4f} s: that '
                             f'frame is drawn (newest {self.last_exposed * 1e-9:.4f} s)')
            return
        first = self.last_exposed < 0
        self.last_exposed = stamp
        self._publish(0, stamp, msg)
        if first or not self.offset_ns:   # frame 0: one start trigger for both
            self._publish(1, stamp, msg)
        else:
            self.right_due = stamp + self.offset_ns
        self.diag.count('frames')

    def _on_tick(self, msg: BallStateArray) -> None:
        """The simulator's truth of each tick: the right image, at its exposure's tick."""
        stamp = to_ns(msg.header.stamp)
        if self.right_due is None or stamp < self.right_due:
            return
        if stamp > self.right_due:
            # real time: the simulator missed the exposure's tick (never published); the
            # first truth after it, flown back by eq. (2)
            self.diag.count('right_exposure_tick_missed')
        self._publish(1, self.right_due, msg, stamp - self.right_due)
        self.right_due = None

    def _publish(self, index: int, stamp_ns: int, truth: BallStateArray, late_ns: int = 0
                 ) -> None:
        states = [np.concatenate([conv.xyz(b.position), conv.xyz(b.velocity)])
                  for b in truth.balls]
        positions = np.array([predict_ball(s, -late_ns * 1e-9)[:3] for s in states]
                             ).reshape(-1, 3)
        for pub, out in self.cameras.frame(index, stamp_ns, positions):
            pub.publish(out)
            self.last_frame[pub] = out


NODE_CLASS = DrawnCameraNode


def main(args: list[str] | None = None) -> None:
    run_node(DrawnCameraNode, args)


if __name__ == '__main__':
    main()
