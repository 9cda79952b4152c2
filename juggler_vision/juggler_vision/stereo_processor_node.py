"""stereo_processor: stereo images -> triangulated ball measurements (section 2.3).

Subscribes ``<left_namespace>/image_raw`` and ``<left_namespace>/camera_info`` and the same
under ``right_namespace`` (defaults ``stereo/left``, ``stereo/right``; like stereo_image_proc's
launch arguments, so a pair of camera drivers in their own namespaces, e.g. ``/cam0`` and
``/cam1``, needs no remapping; ``--ros-args -r`` of each topic works as well). Never simulator
ground truth. It pairs the four (frame_pairing.py: identical stamps, or the nearest within
``pair_tolerance`` seconds for free-running cameras), converts each image to grey from the
driver's encoding (image_encoding.py: mono8, mono16, rgb8, bgr8, rgba8, bgra8, bayer_*8/16),
thresholds, takes first-order moments in a window around each tracked ball's predicted pixel
position (full-frame search to acquire) in the raw image, maps the centroids through each
camera_info's distortion and rectification (lens_distortion.py: plumb_bob, rational_polynomial),
triangulates through the two P matrices and publishes one ``ball/measurements`` array per frame,
stamped with the exposure time (the mean of the two when they differ, both in the array, and
each measurement's velocity_sensitivity for the observer), empty when nothing is seen.

The four topics are taken as their CDR bytes (camera_views.py): each image's pixels are read
in place, each camera's camera_info is decoded (by rclpy) only when its calibration bytes
change, and while both are unchanged the P checks and the rig built from them stand.

One node for the pair rather than one per camera: a measurement needs both images of a frame,
so splitting would only add a hop and a second pairing step; the CYCLOPS split was forced by
Transputer compute, and one process handles a pair well within a frame (docs/results.md).

Priors for the windows come from the observer's ``ball/states`` predicted to the exposure time:
the newest tick of the newest trajectory that begins at or before the frame's exposure, read at
each frame from a reader no executor spins (qos.RECENT: the last few trajectories; what is
taken is checked and counted; one that begins later waits for a later frame). A lockstep
observer sends the states of the ticks after an exposure while its pair is rendered
(ball_observer ``exposure_topic``); whether they are in when the frame is measured depends on
timing, and the priors (which pick the ids of the measurements) must not.
Real time: the images and camera_info queued when one is taken go into the pairing with it, and
of the frames that completes only the newest is measured (the rest counted
``frames_skipped_stale``): a reader that fell behind catches up at once.
They only choose where to look: a blob cut by the window border falls back to the full frame,
so the measurement does not depend on when the prior arrived (lockstep stays deterministic).

``camera_pose`` is the extrinsic calibration: the pose of the left optical frame in the world,
[x, y, z, qx, qy, qz, qw] (the default is the simulator's default rig).

Bad input (an unsupported encoding, counted as ``unsupported_encoding``; a wrong size, zero or
missing P, an unknown distortion model: ``bad_frame``; an image whose camera_info never came:
``incomplete_frame``; a camera frame without a partner: ``unpaired_frame``; bytes that are not
the topic's message: ``undecodable_camera_message``) is logged, counted on
/diagnostics and skipped; an empty (0 x 0) image is a dropped frame and gives
an empty array with ``frame_dropped`` set.
"""

from __future__ import annotations

from collections import deque

import numpy as np
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import CameraInfo, Image

from juggler_interfaces import conversions as conv
from juggler_interfaces import qos, topics
from juggler_interfaces.ballistics import predict_ball
from juggler_interfaces.cdr_views import BallStateTrajectoryView, CdrReader, view_or_reject
from juggler_interfaces.diagnostics import NodeDiagnostics
from juggler_interfaces.node_main import run_node
from juggler_interfaces.parameters import describe as _d
from juggler_interfaces.pending import take_pending, unspun_reader
from juggler_interfaces.stamps import sec_to_ns, to_ns
from juggler_msgs.msg import BallMeasurementArray, BallState, BallStateArray, BallStateTrajectory
from juggler_vision.blob_detection import BlobConfig
from juggler_vision.camera_views import CameraInfoCache, ImageView
from juggler_vision.frame_pairing import FrameAssembler, StereoInputs, validate_frame
from juggler_vision.image_encoding import UnsupportedEncoding
from juggler_vision.lens_distortion import lens_from_camera_info
from juggler_vision.stereo_matching import StereoBallDetector, StereoConfig
from juggler_vision.triangulation import StereoRig

