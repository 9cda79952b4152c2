"""Each package.xml declares what its code and tests import, and the packages depend one way.

The imports of every .py file of a package (setup.py aside: that is the build tool's) are read
with ``ast`` and mapped to the ROS package or rosdep key that provides them; the package's code
must declare each in an ``exec_depend`` / ``depend`` tag, its tests (``test/``) in one of those
or a ``test_depend``. The graph of DESIGN.md ("the house we want"):

    juggler_bringup -> juggler_sim, juggler_vision, juggler_control   (none imports another)
                    -> juggler_description (no ROS) -> juggler_msgs (juggler_interfaces)
"""

from __future__ import annotations

import ast
import sys
import xml.etree.ElementTree as ET
from functools import lru_cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: the workspace's packages and the Python packages each one installs
PYTHON_PACKAGES = {
    'juggler_msgs': {'juggler_msgs', 'juggler_interfaces'},
    'juggler_description': {'juggler_description'},
    'juggler_sim': {'juggler_sim'},
    'juggler_vision': {'juggler_vision'},
    'juggler_control': {'juggler_control'},
    'juggler_bringup': {'juggler_bringup'},
}
#: the side-by-side packages of the middle row: none may import another
SIDE_BY_SIDE = ('juggler_sim', 'juggler_vision', 'juggler_control')

#: imported module -> the rosdep key that provides it (pip-only wheels: the rosdep "-pip" keys)
PYTHON_DEPENDENCIES = {
    'cv2': 'python3-opencv',
    'matplotlib': 'python3-matplotlib',
    'mcap': 'python3-mcap-pip',
    'mujoco': 'python3-mujoco-pip',
    'numpy': 'python3-numpy',
    'pytest': 'python3-pytest',
    'rosbags': 'python3-rosbags-pip',
    'yaml': 'python3-yaml',
}
#: ROS packages whose Python package has the package's name
ROS_PACKAGES = {'ament_index_python', 'builtin_interfaces', 'diagnostic_msgs', 'geometry_msgs',
                'rcl_interfaces', 'rclpy', 'rosgraph_msgs', 'sensor_msgs', 'std_msgs'}
#: what a ROS-free package may import besides the standard library
ROS_FREE = {'numpy', 'yaml'}


def provider(module: str) -> str:
    """The package (ROS name or rosdep key) that provides top-level module ``module``."""
    for package, modules in PYTHON_PACKAGES.items():
        if module in modules:
            return package
    if module in PYTHON_DEPENDENCIES:
        return PYTHON_DEPENDENCIES[module]
    if module in ROS_PACKAGES:
        return module
    raise AssertionError(f'no package.xml key known for module {module!r}: add it to '
                         'PYTHON_DEPENDENCIES or ROS_PACKAGES in this test')


def imported_modules(path: Path) -> set[str]:
    """Top-level names of the absolute imports in ``path`` (anywhere in the file), stdlib left
    out."""
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding='utf-8'), str(path))):
        if isinstance(node, ast.Import):
            names.update(alias.name.split('.')[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split('.')[0])
    return {n for n in names if n not in sys.stdlib_module_names}


@lru_cache(maxsize=None)
def package_imports(package: str, tests: bool) -> dict[str, set[str]]:
    """Module -> the files importing it, for the package's code or its tests (``test/``).

    Test helper modules beside the tests (``from sim_helpers import ...``) are the tests' own.
    """
    base = ROOT / package
    found: dict[str, set[str]] = {}
    for path in sorted(base.rglob('*.py')):
        rel = path.relative_to(base)
        if rel.parts[0] in ('build', 'install') or rel == Path('setup.py'):
            continue
        if (rel.parts[0] == 'test') != tests:
            continue
        local = {p.stem for p in path.parent.glob('*.py')}
        for module in imported_modules(path) - local:
            found.setdefault(module, set()).add(str(rel))
    return found


def declared(package: str, tags: tuple[str, ...]) -> set[str]:
    root = ET.parse(ROOT / package / 'package.xml').getroot()
    return {(e.text or '').strip() for tag in tags for e in root.iter(tag)}


RUN_TAGS = ('depend', 'exec_depend')
TEST_TAGS = RUN_TAGS + ('test_depend',)


@pytest.mark.parametrize('package', sorted(PYTHON_PACKAGES))
def test_package_xml_declares_every_import(package: str) -> None:
    for tests, tags in ((False, RUN_TAGS), (True, TEST_TAGS)):
        have = declared(package, tags)
        missing = {}
        for module, files in package_imports(package, tests).items():
            key = provider(module)
            if key != package and key not in have:
                missing[key] = sorted(files)
        kind = 'tests' if tests else 'code'
        assert not missing, (f'{package}/package.xml lacks {sorted(missing)} ({"/".join(tags)}) '
                             f'that its {kind} import: {missing}')


@pytest.mark.parametrize('package', sorted(PYTHON_PACKAGES))
def test_declared_workspace_dependencies_are_used(package: str) -> None:
    """A declared dependency on another of our packages is imported (no stale edges)."""
    used = {provider(m) for tests in (False, True) for m in package_imports(package, tests)}
    stale = (declared(package, TEST_TAGS) & set(PYTHON_PACKAGES)) - used
    assert not stale, f'{package}/package.xml declares {sorted(stale)} but nothing imports them'


def workspace_imports(package: str) -> dict[str, set[str]]:
    """Our packages that ``package``'s code and tests import -> the importing files."""
    out: dict[str, set[str]] = {}
    for tests in (False, True):
        for module, files in package_imports(package, tests).items():
            key = provider(module)
            if key in PYTHON_PACKAGES and key != package:
                out.setdefault(key, set()).update(files)
    return out


@pytest.mark.parametrize('package', SIDE_BY_SIDE)
def test_sim_vision_control_import_only_the_description_and_the_messages(package: str) -> None:
    allowed = {'juggler_description', 'juggler_msgs'}
    wrong = {k: sorted(v) for k, v in workspace_imports(package).items() if k not in allowed}
    assert not wrong, f'{package} imports {wrong}; it may import only {sorted(allowed)}'


def test_description_imports_no_ros() -> None:
    for tests in (False, True):
        extra = {m: sorted(f) for m, f in package_imports('juggler_description', tests).items()
                 if m not in ROS_FREE | {'juggler_description'} | ({'pytest'} if tests else set())}
        assert not extra, f'juggler_description must stay ROS-free, but imports {extra}'


def test_only_bringup_and_the_workspace_tests_import_bringup() -> None:
    for package in PYTHON_PACKAGES:
        if package != 'juggler_bringup':
            assert 'juggler_bringup' not in workspace_imports(package), package


def test_the_scanner_sees_imports_inside_functions(tmp_path: Path) -> None:
    """The checks above would pass vacuously if the scanner missed deferred imports."""
    source = tmp_path / 'm.py'
    source.write_text('import os\n\ndef f():\n    from juggler_control.mirror_law import x\n'
                      '    import numpy.linalg\n')
    assert imported_modules(source) == {'juggler_control', 'numpy'}
    assert 'juggler_description' in workspace_imports('juggler_vision')
