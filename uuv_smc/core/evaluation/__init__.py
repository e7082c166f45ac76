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
Evaluation: pure tracking metrics of a recorded or simulated run.

Modules: ``metrics`` (errors, settling, chattering, saturation; :func:`tracking_metrics`).

May import ``errors``, ``config``, ``geometry``, ``smoothing``, ``model``, ``trajectory`` and
``control``; never ``identification`` or ``simulation``.
"""

from uuv_smc.core.evaluation.metrics import tracking_metrics
from uuv_smc.core.evaluation.metrics import wrench_metrics

__all__ = ['tracking_metrics', 'wrench_metrics']
