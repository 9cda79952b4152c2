"""rigid_body_driver: a second hardware driver, written apart from the MuJoCo world.

The arm, the balls and the cameras of one process, from the robot's parameter file and the
project's shared models only (:mod:`juggler_sim.rigid_body_world`: the rigid-body dynamics of
``juggler_description.chain_dynamics``, eq. (2) flight and eq. (3) impacts with the striker face
of ``juggler_description.striker_surface``), with two free-running cameras drawn with OpenCV
(:mod:`juggler_sim.drawn_camera`: ``bayer_rggb8`` through a ``plumb_bob`` lens), the right one
exposing ``right_offset`` after the left (:mod:`juggler_sim.free_running_exposures`). Each image
shows the balls as the world has them at its own exposure instant (a physics step), so a ball
struck between the two exposures is seen struck by the right camera.

It publishes what ``juggler_sim/sim`` + a camera node publish (``/joint_states``, the images and
camera_info of both cameras, ``/sim/ball_truth``, ``/sim/impacts``, ``/clock`` in lockstep) and
takes ``/joint_torque_cmd``, through the same protocol (:class:`juggler_sim.hardware_node.
HardwareNode`: start gate, /clock, tick, stall resend, commander gate, ``command_timeout`` in
real time); it publishes no exposure trigger (its cameras are its own).

Why it lives in juggler_sim: the lockstep protocol is simulation's contract with the graph, and
it is written once (HardwareNode); a second copy in a package of its own would be a twin to keep
in step. Nothing of MuJoCo is imported here or by the modules it uses (robots, world_state,
hardware_node, drawn_camera, stereo_geometry: a test checks it), and its physics depends on
nothing but the parameter file (``arm_parameters``, default the datasheet the controller
reads), the robot's floor height and ``juggler_description``.
"""

from __future__ import annotations

import numpy as np

from juggler_interfaces.node_main import run_node
from juggler_interfaces.stamps import sec_to_ns
from juggler_sim.drawn_camera_node import DrawnCameraPair
from juggler_sim.free_running_exposures import FreeRunningExposures
from juggler_sim.hardware_node import HardwareNode
from juggler_sim.rigid_body_world import RigidBodyWorld


class RigidBodyDriverNode(HardwareNode):
    EXPOSURE_TRIGGER = False   # its cameras are its own
    # Its physics costs a good part of the wall time it covers (numpy rigid-body dynamics): late
    # by more than 10 ticks, it pauses rather than fall further behind at each wake-up (a
    # real-time check under load saw 2 joint states in 10 s without this).
    MAX_CATCH_UP = 10

    def __init__(self, **kwargs) -> None:
        self._taken: list[tuple[int, int, np.ndarray]] = []  # (camera, world ns, positions)
        super().__init__('rigid_body_driver', **kwargs)
        # 3 ms: its exposures fall on its own 1 ms physics steps (drawn_camera's are ticks)
        self.cameras = DrawnCameraPair(self, self.world.robot.name,
                                       int(self.get_parameter('seed').value), offset=0.003)
        self.exposures = (FreeRunningExposures(self.camera_rate,
                                               (0, sec_to_ns(self.cameras.offset)))
                          if self.camera_rate > 0 else None)
        self.world.on_step = self._on_physics_step

    def make_world(self, robot: str, n_balls: int, alpha: float, timestep: float, seed: int,
                   arm_parameters: str) -> RigidBodyWorld:
        return RigidBodyWorld(robot, n_balls, alpha, timestep, arm_parameters)

    def _on_physics_step(self, t: float) -> None:
        self._expose(sec_to_ns(t))

    def _expose(self, t_ns: int) -> None:
        if self.exposures is None:
            return
        due = self.exposures.due(t_ns)
        if due:
            truth = self.world.ball_states()
            positions = truth.positions[truth.active]
            self._taken += [(c, t_ns, positions) for c in due]

    def tick_messages(self) -> list[tuple[object, object]]:
        self._expose(self.now_ns)          # tick 0's exposure (no physics step before it)
        out: list[tuple[object, object]] = []
        for camera, t_ns, positions in self._taken:
            out += self.cameras.frame(camera, self.t0_wall_ns + t_ns, positions)
            self.diag.count(f'frames/{("left", "right")[camera]}')
        self._taken = []
        return out

    def may_pause(self) -> bool:
        # not between the two exposures of a pair: a pause there would put its own length
        # between their stamps (a 3 ms pair stamped 13 ms apart was seen)
        return self.exposures is None or len(set(self.exposures.frame)) == 1

    def tick_publishers(self) -> list[object]:
        return self.cameras.info_pubs + self.cameras.image_pubs


NODE_CLASS = RigidBodyDriverNode


def main(args: list[str] | None = None) -> None:
    run_node(RigidBodyDriverNode, args)


if __name__ == '__main__':
    main()
