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
A plain (non-editable) ``pip install`` ships config/ and the package finds it there.

Builds the package from a copy of the sources into a temporary ``--target`` directory (about
10 s: pip builds a wheel) and imports it from there, in a fresh interpreter whose working
directory is outside the checkout, so neither the source ``config/`` nor the editable install
can be what is found.
"""

import json
import os
from pathlib import Path
import shutil
import subprocess
import sys

import pytest

REPO = Path(__file__).resolve().parents[1]
SKIP_DIRS = {'.git', '.venv', 'build', 'install', 'log', 'runs', 'test', 'bench',
             '__pycache__', '.pytest_cache', '.ruff_cache'}

PROBE = r"""
import json, sys
import numpy as np
from inverse_dynamics_learner import learner_setup, resources
from inverse_dynamics_learner.learner_config import LEARNER_SCHEMA
import sim_node.replay
prior = learner_setup.urdf_prior(LEARNER_SCHEMA.defaults(), learner_setup.SOURCE_APRIORI_URDF)
x = np.linspace(-1.0, 1.0, 18).reshape(1, 18)
print(json.dumps({
    'module': resources.__file__,
    'replay': sim_node.replay.__file__,
    'files': {n: str(resources.config_file(n)) for n in resources.CONFIG_FILES},
    'apriori': str(learner_setup.SOURCE_APRIORI_URDF),
    'prior': prior(x).tolist(),
}))
"""


def _copy_sources(dst: Path) -> None:
    def ignore(folder, names):
        return [n for n in names if n in SKIP_DIRS or n.endswith('.egg-info')]

    shutil.copytree(REPO, dst, ignore=ignore)


@pytest.fixture(scope='module')
def target(tmp_path_factory):
    """``pip install --no-deps --target T`` of a copy of the sources; returns T."""
    root = tmp_path_factory.mktemp('pip')
    src, tgt = root / 'src', root / 'target'
    _copy_sources(src)
    cmd = [sys.executable, '-m', 'pip', 'install', '-q', '--no-deps', '--target', str(tgt),
           str(src)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300, cwd=root)
    if proc.returncode != 0:
        text = proc.stdout + proc.stderr
        if 'No matching distribution found' in text or 'Could not find a version' in text:
            pytest.skip('pip cannot get the build backend (setuptools/wheel) here: '
                        + text.strip().splitlines()[-1])
        pytest.fail(f'pip install --target failed:\n{text}')
    return tgt


def test_installed_package_finds_its_shipped_config(target, tmp_path):
    env = dict(os.environ, PYTHONPATH=str(target))
    proc = subprocess.run([sys.executable, '-c', PROBE], capture_output=True, text=True,
                          env=env, cwd=tmp_path, timeout=120)
    assert proc.returncode == 0, proc.stderr
    got = json.loads(proc.stdout)
    package = target / 'inverse_dynamics_learner'
    assert Path(got['module']).parent == package  # the installed copy, not the checkout
    assert Path(got['replay']).is_relative_to(target)
    for name, path in got['files'].items():
        assert Path(path) == package / 'config' / name
        assert Path(path).read_bytes() == (REPO / 'config' / name).read_bytes()
    assert Path(got['apriori']) == package / 'config' / 'puma560_apriori.urdf'
    # the same prior as from the source checkout's URDF
    from inverse_dynamics_learner import learner_setup
    from inverse_dynamics_learner.learner_config import LEARNER_SCHEMA
    import numpy as np

    params = LEARNER_SCHEMA.defaults()
    here = learner_setup.urdf_prior(params, REPO / 'config' / 'puma560_apriori.urdf')
    x = np.linspace(-1.0, 1.0, 18).reshape(1, 18)
    assert np.allclose(got['prior'], here(x), rtol=0, atol=1e-12)


def test_missing_config_file_names_the_places_looked(tmp_path):
    from inverse_dynamics_learner import resources

    with pytest.raises(FileNotFoundError, match='looked in: .*config'):
        resources.config_file('no_such_robot.urdf')
    with pytest.raises(ValueError, match='bare file name'):
        resources.config_file('../config/puma560.urdf')
    assert resources.config_file('puma560.urdf').read_bytes() == \
        (REPO / 'config' / 'puma560.urdf').read_bytes()


def test_cli_config_resolves_bare_shipped_names(tmp_path, monkeypatch):
    """``--config ideal.yaml`` finds the shipped file from any directory; a local file wins."""
    from inverse_dynamics_learner.params import ConfigError, load_config
    from sim_node.cli import load_run_config
    from sim_node.scenario import SCHEMAS

    monkeypatch.chdir(tmp_path)
    shipped = load_config(REPO / 'config' / 'ideal.yaml', SCHEMAS)
    assert load_run_config('ideal.yaml', []) == shipped
    assert shipped != load_config(None, SCHEMAS)  # the ideal preset differs from the defaults
    (tmp_path / 'ideal.yaml').write_text('invdyn:\n  ros__parameters:\n    duration: 3.0\n')
    local = load_run_config('ideal.yaml', [])  # a file of that name here is the user's own
    assert local['invdyn']['duration'] == 3.0
    assert local['puma_sim'] == load_config(None, SCHEMAS)['puma_sim']
    with pytest.raises(ConfigError, match='no_such.yaml'):
        load_run_config('no_such.yaml', [])
    with pytest.raises(ConfigError, match='sub/ideal.yaml'):
        load_run_config('sub/ideal.yaml', [])  # a path with a directory is never redirected
