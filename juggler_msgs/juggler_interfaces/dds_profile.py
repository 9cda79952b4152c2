"""Fast DDS transport profile for the graph's large messages (camera images).

Fast DDS's default shared-memory segment is 512 KB per participant. Two 640x480 mono8 images
(300 KB each) do not fit in it at once, so a process publishing a stereo pair drops samples
at the transport; with reliable keep-last QoS the repair often comes after the sample has left
the writer's history, and it is lost for good. Measured with ``test/load_publisher.py``: 7 of
2500 control-rate messages and 25 of 313 camera_info lost per 5 s without this profile, none
with it. Every process that publishes images (simulator, camera node, player) needs it, so
every node's ``main()`` (:func:`juggler_interfaces.node_main.run_node`) and the launcher set
``FASTRTPS_DEFAULT_PROFILES_FILE`` unless the user already did.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

__all__ = ['PROFILE_ENV', 'PROFILE_XML', 'ensure_fastdds_profile', 'write_fastdds_profile']

PROFILE_ENV = 'FASTRTPS_DEFAULT_PROFILES_FILE'
SEGMENT_SIZE = 32 * 1024 * 1024

PROFILE_XML = f"""<?xml version="1.0" encoding="UTF-8" ?>
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>juggler_shm</transport_id>
      <type>SHM</type>
      <segment_size>{SEGMENT_SIZE}</segment_size>
      <port_queue_capacity>4096</port_queue_capacity>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>juggler_udp</transport_id>
      <type>UDPv4</type>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="juggler_participant" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>juggler_shm</transport_id>
        <transport_id>juggler_udp</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
</profiles>
"""


def write_fastdds_profile(path: str | Path | None = None) -> Path:
    """Write the profile (default: a per-user file in the temp dir) and return its path."""
    target = Path(path) if path is not None else \
        Path(tempfile.gettempdir()) / f'juggler_fastdds_{os.getuid()}.xml'
    if not target.is_file() or target.read_text(encoding='utf-8') != PROFILE_XML:
        tmp = target.with_suffix(f'.{os.getpid()}.tmp')
        tmp.write_text(PROFILE_XML, encoding='utf-8')
        tmp.replace(target)
    return target


def ensure_fastdds_profile(environ: dict[str, str] | None = None) -> str:
    """Point ``FASTRTPS_DEFAULT_PROFILES_FILE`` at the profile unless it is already set.

    Call before ``rclpy.init()``; pass a child's environment dict to prepare a subprocess.
    Returns the profile path in effect.
    """
    env = os.environ if environ is None else environ
    if not env.get(PROFILE_ENV):
        env[PROFILE_ENV] = str(write_fastdds_profile())
    return env[PROFILE_ENV]
