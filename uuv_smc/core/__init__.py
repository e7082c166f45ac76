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
Pure-numpy core of uuv_smc: models, frames, control laws, trajectories, metrics.

Nothing in this sub-package imports rclpy or any ROS message package; the nodes in
:mod:`uuv_smc.nodes` translate messages to the arrays these modules take.

The core is split into rooms, one idea each, that import only down this order
(``test/test_layering.py`` checks it; ``docs/architecture.md`` draws it): ``errors`` <
``config`` < ``geometry`` < ``smoothing`` < ``model`` < ``trajectory`` < ``control`` <
``evaluation`` < ``identification`` < ``simulation``. This ``__init__`` imports nothing.

Conventions used throughout the core (Fossen 2021, *Handbook of Marine Craft
Hydrodynamics and Motion Control*, 2nd ed.):

* world frame {n} is North-East-Down (NED), body frame {b} is Forward-Right-Down (FRD),
  body origin at the centre of gravity unless ``r_g`` says otherwise;
* ``eta = [p; q]`` with ``p`` (m) the position of the body origin in {n} and ``q`` a unit
  quaternion ``[w, x, y, z]`` (scalar first) rotating {b} vectors into {n};
* ``nu = [u, v, w, p, q, r]`` body linear (m/s) and angular (rad/s) velocity;
* ``tau = [X, Y, Z, K, M, N]`` body force (N) and moment (N m).
"""
