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
Geometry: quaternions and rotations, the ROS ENU/FLU <-> NED/FRD frame changes, states.

Modules: ``rotations`` (quaternion algebra on single vectors), ``rotations_batch`` (its
batched ``*_many`` forms), ``frames`` (the frame conventions at the ROS boundary),
``state`` (:class:`DesiredState`, the reference the controllers track).

May import only ``errors`` and ``config`` (the base of the core).
"""

from uuv_smc.core.geometry.state import DesiredState

__all__ = ['DesiredState']
