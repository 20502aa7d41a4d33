"""Point the ROS wheels' exported CMake include paths at this interpreter (safe to repeat).

The ros-jazzy-* wheels were built with a Python in ``/opt/python/cp311-cp311``, and their
``share/*/cmake/*.cmake`` export files name that interpreter's include directory and its numpy
headers.  CMake refuses an imported target whose include path does not exist, so building an
interface package (``rosidl_generate_interfaces``) fails until those two prefixes name this
venv's Python headers and numpy.  Run with the venv's own python:
``.venv/bin/python .ci/fix_wheel_cmake_paths.py .venv``.  Files already fixed are left alone.
"""
from pathlib import Path
import sys
import sysconfig

import numpy

WHEEL_PYTHON = '/opt/python/cp311-cp311'
WHEEL_INCLUDE = WHEEL_PYTHON + '/include/python3.11'
WHEEL_NUMPY_INCLUDE = WHEEL_PYTHON + '/lib/python3.11/site-packages/numpy/_core/include'


def fix(prefix: Path) -> int:
    """Rewrite the two prefixes in ``prefix/share/*/cmake/*.cmake``; returns files changed."""
    replacements = ((WHEEL_NUMPY_INCLUDE, numpy.get_include()),
                    (WHEEL_INCLUDE, sysconfig.get_paths()['include']))
    changed = 0
    for path in sorted(prefix.glob('share/*/cmake/*.cmake')):
        text = path.read_text()
        if WHEEL_PYTHON not in text:
            continue
        new = text
        for old, here in replacements:
            new = new.replace(old, here)
        if new != text:
            tmp = path.with_name(path.name + '.tmp')
            tmp.write_text(new)
            tmp.replace(path)
            changed += 1
    return changed


def main(argv=None):
    args = sys.argv[1:] if argv is None else argv
    prefix = Path(args[0] if args else sys.prefix)
    if not (prefix / 'share').is_dir():
        sys.exit(f'fix_wheel_cmake_paths: {prefix}/share does not exist')
    print(f'fix_wheel_cmake_paths: {fix(prefix)} CMake export files pointed at {sys.executable}')


if __name__ == '__main__':
    main()
