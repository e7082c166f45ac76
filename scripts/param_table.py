#!/usr/bin/env python3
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
Print the parameters of every node as Markdown tables, from the nodes' own descriptors.

Usage: ``.venv/bin/python scripts/param_table.py > /tmp/params.md`` (used for the README's
parameter reference, so the tables always match what the code declares).
"""

import os
import tempfile

os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
os.environ.setdefault('ROS_LOG_DIR', tempfile.mkdtemp(prefix='uuv_smc_params_'))

import rclpy  # noqa: E402
from rclpy.context import Context  # noqa: E402

from uuv_smc.nodes.bag_recorder import BagRecorder  # noqa: E402
from uuv_smc.nodes.plant_simulator import PlantSimulator  # noqa: E402
from uuv_smc.nodes.smc_controller import SmcController  # noqa: E402
from uuv_smc.nodes.trajectory_generator import TrajectoryGenerator  # noqa: E402

SKIP = {'use_sim_time', 'start_type_description_service'}


def _value(param):
    value = param.value
    if isinstance(value, float):
        return f'{value:g}'
    if isinstance(value, (list, tuple)) or hasattr(value, 'tolist'):
        items = list(value)
        if len(items) > 6:
            return f'{len(items)} values'
        return '[' + ', '.join(f'{v:g}' if isinstance(v, float) else str(v)
                               for v in items) + ']'
    return f'`{value}`' if value != '' else '(empty)'


def table(node):
    """Return a Markdown table of the node's declared parameters."""
    lines = ['| parameter | default | description |', '|---|---|---|']
    names = sorted(n for n in node._parameters if n not in SKIP)
    for name in names:
        desc = node.describe_parameters([name])[0]
        text = desc.description.replace('|', '\\|').replace('\n', ' ')
        if desc.read_only:
            text += ' *(read-only)*'
        lines.append(f'| `{name}` | {_value(node.get_parameter(name))} | {text} |')
    return '\n'.join(lines)


def main():
    """Print one table per node."""
    context = Context()
    rclpy.init(context=context, domain_id=230)
    try:
        # Every node with its true defaults; the recorder's default bag folder lands in a
        # temporary working directory.
        os.chdir(tempfile.mkdtemp())
        for cls in (PlantSimulator, SmcController, TrajectoryGenerator, BagRecorder):
            node = cls(context=context)
            print(f'### `{node.get_name()}`\n')
            print(table(node))
            print()
            node.destroy_node()
    finally:
        context.try_shutdown()


if __name__ == '__main__':
    main()
