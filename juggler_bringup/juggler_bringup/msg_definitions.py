"""Message definitions and type hashes, found the way rosbag2_storage_mcap finds them.

Core module (no rclpy). A type ``pkg/msg/Type`` is looked up in the ament index
(``share/pkg/msg/Type.msg``); its full definition is the ``.msg`` text followed, for each
dependency in depth-first order (each once), by a line of 80 ``=``, ``MSG: pkg/Type`` and
that dependency's text. The RIHS01 type hash comes from the ``.json`` type description that
rosidl installs beside the ``.msg`` file.
"""

from __future__ import annotations

import json
import re
from functools import lru_cache
from pathlib import Path

from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

__all__ = [
    'DefinitionNotFoundError',
    'full_message_definition',
    'split_type_name',
    'type_description_hash',
]

_SEPARATOR = '=' * 80 + '\n'
_TYPE_RE = re.compile(r'^([a-zA-Z][a-zA-Z0-9_]*)/(?:(msg|srv)/)?([a-zA-Z][a-zA-Z0-9_]*)$')
# The field type at the start of a line ("pkg/Type" in "pkg/Type[] name"), as rosbag2 parses it.
_FIELD_TYPE_RE = re.compile(r'(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+')
_PRIMITIVES = frozenset({
    'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16',
    'int32', 'uint32', 'int64', 'uint64', 'string', 'wstring',
})


class DefinitionNotFoundError(LookupError):
    """A message type has no installed definition."""


def split_type_name(type_name: str) -> tuple[str, str, str]:
    """Split ``pkg/msg/Type`` or ``pkg/Type`` into ``(pkg, 'msg', Type)``."""
    match = _TYPE_RE.match(type_name)
    if match is None:
        raise ValueError(
            f'type name {type_name!r} is not understood; expected "pkg/msg/Type" or "pkg/Type"')
    return match.group(1), match.group(2) or 'msg', match.group(3)


def _interface_file(type_name: str, suffix: str) -> Path:
    package, namespace, name = split_type_name(type_name)
    try:
        share = Path(get_package_share_directory(package))
    except PackageNotFoundError:
        raise DefinitionNotFoundError(
            f'package {package!r} of type {type_name!r} is not in the ament index '
            '(AMENT_PREFIX_PATH / the venv share/ament_index)') from None
    path = share / namespace / f'{name}{suffix}'
    if not path.is_file():
        raise DefinitionNotFoundError(f'no {suffix} file for {type_name!r}: expected {path}')
    return path


@lru_cache(maxsize=None)
def _msg_text(type_name: str) -> str:
    return _interface_file(type_name, '.msg').read_text(encoding='utf-8')


def _dependencies(text: str, package: str) -> list[str]:
    deps = set()
    for match in _FIELD_TYPE_RE.finditer(text):
        field_type = match.group(1)
        if field_type in _PRIMITIVES:
            continue
        deps.add(field_type if '/' in field_type else f'{package}/{field_type}')
    return sorted(deps)


@lru_cache(maxsize=None)
def full_message_definition(type_name: str) -> str:
    """Return the concatenated ``ros2msg`` definition of ``type_name`` as rosbag2 stores it."""
    seen: set[str] = set()

    def append(name: str, depth: int) -> str:
        if depth <= 0:
            raise RecursionError(f'message definition of {type_name!r} nests deeper than 50')
        text = _msg_text(name)
        result = text
        for dep in _dependencies(text, split_type_name(name)[0]):
            if dep not in seen:
                seen.add(dep)
                result += '\n' + _SEPARATOR + f'MSG: {dep}\n' + append(dep, depth - 1)
        return result

    return append(type_name, 50)


@lru_cache(maxsize=None)
def type_description_hash(type_name: str) -> str:
    """Return the ``RIHS01_...`` hash of ``type_name`` (``''`` when it has no .json)."""
    package, namespace, name = split_type_name(type_name)
    try:
        path = _interface_file(type_name, '.json')
    except DefinitionNotFoundError:
        return ''
    full_name = f'{package}/{namespace}/{name}'
    for entry in json.loads(path.read_text(encoding='utf-8')).get('type_hashes', []):
        if entry.get('type_name') == full_name:
            return str(entry['hash_string'])
    return ''
