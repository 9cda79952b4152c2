"""Hosts for a run: node groups in network namespaces of their own, on a bridge of the run's own.

``juggler run one_ball --hosts
"juggler_sim,stereo_camera;stereo_processor,ball_observer;mirror_law,torque_controller"`` puts each
``;``-separated group of nodes in its own network namespace ``jg<pid>h<i>``: one veth pair to the
run's bridge ``jgb<pid>``, one address per host (``10.213.<k>.<i+2>/24``; the bridge, where the
launcher's monitor and the recorder talk from, is ``.1``), loopback up, a multicast route on the
veth and no other route: nothing leaves this machine. DDS then discovers across real network
interfaces: discovery range SUBNET, every host's address a static peer (works without multicast
too), and UDP only (juggler_interfaces.dds_profile: Fast DDS's shared-memory transport would
otherwise connect the namespaces through /dev/shm, which they share).

Removal: the launcher removes everything on exit; a watcher process of its own session removes
it when the launcher dies without a word (SIGKILL: its pipe closes); and every start removes
what a run whose launcher pid is gone left behind (:func:`remove_stale`).

On real machines the same grouping runs with ``--only GROUP`` on each machine (no namespaces;
README "Running across machines").
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from dataclasses import dataclass, field
from typing import Callable

from juggler_interfaces.dds_profile import PROFILE_ENV, RECOVERY_ENV, write_fastdds_profile

__all__ = ['NetnsHosts', 'parse_hosts', 'remove_stale']

_NS = re.compile(r'^jg(\d+)h(\d+)$')

def parse_hosts(spec: str, node_names: list[str]) -> list[list[str]]:
    """``"a,b;c;d,e"`` -> ``[['a', 'b'], ['c'], ['d', 'e']]``: every node placed exactly once."""
    groups = [[n.strip() for n in part.split(',') if n.strip()] for part in spec.split(';')]
    if any(not g for g in groups):
        raise ValueError(f'--hosts {spec!r}: an empty host; expected "node,node;node;..."')
    placed = [n for g in groups for n in g]
    unknown = sorted(set(placed) - set(node_names))
    twice = sorted({n for n in placed if placed.count(n) > 1})
    missing = sorted(set(node_names) - set(placed))
    for what, names in (('unknown nodes', unknown), ('nodes placed twice', twice),
                        ('nodes on no host', missing)):
        if names:
            raise ValueError(f'--hosts {spec!r}: {what} {names}; the scenario has {node_names}')
    return groups


def _ip(*args: str, check: bool = True) -> subprocess.CompletedProcess:
    return subprocess.run(['ip', *args], capture_output=True, text=True, check=check)


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _remove(run_id: int) -> None:
    for name in _ip('netns', 'list', check=False).stdout.split():
        m = _NS.match(name)
        if m and int(m.group(1)) == run_id:
            _ip('netns', 'delete', name, check=False)   # takes its veth pair with it
    _ip('link', 'delete', f'jgb{run_id}', check=False)


def remove_stale() -> list[int]:
    """Remove the namespaces and bridges of runs whose launcher is gone; their run ids."""
    stale = set()
    for name in _ip('netns', 'list', check=False).stdout.split():
        m = _NS.match(name)
        if m and not _pid_alive(int(m.group(1))):
            stale.add(int(m.group(1)))
    for line in _ip('-o', 'link', 'show', check=False).stdout.splitlines():
        m = re.search(r': jgb(\d+)[:@]', line)
        if m and not _pid_alive(int(m.group(1))):
            stale.add(int(m.group(1)))
    for run_id in stale:
        _remove(run_id)
    return sorted(stale)


@dataclass
class NetnsHosts:
    """The namespaces of one run; a context manager that always removes them."""

    n_hosts: int
    run_id: int = field(default_factory=os.getpid)

    def __post_init__(self) -> None:
        self.subnet = f'10.213.{self.run_id % 250}'
        self.bridge = f'jgb{self.run_id}'
        self._watcher: subprocess.Popen | None = None

    def namespace(self, host: int) -> str:
        return f'jg{self.run_id}h{host}'

    def veth(self, host: int) -> str:
        """The bridge side of the host's link (its end in the namespace is ``eth0``)."""
        return f'jgv{self.run_id}h{host}'

    def address(self, host: int) -> str:
        return f'{self.subnet}.{host + 2}'

    @property
    def peers(self) -> list[str]:
        return [f'{self.subnet}.1'] + [self.address(i) for i in range(self.n_hosts)]

    def __enter__(self) -> 'NetnsHosts':
        """Create the hosts (once: entering again is a no-op)."""
        if self._watcher is not None:
            return self
        remove_stale()
        # The watcher outlives a SIGKILLed launcher: it reads its pipe until EOF, then removes
        # (started first, so a launcher killed while creating the hosts leaves nothing either).
        self._watcher = subprocess.Popen(
            [sys.executable, '-m', 'juggler_bringup.netns_hosts', '--watch', str(self.run_id)],
            stdin=subprocess.PIPE, start_new_session=True)
        try:
            _ip('link', 'add', self.bridge, 'type', 'bridge')
            _ip('addr', 'add', f'{self.subnet}.1/24', 'dev', self.bridge)
            _ip('link', 'set', self.bridge, 'up')
            for i in range(self.n_hosts):
                ns, veth = self.namespace(i), self.veth(i)
                _ip('netns', 'add', ns)
                _ip('link', 'add', veth, 'type', 'veth', 'peer', 'name', 'eth0', 'netns', ns)
                _ip('link', 'set', veth, 'master', self.bridge)
                _ip('link', 'set', veth, 'up')
                _ip('-n', ns, 'addr', 'add', f'{self.address(i)}/24', 'dev', 'eth0')
                _ip('-n', ns, 'link', 'set', 'eth0', 'up')
                _ip('-n', ns, 'link', 'set', 'lo', 'up')
                _ip('-n', ns, 'route', 'add', '224.0.0.0/4', 'dev', 'eth0')
        except subprocess.CalledProcessError as exc:
            self.__exit__()
            raise RuntimeError(f'creating the hosts failed: {" ".join(exc.cmd)}: '
                               f'{exc.stderr.strip()}') from None
        return self

    def __exit__(self, *exc: object) -> None:
        _remove(self.run_id)
        if self._watcher is not None:
            self._watcher.stdin.close()
            self._watcher.wait(timeout=10)

    def wrap(self, host: int, command: list[str]) -> list[str]:
        return ['ip', 'netns', 'exec', self.namespace(host), *command]

    def placer(self, groups: list[list[str]]) -> Callable[[str, list[str]], list[str]]:
        """(node name, command) -> the command run on that node's host."""
        host_of = {name: i for i, group in enumerate(groups) for name in group}
        return lambda name, command: self.wrap(host_of[name], command)

    def env(self, env: dict[str, str]) -> dict[str, str]:
        """A run's environment for discovery across the hosts (UDP only, static peers)."""
        out = dict(env)
        out['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'SUBNET'
        out['ROS_STATIC_PEERS'] = ';'.join(self.peers)
        out[PROFILE_ENV] = str(write_fastdds_profile(udp_only=True,
                                                     recovery=env.get(RECOVERY_ENV)))
        return out


def _watch(run_id: int) -> int:
    try:
        while sys.stdin.buffer.read(4096):
            pass
    finally:
        _remove(run_id)
    return 0


if __name__ == '__main__':
    if len(sys.argv) == 3 and sys.argv[1] == '--watch':
        sys.exit(_watch(int(sys.argv[2])))
    print('usage: python -m juggler_bringup.netns_hosts --watch RUN_ID', file=sys.stderr)
    sys.exit(2)
