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
Navigation: state estimation from the sensors, the vehicle model and the command.

May import ``errors``, ``config``, ``geometry``, ``smoothing``, ``model``, ``trajectory``
and ``control``; never a room above it (``evaluation``, ``identification``,
``simulation``).
"""

from uuv_smc.core.estimation.config import DISTURBANCES
from uuv_smc.core.estimation.config import EstimatorConfig
from uuv_smc.core.estimation.config import EstimatorConfigError
from uuv_smc.core.estimation.config import EstimatorError
from uuv_smc.core.estimation.config import MODEL_ERRORS
from uuv_smc.core.estimation.config import SENSORS
from uuv_smc.core.estimation.config import WRENCH_BIAS_WALK
from uuv_smc.core.estimation.errorstate import KINEMATIC
from uuv_smc.core.estimation.errorstate import MODEL_AIDED
from uuv_smc.core.estimation.estimator import ModelAidedEstimator
from uuv_smc.core.estimation.estimator import NavState

__all__ = ['ModelAidedEstimator', 'NavState', 'EstimatorConfig', 'EstimatorConfigError',
           'MODEL_ERRORS',
           'EstimatorError', 'KINEMATIC', 'MODEL_AIDED', 'DISTURBANCES', 'SENSORS',
           'WRENCH_BIAS_WALK']
