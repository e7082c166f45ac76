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
Simulation: the closed loop without ROS, the robustness study and the step response.

Modules: ``closed_loop`` (:func:`simulate`, plant and controller in lockstep), ``study``
(the Monte Carlo robustness study; ``spread``, ``study_stats`` and ``study_limits`` are
its parts), ``step_response`` (the large-step response against the thrust limit).

The top room: may import every other room of the core.
"""

from uuv_smc.core.simulation.closed_loop import simulate

__all__ = ['simulate']
