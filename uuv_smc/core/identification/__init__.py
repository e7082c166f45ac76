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
Identification of a vehicle model from a recorded run, its honesty checks and its files.

Modules: ``fit`` (:func:`identify`, the entry point), ``signals`` (resampling, smoothing,
the applied wrench), ``model`` (the batched model terms and their simulation), ``lsq``
(the weighted least squares and its standard errors), ``checks`` (the honesty rules),
``result`` (the parameter names, :class:`IdentificationResult`) and ``files`` (the
identified vehicle file and its bounds).

May import every room below it (``errors`` ... ``evaluation``); never ``simulation``.
"""

from uuv_smc.core.identification.fit import identify
from uuv_smc.core.identification.result import DOFS
from uuv_smc.core.identification.result import FIXABLE_NAMES
from uuv_smc.core.identification.result import IdentificationError
from uuv_smc.core.identification.result import IdentificationResult
from uuv_smc.core.identification.result import PARAMETER_NAMES
from uuv_smc.core.identification.signals import applied_wrench

__all__ = ['identify', 'IdentificationResult', 'IdentificationError', 'DOFS',
           'PARAMETER_NAMES', 'FIXABLE_NAMES', 'applied_wrench']