#: pose of the simulator's default left camera for the Buehgler scene (juggler_sim.scene.BUEHGLER)
DEFAULT_CAMERA_POSE = [2.819, -1.0, 1.526, 0.57922593, 0.57922593, -0.4055827, -0.4055827]


#: priors with more balls than this are refused (each one is a search window per frame)
MAX_PRIOR_BALLS = 64


class StereoProcessorNode(Node):
    def __init__(self, **kwargs) -> None:
        super().__init__('stereo_processor', **kwargs)
        p = self.declare_parameter
        pose = p('camera_pose', DEFAULT_CAMERA_POSE,
                 _d('left optical frame in world: x y z (m) qx qy qz qw')).value
        self.lockstep = lockstep = p('lockstep', True,
                                     _d('deterministic time (false: real time)')).value
        self.sigma_px = p('pixel_sigma', 0.5, _d('centroid noise per coordinate, px')).value
        threshold = p('threshold', 128, _d('mono8 grey level of a ball pixel')).value
        distance = p('distance_range', [1.0, 5.0], _d('ball distances from the cameras, m')).value
        tolerance = p('pair_tolerance', 0.0,
                      _d('largest left/right stamp difference paired, s (0: identical stamps; '
                         'free-running cameras: under half the frame period)')).value
        defaults = {'left': topics.LEFT_CAMERA_NAMESPACE, 'right': topics.RIGHT_CAMERA_NAMESPACE}
        namespaces = {side: p(f'{side}_namespace', default,
                              _d(f'namespace of the {side} camera\'s image_raw and camera_info')
                              ).value.rstrip('/')
                      for side, default in defaults.items()}
        self.camera_to_world = conv.pose_matrix(pose)
        self.blob_cfg = BlobConfig.from_geometry(distance_m=tuple(distance),
                                                 threshold=int(threshold))
        self.stereo_cfg = StereoConfig(sigma_px=float(self.sigma_px))
        self.detector: StereoBallDetector | None = None
        self._rig_key: tuple | None = None
        self.priors: BallStateArray | None = None

        self.max_lead_ns = sec_to_ns(p('max_stamp_lead', 2.0, _d(
            'an image, camera_info or ball state stamped further ahead of this node\'s clock is '
            'refused, s (a far-future frame would make every real frame after it late)')).value)
        self.diag = NodeDiagnostics(self)
        self._ready: list = []     # real time: frames paired, not yet measured
        # real time: where the frames' latency accumulates (complete, and measured)
        self.ages = (None if lockstep else
                     (self.diag.frame_age('frame'), self.diag.frame_age('published')))
        self.assembler = FrameAssembler(self._on_frame if lockstep else self._ready.append,
                                        self.diag.reject, int(round(float(tolerance) * 1e9)))
        self.pub = self.create_publisher(BallMeasurementArray, topics.BALL_MEASUREMENTS,
                                         qos.SENSOR)
        # The four topics are taken as CDR bytes (camera_views.py): the images read in place,
        # each camera's camera_info decoded once while its calibration is unchanged.
        self._info_caches = {side: CameraInfoCache(_deserialize_camera_info)
                             for side in namespaces}
        self._calibration: tuple = (None, None)   # the camera_info the detector was built from
        self._camera_subs = []     # (side, kind, subscription)
        for side, ns in namespaces.items():
            image_topic, info_topic = f'{ns}/image_raw', f'{ns}/camera_info'
            self._camera_subs += [
                (side, 'image', self.create_subscription(
                    Image, image_topic, lambda m, s=side: self._take(s, 'image', m),
                    qos.IMAGE, raw=True)),
                (side, 'info', self.create_subscription(
                    CameraInfo, info_topic, lambda m, s=side: self._take(s, 'info', m),
                    qos.SENSOR, raw=True))]
        # The priors are needed once a frame: read then from a reader no executor spins,
        # instead of a wake-up (and a deserialization) for every trajectory the observer sends;
        # read from its CDR bytes (juggler_interfaces.cdr_views: rclpy's take built every tick's
        # nested messages, ~1 ms a trajectory, for the last tick's balls), the one chosen only.
        self._priors_node, self._priors_sub = unspun_reader(
            self, 'priors', BallStateTrajectory, topics.BALL_STATES, qos.RECENT, raw=True)
        self._later_priors: deque[tuple[int, bytes]] = deque()  # (first tick, bytes), taken

    def _now_ns(self) -> int:
        """This node's clock, as ``get_clock().now().nanoseconds`` reads it, without building the
        rclpy Time (~8 -> ~3 us a read; the four camera messages of a frame read it each)."""
        handle = self.get_clock().handle
        with handle:
            return handle.get_now().nanoseconds

    def _ahead(self, msg, what: str) -> bool:
        lead = to_ns(msg.header.stamp) - self._now_ns()
        if lead <= self.max_lead_ns:
            return False
        self.diag.reject('future_stamp', f'{what} stamped {to_ns(msg.header.stamp) * 1e-9:.4f} s, '
                         f'{lead * 1e-9:.3g} s ahead of the clock; expected at most '
                         f'{self.max_lead_ns * 1e-9:g} s')
        return True

    def _take(self, side: str, kind: str, msg) -> None:
        self._add(side, kind, msg)
        if self.lockstep:
            return
        # Real time: what else the four topics hold goes into the pairing too, and of the
        # frames that completes only the newest is measured (a camera driver's newest image):
        # a backlog left by a busy moment is skipped, not worked through in order.
        for s, k, sub in self._camera_subs:
            for m in take_pending(sub):
                self._add(s, k, m)
        ready = list(self._ready)      # (the assembler appends to this very list)
        self._ready.clear()
        if ready:
            self.diag.count('frames_skipped_stale', len(ready) - 1)
            self._on_frame(ready[-1])

    def view(self, side: str, kind: str, data: bytes):
        """The CDR bytes of one camera message as the processor reads it (camera_views.py);
        ValueError for bytes that do not decode."""
        return ImageView(data) if kind == 'image' else self._info_caches[side].view(data)

    def _add(self, side: str, kind: str, msg) -> None:
        """msg: the CDR bytes a subscription took, or a message (a view, or typed)."""
        self.diag.count(f'in/{kind}')
        if isinstance(msg, bytes):
            try:
                msg = self.view(side, kind, msg)
            except ValueError as exc:
                self.diag.reject('undecodable_camera_message', f'{side} {kind}: {exc}')
                return
        if not self._ahead(msg, f'{side} {kind}'):
            self.assembler.add(side, kind, msg)

    def _on_states(self, trajectory: BallStateTrajectory | BallStateTrajectoryView) -> None:
        """The newest tick of the observer's trajectory becomes the priors (checked first)."""
        if not trajectory.states:
            self.diag.reject('bad_ball_states', 'ball state trajectory with no states; '
                             'expected at least one tick')
            return
        msg = trajectory.states[-1]
        if self._ahead(msg, 'ball states'):
            return
        try:
            balls = conv.balls_from_msg(msg)
        except ValueError as exc:
            self.diag.reject('bad_ball_states', str(exc))
            return
        age = self.get_clock().now().nanoseconds - to_ns(msg.header.stamp)
        ids = [b.id for b in balls]
        problem = ('stale' if age > self.max_lead_ns else
                   'duplicate ball ids' if len(set(ids)) != len(ids) else
                   'too many balls' if len(ids) > MAX_PRIOR_BALLS else None)
        if problem:
            self.diag.reject('bad_ball_states', f'ball states stamped '
                             f'{to_ns(msg.header.stamp) * 1e-9:.4f} s with {len(ids)} balls: '
                             f'{problem} (at most {self.max_lead_ns * 1e-9:g} s old, unique ids, '
                             f'at most {MAX_PRIOR_BALLS} balls)')
            return
        self.priors = msg

    def _same_calibration(self, frame: StereoInputs) -> bool:
        """Both camera_info are the decoded calibration the detector was built from (views of
        the camera_info caches: the identical object while the bytes are unchanged)."""
        left, right = self._calibration
        return (left is not None and getattr(frame.left_info, 'calibration', None) is left
                and getattr(frame.right_info, 'calibration', None) is right)

    def _rig(self, frame: StereoInputs) -> StereoBallDetector:
        key = tuple((tuple(i.p), tuple(i.k), tuple(i.d), tuple(i.r), i.distortion_model)
                    for i in (frame.left_info, frame.right_info))
        if key != self._rig_key:
            rig = StereoRig(np.array(key[0][0]), np.array(key[1][0]), self.camera_to_world)
            lenses = (lens_from_camera_info(frame.left_info, 'left'),
                      lens_from_camera_info(frame.right_info, 'right'))
            self.detector = StereoBallDetector(rig, self.blob_cfg, self.stereo_cfg, lenses)
            self._rig_key = key
        self._calibration = (getattr(frame.left_info, 'calibration', None),
                             getattr(frame.right_info, 'calibration', None))
        return self.detector

    def destroy_node(self) -> None:
        self._priors_node.destroy_node()
        super().destroy_node()

    def _priors_at(self, stamp_ns: int) -> list[tuple[int, np.ndarray]]:
        pending = take_pending(self._priors_sub)
        self.diag.count('in/ball_states', len(pending))
        for data in pending:
            try:    # header.stamp: the trajectory's first tick (BallStateTrajectory.msg)
                begins = to_ns(CdrReader(data).time())
            except ValueError as exc:
                self.diag.reject('bad_ball_states', f'undecodable ball state trajectory: {exc}')
                continue
            self._later_priors.append((begins, data))
        chosen = None   # the newest begun by this exposure
        later = self._later_priors
        while later and (later[0][0] <= stamp_ns or len(later) > qos.RECENT.depth):
            chosen = later.popleft()[1]
        if chosen is not None:
            view = view_or_reject(BallStateTrajectoryView, chosen, self.diag, 'bad_ball_states')
            if view is not None:
                self._on_states(view)
        if self.priors is None:
            return []
        dt = (stamp_ns - to_ns(self.priors.header.stamp)) * 1e-9
        return [(b.id, predict_ball(np.concatenate([conv.xyz(b.position), conv.xyz(b.velocity)]),
                                    dt)[:3])
                for b in self.priors.balls if b.status != BallState.STATUS_LOST]

    def _on_frame(self, frame: StereoInputs) -> None:
        """A complete frame (both images and both camera_info with one stamp), in stamp order."""
        stamp = frame.stamp_ns
        if self.ages is not None:
            self.ages[0].at(self.get_clock().now().nanoseconds, stamp)
        stamps = {'left_stamp_ns': frame.left_stamp_ns, 'right_stamp_ns': frame.right_stamp_ns}
        if frame.dropped:
            self.diag.count('frames_dropped')
            self.pub.publish(conv.measurement_array(stamp, [], True, **stamps))
            return
        try:
            # camera_info unchanged since the detector was built: its P checks held then
            same = self._same_calibration(frame)
            left, right = validate_frame(frame, check_projections=not same)
            detector = self.detector if same else self._rig(frame)
        except UnsupportedEncoding as exc:
            self.diag.reject('unsupported_encoding', str(exc))
            self.pub.publish(conv.measurement_array(stamp, [], True, **stamps))
            return
        except ValueError as exc:
            self.diag.reject('bad_frame', str(exc))
            self.pub.publish(conv.measurement_array(stamp, [], True, **stamps))
            return
        result = detector.process(left, right, self._priors_at(stamp))
        dt_left = (frame.left_stamp_ns - stamp) * 1e-9
        dt_right = (frame.right_stamp_ns - stamp) * 1e-9
        offset = dt_left != 0.0 or dt_right != 0.0
        self.diag.count('frames')
        self.diag.count('full_frame_searches', int(result.full_frame))
        self.diag.count('rejected_blobs', len(result.rejected))
        measurements = [conv.Measurement(
            m.position, m.covariance, (m.left.u, m.left.v), (m.right.u, m.right.v), m.left.area,
            m.right.area, m.id,
            detector.rig.velocity_sensitivity(m.position, dt_left, dt_right) if offset else None)
            for m in result.measurements]
        self.pub.publish(conv.measurement_array(stamp, measurements, **stamps))
        if self.ages is not None:
            self.ages[1].at(self.get_clock().now().nanoseconds, stamp)


def _deserialize_camera_info(data: bytes) -> CameraInfo:
    try:
        return deserialize_message(data, CameraInfo)
    except RuntimeError as exc:     # rclpy's RMWError: bytes that are not a CameraInfo
        raise ValueError(str(exc)) from exc


NODE_CLASS = StereoProcessorNode


def main(args: list[str] | None = None) -> None:
    run_node(StereoProcessorNode, args)


if __name__ == '__main__':
    main()
