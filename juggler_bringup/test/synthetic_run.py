"""A synthetic juggling bag with known answers (ballistic flights, exact apexes)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from builtin_interfaces.msg import Time
from rclpy.serialization import serialize_message

from juggler_bringup.bag_metadata import QosProfile
from juggler_bringup.bag_writer import BagWriter
from juggler_msgs.msg import BallState, BallStateArray, ImpactEvent

G = 9.81
RATE = 500
VX = 0.1                       # constant horizontal velocity, m/s
X0, Y0 = 0.01, -0.02
START_HEIGHT = 0.5             # released at rest at t = 0
# (body that starts the flight, apex height of that flight)
FLIGHTS = [('paddle', 0.6), ('paddle', 0.4), ('floor', 0.3), ('paddle', 0.5),
           ('paddle', 0.55), ('paddle', 0.45)]
OBSERVER_OFFSET = (0.01, 0.0, 0.0)
OBSERVER_VELOCITY_OFFSET = (0.0, 0.0, 0.05)


@dataclass
class Flight:
    t0: float           # start (impact time; the release for the first)
    z0: float
    vz0: float
    body: str | None


def flights() -> list[Flight]:
    out = [Flight(0.0, START_HEIGHT, 0.0, None)]
    t = math.sqrt(2 * START_HEIGHT / G)
    for body, apex in FLIGHTS:
        v = math.sqrt(2 * G * apex)
        out.append(Flight(t, 0.0, v, body))
        t += 2 * v / G
    return out


def state(t: float, fl: list[Flight]) -> tuple[tuple[float, float, float], tuple[float, ...]]:
    f = [x for x in fl if x.t0 <= t][-1]
    dt = t - f.t0
    z = f.z0 + f.vz0 * dt - 0.5 * G * dt * dt
    return (X0 + VX * t, Y0, z), (VX, 0.0, f.vz0 - G * dt)


def stamp(t: float) -> Time:
    ns = round(t * 1e9)
    return Time(sec=ns // 10**9, nanosec=ns % 10**9)


def expected_apexes() -> list[tuple[float, float, float, str]]:
    """(t, x, z, body) of each flight started by an impact."""
    return [(f.t0 + f.vz0 / G, X0 + VX * (f.t0 + f.vz0 / G), f.vz0 ** 2 / (2 * G), f.body)
            for f in flights()[1:]]


def write_synthetic_bag(bag_dir: Path, apex_set_point: str | None = '0.0,0.0,0.5') -> float:
    """Write the bag; returns the end time (s). The last flight ends after its apex."""
    fl = flights()
    last = fl[-1]
    t_end = last.t0 + last.vz0 / G + 0.1
    qos = [QosProfile(depth=50)]
    custom = {'apex_set_point': apex_set_point} if apex_set_point else {}
    with BagWriter(bag_dir, custom_data=custom) as bag:
        bag.add_topic('/sim/ball_truth', 'juggler_msgs/msg/BallStateArray', qos)
        bag.add_topic('/ball/states', 'juggler_msgs/msg/BallStateArray', qos)
        bag.add_topic('/sim/impacts', 'juggler_msgs/msg/ImpactEvent', qos)
        impacts = list(fl[1:])
        for k in range(int(t_end * RATE) + 1):
            t = k / RATE
            while impacts and impacts[0].t0 <= t:
                f = impacts.pop(0)
                p, v = state(f.t0, fl)
                msg = ImpactEvent(ball_id=0, body=f.body)
                msg.header.stamp = stamp(f.t0)
                msg.position.x, msg.position.y, msg.position.z = p[0], p[1], 0.0
                msg.ball_velocity_before.z, msg.ball_velocity_after.z = -f.vz0, f.vz0
                bag.write('/sim/impacts', serialize_message(msg), round(f.t0 * 1e9))
            p, v = state(t, fl)
            for topic, dp, dv in (('/sim/ball_truth', (0, 0, 0), (0, 0, 0)),
                                  ('/ball/states', OBSERVER_OFFSET, OBSERVER_VELOCITY_OFFSET)):
                ball = BallState(id=0)
                ball.position.x, ball.position.y, ball.position.z = (a + b for a, b in zip(p, dp))
                ball.velocity.x, ball.velocity.y, ball.velocity.z = (a + b for a, b in zip(v, dv))
                msg = BallStateArray(balls=[ball])
                msg.header.stamp = stamp(t)
                bag.write(topic, serialize_message(msg), k * 2_000_000)
        wall = ImpactEvent(ball_id=0, body='wall')
        wall.header.stamp = stamp(t_end - 0.01)
        bag.write('/sim/impacts', serialize_message(wall), round((t_end - 0.01) * 1e9))
    return t_end
