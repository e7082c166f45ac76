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
Evaluation: everything ``evaluate_bag`` computes, as pure functions of NED/FRD arrays.

A bag is converted once (``tools/bag_input.py``); then, in order: ``recorded``
(:class:`RecordedRun` in, :class:`BagEvaluation` out), ``answered`` (the odometry the
controller answered, the commands that answered it), ``reference`` (the reference sampled at
the odometry stamps), ``metrics`` (errors, settling, chattering, saturation), ``replay``
(the shadow replay of a params file's controller), ``replay_checks`` (its warnings) and
``evaluate`` (:func:`evaluate_run`, the whole evaluation).

May import ``errors``, ``config``, ``geometry``, ``smoothing``, ``model``, ``trajectory`` and
``control``; never ``identification`` or ``simulation``.
"""

from uuv_smc.core.evaluation.metrics import tracking_metrics
from uuv_smc.core.evaluation.metrics import wrench_metrics

__all__ = ['tracking_metrics', 'wrench_metrics']
