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

"""
BlueROV2 Heavy losing one thruster mid-helix: tracking error before and after.

The ROS-free closed loop of ``test/test_thruster_failure.py`` ([VB] plant, [WU] nominal
model, the shipped smc gains, analytic helix, 50 Hz): the controller allocates its own
thrusts; thruster ``i`` fails at 20 s. Printed per failed thruster, in calm water and in
the 0.3 m/s current of the robustness scenario: position error RMS from 5 s to the
failure, after it, the largest error after it, with reallocation over the other seven
(``thrusters.disabled``) and with an allocator unaware of the failure.

Usage: ``.venv/bin/python bench/bench_thruster_failure.py``.
"""

import sys

import benchlib  # noqa: F401  (puts test/ on sys.path)
from test_thruster_failure import _helix_with_failure  # noqa: I100
from uuv_smc.core.simulation import closed_loop as cl


def main():
    print('thruster failure at 20 s of a 40 s helix: position error (mm) RMS before / '
          'RMS after / max after')
    for label, current in (('calm water', None), ('0.3 m/s current', cl.ROBUSTNESS_CURRENT)):
        print(f'  {label}')
        for failed in range(8):
            row = []
            for reallocate in (True, False):
                before, after, peak = _helix_with_failure([failed], reallocate,
                                                          current=current, seed=4)
                row.append(f'{before * 1e3:6.2f} / {after * 1e3:6.2f} / {peak * 1e3:6.2f}')
            print(f'    t{failed + 1}: reallocated {row[0]}   unaware {row[1]}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
