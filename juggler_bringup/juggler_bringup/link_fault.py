"""Cut a host's link for a while: ``ip link set <its veth> down``, wait, ``up`` again.

For runs with ``juggler run --hosts`` (network namespaces, :mod:`netns_hosts`)::

    python -m juggler_bringup.link_fault LAUNCHER_PID HOST SECONDS

HOST is 0-based (the order of ``--hosts``). The veth's bridge side goes down, so the host can
neither send nor receive; DDS's reliable writers keep what was not acknowledged and repair it
when the link is back (heartbeats), and participants stay alive as long as the cut is shorter
than their lease duration (Fast DDS default 20 s).
"""

from __future__ import annotations

import subprocess
import sys
import time


def veth(run_id: int, host: int) -> str:
    return f'jgv{run_id}h{host}'


def cut(run_id: int, host: int, seconds: float) -> float:
    """Take the link down for ``seconds``; returns how long it was down (wall s)."""
    link = veth(run_id, host)
    subprocess.run(['ip', 'link', 'set', link, 'down'], check=True)
    down = time.monotonic()
    try:
        time.sleep(seconds)
    finally:
        subprocess.run(['ip', 'link', 'set', link, 'up'], check=True)
    return time.monotonic() - down


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    took = cut(int(args[0]), int(args[1]), float(args[2]))
    print(f'{veth(int(args[0]), int(args[1]))} down for {took:.3f} s', flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
