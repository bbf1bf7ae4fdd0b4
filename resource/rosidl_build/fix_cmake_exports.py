"""Point the ROS wheels' exported CMake targets at this environment's Python and numpy headers.

The message wheels from PyPI export ``<pkg>__rosidl_generator_py`` targets whose
INTERFACE_INCLUDE_DIRECTORIES name the wheel builder's
``/opt/python/cp311-cp311/include/python3.11`` and ``.../site-packages/numpy/_core/include``.
CMake refuses an imported target naming a directory that does not exist, so building any
interface package that depends on those messages (those of resource/) fails until they name this
interpreter's include directory and this numpy's instead. Idempotent: a file already right is
left alone. Run with the environment's Python: ``.venv/bin/python fix_cmake_exports.py``.
"""

from __future__ import annotations

import argparse
import re
import sys
import sysconfig
from pathlib import Path

#: The exported targets of the Python bindings of every message package of the wheels.
EXPORT_GLOB = "share/*/cmake/export_*__rosidl_generator_pyExport.cmake"
#: An include directory of some CPython (``.../include/python3.11``) or of some numpy.
PYTHON_INCLUDE = re.compile(r'[^";]*/include/python3\.\d+')
NUMPY_INCLUDE = re.compile(r'[^";]*/site-packages/numpy/_?core/include')


class FixError(Exception):
    """The environment is not what the fix expects; the message says what is missing."""


def include_dirs() -> tuple[str, str]:
    """This interpreter's C header directory and numpy's, both checked to exist, symbolic links
    resolved (a venv reached through a link must not name the link)."""
    python_include = str(Path(sysconfig.get_paths()["include"]).resolve())
    if not (Path(python_include) / "Python.h").is_file():
        raise FixError(f"{python_include}/Python.h not found: install this Python's development headers")
    try:
        import numpy
    except ImportError as error:
        raise FixError(f"numpy is not importable by {sys.executable}: {error}") from error
    return python_include, str(Path(numpy.get_include()).resolve())


def fix_file(path: Path, python_include: str, numpy_include: str) -> bool:
    """Rewrite the include directories in one export file; True if the file changed."""
    text = path.read_text()
    fixed = NUMPY_INCLUDE.sub(lambda _: numpy_include, PYTHON_INCLUDE.sub(lambda _: python_include, text))
    if fixed == text:
        return False
    path.write_text(fixed)
    return True


def export_files(prefix: Path) -> list[Path]:
    """The export files under ``prefix``, checked to be there and to name a Python include dir."""
    files = sorted(prefix.glob(EXPORT_GLOB))
    if not files:
        raise FixError(f"no {EXPORT_GLOB} under {prefix}: are the ROS 2 message wheels installed there?")
    if not any(PYTHON_INCLUDE.search(path.read_text()) for path in files):
        raise FixError(f"none of the {len(files)} files {prefix}/{EXPORT_GLOB} names a Python include directory: "
                       "the wheels' layout changed, check them by hand")
    return files


def main(argv: list[str] | None = None) -> int:
    """Command line: fix the files under the prefix (default: this interpreter's, the venv)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--prefix", type=Path, default=Path(sys.prefix).resolve(),
                        help="environment prefix (default: %(default)s)")
    args = parser.parse_args(argv)
    try:
        files = export_files(args.prefix)
        python_include, numpy_include = include_dirs()
    except FixError as error:
        print(f"fix_cmake_exports: {error}", file=sys.stderr)
        return 1
    changed = [path for path in files if fix_file(path, python_include, numpy_include)]
    for path in changed:
        print(f"fix_cmake_exports: {path.relative_to(args.prefix)}: include dirs now {python_include}"
              f" and {numpy_include}")
    print(f"fix_cmake_exports: {len(changed)} of {len(files)} exported targets under {args.prefix} changed"
          + ("" if changed else " (all already right)"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
