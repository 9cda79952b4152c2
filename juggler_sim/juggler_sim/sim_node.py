"""juggler_sim: the MuJoCo "hardware" node (physics, joint states, torques, ground truth).

The protocol (ticks, lockstep and real time, commands, the commander gate, the exposure trigger,
services) is :class:`juggler_sim.hardware_node.HardwareNode`'s, described there; this node gives
it the MuJoCo world (:class:`juggler_sim.world.SimWorld`, physics of the scene and the robot's
MJCF, ``arm_parameters`` applied to it). Images come from the ``stereo_camera`` node (or
``drawn_camera``), which draws the state this node publishes at each exposure instant.
"""

from __future__ import annotations

from juggler_interfaces.node_main import run_node
from juggler_sim.hardware_node import HardwareNode
from juggler_sim.scene import SceneOptions
from juggler_sim.world import SimWorld


class SimNode(HardwareNode):
    def make_world(self, robot: str, n_balls: int, alpha: float, timestep: float, seed: int,
                   arm_parameters: str) -> SimWorld:
        return SimWorld(SceneOptions(robot=robot, n_balls=n_balls, alpha=alpha,
                                     timestep=timestep, cameras=False),
                        seed=seed, arm_parameters=arm_parameters)


NODE_CLASS = SimNode


def main(args: list[str] | None = None) -> None:
    run_node(SimNode, args)


if __name__ == '__main__':
    main()
