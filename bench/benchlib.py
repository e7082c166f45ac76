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
Helpers shared by the DDS benchmarks: a private ROS domain and a loopback environment.

Benchmarks reserve their domain id through the tests' lock files (``test/conftest.py``),
so a benchmark never shares a domain with a test run or another benchmark on the machine.
"""

import os
import signal
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                                'test'))

from conftest import reserve_domain_id  # noqa: E402,I100


def bench_env(domain):
    """Return an environment for ROS processes: loopback discovery on ``domain``."""
    env = dict(os.environ)
    env['ROS_DOMAIN_ID'] = str(domain)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env.setdefault('ROS_LOG_DIR', tempfile.mkdtemp(prefix='uuv_smc_bench_log_'))
    return env


def run_on_domain(run, args):
    """Call ``run(args)`` on ``args.domain``, reserving a free domain id when it is None."""
    if args.domain is not None:
        return run(args)
    with reserve_domain_id() as domain:
        args.domain = domain
        return run(args)


def stop_processes(procs, timeout=10.0):
    """SIGINT every process, wait up to ``timeout`` s each, SIGKILL those still running."""
    for proc in procs:
        proc.send_signal(signal.SIGINT)
    for proc in procs:
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
