# Copyright 2026 Inverse dynamics learner maintainers
#
# Redistribution and use in source and binary forms, with or without
# modification, are permitted provided that the following conditions are met:
#
#    * Redistributions of source code must retain the above copyright
#      notice, this list of conditions and the following disclaimer.
#
#    * Redistributions in binary form must reproduce the above copyright
#      notice, this list of conditions and the following disclaimer in the
#      documentation and/or other materials provided with the distribution.
#
#    * Neither the name of the Inverse dynamics learner maintainers nor the names of its
#      contributors may be used to endorse or promote products derived from
#      this software without specific prior written permission.
#
# THIS SOFTWARE IS PROVIDED BY THE COPYRIGHT HOLDERS AND CONTRIBUTORS "AS IS"
# AND ANY EXPRESS OR IMPLIED WARRANTIES, INCLUDING, BUT NOT LIMITED TO, THE
# IMPLIED WARRANTIES OF MERCHANTABILITY AND FITNESS FOR A PARTICULAR PURPOSE
# ARE DISCLAIMED. IN NO EVENT SHALL THE COPYRIGHT HOLDER OR CONTRIBUTORS BE
# LIABLE FOR ANY DIRECT, INDIRECT, INCIDENTAL, SPECIAL, EXEMPLARY, OR
# CONSEQUENTIAL DAMAGES (INCLUDING, BUT NOT LIMITED TO, PROCUREMENT OF
# SUBSTITUTE GOODS OR SERVICES; LOSS OF USE, DATA, OR PROFITS; OR BUSINESS
# INTERRUPTION) HOWEVER CAUSED AND ON ANY THEORY OF LIABILITY, WHETHER IN
# CONTRACT, STRICT LIABILITY, OR TORT (INCLUDING NEGLIGENCE OR OTHERWISE)
# ARISING IN ANY WAY OUT OF THE USE OF THIS SOFTWARE, EVEN IF ADVISED OF THE
# POSSIBILITY OF SUCH DAMAGE.

"""
Find the files the package ships in ``config/`` (URDFs, the params file) wherever it is installed.

One helper for replay, the learner node's setup and the CLI. Places, in this order:

1. package data: ``inverse_dynamics_learner/config/`` next to the installed modules (a wheel or a
   plain ``pip install .``; ``setup.py`` copies ``config/*.urdf`` and ``config/*.yaml`` there);
2. the source checkout: ``config/`` beside the package directory (``pip install -e .``);
3. the colcon / pip data-files location ``<prefix>/share/inverse_dynamics_learner/config/``
   (``sys.prefix``, and the ament index when ``ament_index_python`` is importable).

Example::

    urdf = config_file('puma560_apriori.urdf')     # pathlib.Path of an existing file
"""

from __future__ import annotations

from importlib import resources as _resources
from pathlib import Path
import sys

PACKAGE = 'inverse_dynamics_learner'
#: The files of ``config/`` that every install ships.
CONFIG_FILES = ('asterisk.yaml', 'ideal.yaml', 'puma560.urdf', 'puma560_apriori.urdf')

_SOURCE_CONFIG = Path(__file__).resolve().parents[1] / 'config'


def _share_dirs() -> list[Path]:
    dirs = [Path(sys.prefix) / 'share' / PACKAGE]
    try:
        from ament_index_python.packages import get_package_share_directory

        dirs.insert(0, Path(get_package_share_directory(PACKAGE)))
    except Exception:  # ament_index absent, or the package is not in the ament index
        pass
    return dirs


def config_candidates(name: str) -> list[Path]:
    """Return the paths where the shipped config file ``name`` may be, in search order."""
    if not name or Path(name).name != name:
        raise ValueError(f'name must be a bare file name such as {CONFIG_FILES[0]!r}, '
                         f'got {name!r}')
    places: list[Path] = []
    try:
        package_dir = _resources.files(PACKAGE)
        if isinstance(package_dir, Path):  # not inside a zip archive
            places.append(package_dir / 'config' / name)
    except (ModuleNotFoundError, TypeError):  # pragma: no cover - package not importable
        pass
    places.append(_SOURCE_CONFIG / name)
    places += [d / 'config' / name for d in _share_dirs()]
    return places


def config_file(name: str) -> Path:
    """
    Return the path of the shipped config file ``name`` (e.g. ``'puma560_apriori.urdf'``).

    Raises FileNotFoundError naming every place looked in when no copy exists.
    """
    places = config_candidates(name)
    for path in places:
        if path.is_file():
            return path
    raise FileNotFoundError(f'config file {name!r} of {PACKAGE} not found; looked in: '
                            + ', '.join(str(p) for p in places))


def resolve_user_path(path: str) -> Path:
    """
    Return ``path`` if it exists, else the shipped config file of that bare name.

    ``invdyn run --config ideal.yaml`` then works from any directory after a plain install. A
    path with a directory part, or a bare name that is neither a file here nor shipped, is
    returned unchanged so that the caller's own "cannot read" error names what the user typed.
    """
    given = Path(path)
    if given.exists() or given.name != str(path):
        return given
    try:
        return config_file(given.name)
    except FileNotFoundError:
        return given


def config_path_or_default(name: str) -> Path:
    """Return :func:`config_file` of ``name``, or its source-checkout path when none exists."""
    try:
        return config_file(name)
    except FileNotFoundError:
        return _SOURCE_CONFIG / name
