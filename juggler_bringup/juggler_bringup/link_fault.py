"""Faults on a host's link, for runs with ``juggler run --hosts`` (network namespaces)::

    python -m juggler_bringup.link_fault cut  LAUNCHER_PID HOST SECONDS
    python -m juggler_bringup.link_fault loss LAUNCHER_PID HOST PERCENT SECONDS

HOST is 0-based (the order of ``--hosts``); LAUNCHER_PID names the run (:mod:`netns_hosts`).

``cut``: the veth's bridge side goes down (``ip link set ... down``) for SECONDS, so the host
can neither send nor receive; DDS's reliable writers keep what was not acknowledged and repair
it when the link is back (heartbeats, juggler_interfaces.dds_profile), and participants stay
matched while the cut is shorter than their lease.

``loss``: PERCENT % of the packets the host sends and of those it receives are dropped at
random, for SECONDS (this kernel has no ``tc netem``; an nftables ``numgen random`` rule on the
host's ``eth0``, in a table of the host's own namespace, so removing the namespace removes it
too, also when this process is killed).

Each prints the wall-clock instants (``time.time()``) the fault began and ended, to set beside
the stamps of a real-time bag.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import time

from juggler_bringup.netns_hosts import NetnsHosts

#: the nftables table a loss fault adds in the host's namespace
LOSS_TABLE = 'juggler_loss'


def _host(run_id: int, host: int) -> NetnsHosts:
    return NetnsHosts(host + 1, run_id)


def cut(run_id: int, host: int, seconds: float) -> tuple[float, float]:
    """Take the link down for ``seconds``; (wall instant down, wall instant up again)."""
    link = _host(run_id, host).veth(host)
    subprocess.run(['ip', 'link', 'set', link, 'down'], check=True)
    down = time.time()
    try:
        time.sleep(seconds)
    finally:
        subprocess.run(['ip', 'link', 'set', link, 'up'], check=True)
    return down, time.time()


def loss_rules(percent: float) -> str:
    """An nft script: drop ``percent`` % of eth0's packets each way (in steps of 0.1 %)."""
    if not 0 < percent <= 100:
        raise ValueError(f'loss percent must be in (0, 100], got {percent}')
    per_mille = int(round(percent * 10))
    rule = ('counter drop' if per_mille >= 1000 else
            f'numgen random mod 1000 < {per_mille} counter drop')
    return (f'table inet {LOSS_TABLE} {{\n'
            f'  chain in {{ type filter hook input priority -10; iifname "eth0" {rule}; }}\n'
            f'  chain out {{ type filter hook output priority -10; oifname "eth0" {rule}; }}\n'
            f'}}\n')


def loss(run_id: int, host: int, percent: float, seconds: float) -> tuple[float, float, str]:
    """Drop ``percent`` % each way for ``seconds``; (wall start, wall end, nft's counters)."""
    if shutil.which('nft') is None:
        raise RuntimeError('packet loss needs nftables (`apt-get install nftables`)')
    ns = _host(run_id, host).namespace(host)
    nft = ['ip', 'netns', 'exec', ns, 'nft']
    subprocess.run([*nft, '-f', '-'], input=loss_rules(percent), text=True, check=True)
    start = time.time()
    try:
        time.sleep(seconds)
    except KeyboardInterrupt:   # Ctrl-C ends the loss early, reported as any other end
        pass
    finally:
        counters = subprocess.run([*nft, 'list', 'table', 'inet', LOSS_TABLE],
                                  capture_output=True, text=True).stdout
        subprocess.run([*nft, 'delete', 'table', 'inet', LOSS_TABLE], check=False)
    dropped = ' '.join(line.strip() for line in counters.splitlines() if 'counter' in line)
    return start, time.time(), dropped


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) == 4 and args[0] == 'cut':
        run_id, host = int(args[1]), int(args[2])
        down, up = cut(run_id, host, float(args[3]))
        print(f'{_host(run_id, host).veth(host)} down at {down:.3f}, up at {up:.3f} '
              f'({up - down:.3f} s)', flush=True)
        return 0
    if len(args) == 5 and args[0] == 'loss':
        run_id, host = int(args[1]), int(args[2])
        start, end, dropped = loss(run_id, host, float(args[3]), float(args[4]))
        print(f'host {host}: {args[3]} % loss from {start:.3f} to {end:.3f} '
              f'({end - start:.3f} s); {dropped}', flush=True)
        return 0
    print(__doc__, file=sys.stderr)
    return 2


if __name__ == '__main__':
    sys.exit(main())
