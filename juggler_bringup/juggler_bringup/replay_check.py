"""Rerun the vision stage on a bag: ``juggler rerun BAG --nodes stereo_processor,ball_observer``.

    python -m juggler_bringup.replay_check BAG [--vision-delay S] [juggler rerun options]

Kept as a name for the old check, which replayed only the camera topics and /clock and so fed
the observer no /joint_states once it came to read them; :mod:`juggler_bringup.rerun` finds a
node's inputs from its own subscriptions. ``--vision-delay`` is ``--param
ball_observer.vision_delay=S`` (a what-if).
"""

from __future__ import annotations

import argparse
import sys

from juggler_bringup import rerun

VISION_NODES = 'stereo_processor,ball_observer'


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('bag')
    parser.add_argument('--vision-delay', type=float, help='what-if: the observer\'s vision_delay')
    args, rest = parser.parse_known_args(argv)
    extra = ['--param', f'ball_observer.vision_delay={args.vision_delay}'] \
        if args.vision_delay is not None else []
    return rerun.main([args.bag, '--nodes', VISION_NODES, *extra, *rest])


if __name__ == '__main__':
    sys.exit(main())
