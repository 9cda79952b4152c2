"""Where a run's nodes go: ``juggler run --hosts SPEC [--only GROUP]``.

Without ``--only`` every group gets a network namespace of the run (:mod:`netns_hosts`); with
``--only GROUP`` this machine starts that group alone and discovers the others over the
network (``ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET`` unless set; set ``ROS_STATIC_PEERS`` where
there is no multicast), in the domain given by ``--domain-id`` (required: every machine must
use the same one).
"""

from __future__ import annotations

import argparse
import contextlib
import os
from typing import Any, Callable

from juggler_bringup.netns_hosts import NetnsHosts, parse_hosts
from juggler_bringup.scenario import Scenario

#: what the launcher's own monitor needs of the run's environment to hear the graph
DISCOVERY_KEYS = ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE', 'ROS_STATIC_PEERS',
                  'FASTRTPS_DEFAULT_PROFILES_FILE')

Placer = Callable[[str, list[str]], list[str]]


def placement(args: argparse.Namespace, sc: Scenario, env: dict[str, str]
              ) -> tuple[Scenario, dict[str, str], Any, Placer | None]:
    """(scenario to start here, its environment, the hosts' context manager, placer)."""
    if args.only is not None and not args.hosts:
        raise ValueError('--only GROUP needs --hosts')
    if not args.hosts:
        return sc, env, contextlib.nullcontext(), None
    if args.composed:
        raise ValueError('--hosts runs one process per node; leave out --composed')
    groups = parse_hosts(args.hosts, [n.name for n in sc.nodes])
    if args.only is not None:
        if not 1 <= args.only <= len(groups):
            raise ValueError(f'--only {args.only}: --hosts has groups 1..{len(groups)}')
        if args.domain_id is None and not os.environ.get('ROS_DOMAIN_ID'):
            raise ValueError('--only needs --domain-id (the same on every machine)')
        mine = set(groups[args.only - 1])
        env = dict(env, ROS_AUTOMATIC_DISCOVERY_RANGE=os.environ.get(
            'ROS_AUTOMATIC_DISCOVERY_RANGE', 'SUBNET'))
        here = Scenario(sc.name, sc.description, [n for n in sc.nodes if n.name in mine],
                        sc.parameters)
        return here, env, contextlib.nullcontext(), None
    # Created now, before the launcher's own participant (the run monitor) starts: a DDS
    # participant announces the addresses its host has when it is created, and one made before
    # the bridge existed is never reached from the hosts (seen: the monitor stuck at t = 0).
    hosts = NetnsHosts(len(groups)).__enter__()
    return sc, hosts.env(env), hosts, hosts.placer(groups)
