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
Control: the sliding-mode and PID laws, their gains, tracking errors, the bounded approach.

Modules: ``laws`` (the controllers, :func:`make_controller`), ``gains`` (the gain
schemas and their validation), ``tracking`` (the body-frame tracking errors),
``approach`` (the bounded reference velocity), ``builder`` (a controller from its
parameter file and vehicle, :func:`build_controller`). The package re-exports the names
the control module had before the rooms (so ``uuv_smc.core.control.make_controller`` and
the others keep working) and the builder's entry points.

May import ``errors``, ``config``, ``geometry``, ``smoothing``, ``model`` and
``trajectory``; never ``evaluation``, ``identification`` or ``simulation``.
"""

from uuv_smc.core.control.builder import build_controller
from uuv_smc.core.control.builder import load_controller_config
from uuv_smc.core.control.laws import Controller
from uuv_smc.core.control.laws import CONTROLLER_TYPES
from uuv_smc.core.control.laws import ControlOutput
from uuv_smc.core.control.laws import default_gains
from uuv_smc.core.control.laws import GAIN_SCHEMAS
from uuv_smc.core.control.laws import GainSpec
from uuv_smc.core.control.laws import make_controller
from uuv_smc.core.control.laws import PidController
from uuv_smc.core.control.laws import SlidingModeController
from uuv_smc.core.control.laws import validate_gains

__all__ = ['GainSpec', 'GAIN_SCHEMAS', 'CONTROLLER_TYPES', 'ControlOutput', 'Controller',
           'SlidingModeController', 'PidController', 'default_gains', 'validate_gains',
           'make_controller', 'build_controller', 'load_controller_config']
