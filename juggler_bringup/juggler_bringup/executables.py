"""Find a node's executable through the ament index, exactly as ``ros2 run`` does (no rclpy)."""

from __future__ import annotations

import os
from pathlib import Path

from ament_index_python.packages import PackageNotFoundError, get_package_prefix


class ExecutableNotFound(LookupError):
    pass


def executable_path(package: str, executable: str) -> Path:
    """``<prefix of package>/lib/<package>/<executable>``, the path ``ros2 run`` starts."""
    try:
        prefix = Path(get_package_prefix(package))
    except PackageNotFoundError as exc:
        raise ExecutableNotFound(
            f'package {package!r} is not in the ament index (AMENT_PREFIX_PATH='
            f'{os.environ.get("AMENT_PREFIX_PATH", "")!r}); run `make demo` or `make test` '
            f'once to install the workspace') from exc
    lib = prefix / 'lib' / package
    path = lib / executable
    if not (path.is_file() and os.access(path, os.X_OK)):
        found = sorted(p.name for p in lib.iterdir()) if lib.is_dir() else []
        raise ExecutableNotFound(f'package {package!r} has no executable {executable!r}; '
                                 f'it has {found}')
    return path
