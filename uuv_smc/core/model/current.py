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
Ocean current: a constant mean plus a first-order Gauss-Markov perturbation.

The current is a world-frame (NED) water velocity ``V_c`` that enters the vehicle
model through the relative velocity ``nu_r = nu - [R(q)^T V_c; 0]`` (Fossen 2021, §8.3).
Each component follows ``b_dot = -b / T_c + w`` with white noise ``w`` scaled so that the
stationary standard deviation is ``sigma``; :meth:`OceanCurrent.step` uses the exact
discretisation ``b_{k+1} = phi b_k + sigma sqrt(1 - phi^2) n_k``, ``phi = exp(-dt/T_c)``,
``n_k ~ N(0, 1)``, so the statistics do not depend on the step size.
"""

import math

import numpy as np

from uuv_smc.core.errors import UuvSmcError

__all__ = ['OceanCurrent']


class CurrentConfigError(UuvSmcError):
    """An ocean-current parameter is invalid."""


def _vec3(value, what):
    try:
        arr = np.array(value, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise CurrentConfigError(f'current {what}: expected 3 numbers') from exc
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise CurrentConfigError(f'current {what}: expected 3 finite numbers, got {value!r}')
    return arr


class OceanCurrent:
    """
    World-frame current velocity: constant mean plus first-order Gauss-Markov.

    Parameters
    ----------
    mean : array_like, shape (3,)
        Mean current in the world NED frame (m/s).
    sigma : array_like, shape (3,) or float
        Stationary standard deviation of the perturbation per axis (m/s, >= 0).
    time_constant : float
        Correlation time ``T_c`` (s, > 0 when any sigma is non-zero).
    seed : int or None
        Seed of the private ``numpy.random.Generator``; a fixed seed makes the
        sequence reproducible. The perturbation starts at zero.

    Attributes
    ----------
    velocity : ndarray, shape (3,)
        Current velocity now (m/s, world NED).
    t : float
        Time advanced so far (s).

    """

    def __init__(self, mean=(0.0, 0.0, 0.0), sigma=(0.0, 0.0, 0.0), time_constant=10.0,
                 seed=None):
        self.mean = _vec3(mean, 'mean')
        if np.ndim(sigma) == 0:
            sigma = (sigma, sigma, sigma)
        self.sigma = _vec3(sigma, 'sigma')
        if np.any(self.sigma < 0.0):
            raise CurrentConfigError(f'current sigma: must be >= 0, got {self.sigma.tolist()}')
        try:
            tc = float(time_constant)
        except (TypeError, ValueError) as exc:
            raise CurrentConfigError('current time_constant: expected a number') from exc
        if not math.isfinite(tc) or tc <= 0.0:
            raise CurrentConfigError(f'current time_constant: must be > 0, got {time_constant}')
        self.time_constant = tc
        self.seed = seed
        self.reset(seed)

    @property
    def is_constant(self):
        """Return True when the perturbation is off (all sigmas zero)."""
        return not np.any(self.sigma > 0.0)

    def reset(self, seed=None):
        """Restart at the mean with a new generator seeded by ``seed``."""
        self._rng = np.random.default_rng(seed)
        self._b = np.zeros(3)
        self.t = 0.0
        self.velocity = self.mean.copy()

    def step(self, dt):
        """
        Advance the perturbation by ``dt`` (exact discretisation) and return the velocity.

        Parameters
        ----------
        dt : float
            Time step (s, >= 0).

        Returns
        -------
        ndarray, shape (3,)
            The new current velocity (world NED, m/s); also :attr:`velocity`.

        """
        if dt < 0.0:
            raise CurrentConfigError(f'current step: dt must be >= 0, got {dt}')
        self.t += dt
        if self.is_constant or dt == 0.0:
            return self.velocity
        phi = math.exp(-dt / self.time_constant)
        n = self._rng.standard_normal(3)
        self._b = phi * self._b + self.sigma * math.sqrt(1.0 - phi * phi) * n
        self.velocity = self.mean + self._b
        return self.velocity
