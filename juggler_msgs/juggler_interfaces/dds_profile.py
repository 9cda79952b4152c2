"""The graph's Fast DDS profile, defined once: transports, and the timing that makes recovery fast.

The PyPI wheels' RMW is ``rmw_fastrtps_cpp`` (Fast DDS 2.14; no other RMW is installed), which
reads an XML profile file named by ``FASTRTPS_DEFAULT_PROFILES_FILE``. Every node's ``main()``
(:func:`juggler_interfaces.node_main.run_node`), the recorder, the player and the launcher point
it here unless the user already set it. Its parts:

**Transports.** Fast DDS's default shared-memory segment is 512 KB per participant. Two 640x480
mono8 images (300 KB each) do not fit in it at once, so a process publishing a stereo pair drops
samples at the transport; with reliable keep-last QoS the repair often comes after the sample
has left the writer's history, and it is lost for good. Measured with
``test/load_publisher.py``: 7 of 2500 control-rate messages and 25 of 313 camera_info lost per
5 s without a 32 MB segment, none with it. Hosts in network namespaces (``juggler run --hosts``)
take UDP only (``udp_only``): shared memory would join them through ``/dev/shm``, which they
share, and bypass their links.

**Recovery** (``recovery='fast'``, the default; ``JUGGLER_DDS_RECOVERY=default`` gives Fast
DDS's own timing, for comparison). A reliable reader that lost samples (a cut link, a lost
datagram) delivers nothing newer in order until the writer answers its ACKNACK with the repair
or a GAP, and it sends the ACKNACK when it hears a HEARTBEAT, which a writer sends every
``heartbeatPeriod`` (Fast DDS default 3 s). So after a cut a stream can stay silent up to a
heartbeat period after the link is back; the fast profile sends one every
``HEARTBEAT_PERIOD_S``. The participants' lease (``leaseDuration``, default 20 s) and
announcement period (``leaseAnnouncement``, default 3 s) decide how long a dead participant
stays matched and how soon a new one is found: ``LEASE_S`` keeps a participant through a cut
shorter than it (so a cut is repaired, not rediscovered) and drops a killed one within it;
``ANNOUNCEMENT_S`` lets a respawned node and the graph find each other within it. Deadline and
liveliness QoS are not used: a stale command or state is caught by the nodes' own watchdogs on
their stamps (juggler_sim.command_watchdog, the torque controller's ``state_timeout``), which
do not depend on when a listener callback runs. docs/results.md measures both settings: the
short heartbeat halves the repair after lost packets; a link that goes down and up again Fast
DDS recovers slowly with either (it binds to the interfaces it found at start).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

__all__ = ['PROFILE_ENV', 'RECOVERY_ENV', 'ensure_fastdds_profile', 'profile_xml',
           'write_fastdds_profile']

PROFILE_ENV = 'FASTRTPS_DEFAULT_PROFILES_FILE'
RECOVERY_ENV = 'JUGGLER_DDS_RECOVERY'
HEARTBEAT_ENV = 'JUGGLER_DDS_HEARTBEAT_S'
RECOVERY_CHOICES = ('fast', 'default')
SEGMENT_SIZE = 32 * 1024 * 1024
UDP_BUFFER = 4 * 1024 * 1024
HEARTBEAT_PERIOD_S = 0.1
LEASE_S = 10.0
ANNOUNCEMENT_S = 1.0


def _duration(tag: str, seconds: float) -> str:
    sec = int(seconds)
    return (f'<{tag}><sec>{sec}</sec><nanosec>{int(round((seconds - sec) * 1e9))}</nanosec>'
            f'</{tag}>')


def profile_xml(udp_only: bool = False, recovery: str = 'fast',
                heartbeat_s: float = HEARTBEAT_PERIOD_S) -> str:
    """The profile file's text: transports (shared memory + UDP, or UDP only) and timing."""
    if recovery not in RECOVERY_CHOICES:
        raise ValueError(f'{RECOVERY_ENV}={recovery!r}: expected one of {RECOVERY_CHOICES}')
    shm = (f"""    <transport_descriptor>
      <transport_id>juggler_shm</transport_id>
      <type>SHM</type>
      <segment_size>{SEGMENT_SIZE}</segment_size>
      <port_queue_capacity>4096</port_queue_capacity>
    </transport_descriptor>
""" if not udp_only else '')
    udp = f"""    <transport_descriptor>
      <transport_id>juggler_udp</transport_id>
      <type>UDPv4</type>
      <sendBufferSize>{UDP_BUFFER}</sendBufferSize>
      <receiveBufferSize>{UDP_BUFFER}</receiveBufferSize>
    </transport_descriptor>
"""
    used = ('' if udp_only else '        <transport_id>juggler_shm</transport_id>\n') + \
        '        <transport_id>juggler_udp</transport_id>\n'
    fast = recovery == 'fast'
    builtin = (f"""      <builtin>
        <discovery_config>
          {_duration('leaseDuration', LEASE_S)}
          {_duration('leaseAnnouncement', ANNOUNCEMENT_S)}
        </discovery_config>
      </builtin>
""" if fast else '')
    endpoints = (f"""  <data_writer profile_name="juggler_writer" is_default_profile="true">
    <times>
      {_duration('heartbeatPeriod', heartbeat_s)}
    </times>
  </data_writer>
""" if fast else '')
    return f"""<?xml version="1.0" encoding="UTF-8" ?>
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
{shm}{udp}  </transport_descriptors>
  <participant profile_name="juggler_participant" is_default_profile="true">
    <rtps>
{builtin}      <userTransports>
{used}      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
{endpoints}</profiles>
"""


def write_fastdds_profile(udp_only: bool = False, recovery: str | None = None,
                          path: str | Path | None = None) -> Path:
    """Write the profile (default: a per-user file per variant in the temp dir); its path.

    ``recovery`` None: from ``JUGGLER_DDS_RECOVERY`` (default ``fast``).
    """
    recovery = recovery or os.environ.get(RECOVERY_ENV) or 'fast'
    # JUGGLER_DDS_HEARTBEAT_S: the fast profile's heartbeat period, for measuring others
    heartbeat = float(os.environ.get(HEARTBEAT_ENV) or HEARTBEAT_PERIOD_S)
    text = profile_xml(udp_only, recovery, heartbeat)
    variant = f"{'udp' if udp_only else 'shm'}_{recovery}" + \
        (f'_{heartbeat:g}' if recovery == 'fast' else '')
    target = Path(path) if path is not None else \
        Path(tempfile.gettempdir()) / f'juggler_fastdds_{variant}_{os.getuid()}.xml'
    if not target.is_file() or target.read_text(encoding='utf-8') != text:
        tmp = target.with_suffix(f'.{os.getpid()}.tmp')
        tmp.write_text(text, encoding='utf-8')
        tmp.replace(target)
    return target


def ensure_fastdds_profile(environ: dict[str, str] | None = None) -> str:
    """Point ``FASTRTPS_DEFAULT_PROFILES_FILE`` at the profile unless it is already set.

    Call before ``rclpy.init()``; pass a child's environment dict to prepare a subprocess.
    Returns the profile path in effect.
    """
    env = os.environ if environ is None else environ
    if not env.get(PROFILE_ENV):
        env[PROFILE_ENV] = str(write_fastdds_profile(recovery=env.get(RECOVERY_ENV)))
    return env[PROFILE_ENV]
