# Copyright 2026 The uuv_smc Authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""``colcon build`` produces the ament layout the contract names, and it works from there."""

import os
from pathlib import Path
import shutil
import subprocess
import sys

ROOT = Path(__file__).resolve().parent.parent
EXECUTABLES = ('plant_simulator', 'smc_controller', 'trajectory_generator', 'bag_recorder',
               'evaluate_bag')


def _colcon():
    found = Path(sys.executable).with_name('colcon')
    assert found.exists(), f'colcon is not installed next to {sys.executable}'
    return str(found)


def test_colcon_build_layout(tmp_path):
    # Build from a copy so the test never writes build products into the checkout.
    src = tmp_path / 'src' / 'uuv_smc'
    shutil.copytree(ROOT, src, ignore=shutil.ignore_patterns(
        '.venv', '.git', 'build', 'install', 'log', 'output', '*.egg-info', '__pycache__'))
    run = subprocess.run(
        [_colcon(), '--log-base', str(tmp_path / 'log'), 'build',
         '--base-paths', str(tmp_path / 'src'), '--build-base', str(tmp_path / 'build'),
         '--install-base', str(tmp_path / 'install'), '--event-handlers', 'console_direct-'],
        cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stdout + run.stderr
    prefix = tmp_path / 'install' / 'uuv_smc'
    for exe in EXECUTABLES:
        assert os.access(prefix / 'lib' / 'uuv_smc' / exe, os.X_OK), exe
    assert (prefix / 'share' / 'uuv_smc' / 'package.xml').is_file()
    assert (prefix / 'share' / 'ament_index' / 'resource_index' / 'packages' / 'uuv_smc').is_file()
    shipped = sorted(p.name for p in (ROOT / 'config').glob('*.yaml'))
    installed = sorted(p.name for p in (prefix / 'share' / 'uuv_smc' / 'config').glob('*.yaml'))
    assert shipped, 'no config files in the source tree'
    assert installed == shipped

    # The installed package finds its configuration through the ament index.
    site = next((prefix / 'lib').glob('python3*/site-packages'))
    assert not (site / 'test').exists(), 'tests must not be installed as a package'
    env = dict(os.environ, AMENT_PREFIX_PATH=str(prefix), PYTHONPATH=str(site))
    probe = subprocess.run(
        [sys.executable, '-c', 'import uuv_smc, uuv_smc.core.config as c; '
         'print(uuv_smc.__file__); print(c.config_dir())'],
        cwd=tmp_path, env=env, capture_output=True, text=True, check=True)
    module_file, folder = probe.stdout.split()
    assert Path(module_file).is_relative_to(site)
    assert Path(folder) == prefix / 'share' / 'uuv_smc' / 'config'
