"""``python -m juggler_bringup.experiments``: the same as ``juggler experiment``."""

import sys

from .command_line import main

sys.exit(main())
