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
A node's parameter declarations, read without creating the node; its ``--help`` text.

:func:`declarations` runs the node class's own constructor on a stand-in that records
each ``declare_parameter`` (name, default, descriptor) instead of creating an rcl node,
and stops at :func:`uuv_smc.nodes.common.add_parameter_callbacks`, which every node calls
after its last declaration. So ``--help`` and ``scripts/param_table.py`` (the README's
parameter reference) list exactly what the node declares: there is no second list. No
ROS context, DDS participant, log file or bag is created; the defaults are the node's
(``vehicle.*`` of the controller: from its default ``vehicle_config``).
"""

import textwrap

from rcl_interfaces.msg import ParameterType
from rclpy.node import Node
from rclpy.parameter import Parameter

#: Parameters every rclpy node declares itself (not part of a node's own table).
RCLPY_PARAMETERS = ('use_sim_time', 'start_type_description_service')

_TYPE_NAMES = {
    ParameterType.PARAMETER_BOOL: 'bool',
    ParameterType.PARAMETER_INTEGER: 'integer',
    ParameterType.PARAMETER_DOUBLE: 'double',
    ParameterType.PARAMETER_STRING: 'string',
    ParameterType.PARAMETER_BYTE_ARRAY: 'byte[]',
    ParameterType.PARAMETER_BOOL_ARRAY: 'bool[]',
    ParameterType.PARAMETER_INTEGER_ARRAY: 'integer[]',
    ParameterType.PARAMETER_DOUBLE_ARRAY: 'double[]',
    ParameterType.PARAMETER_STRING_ARRAY: 'string[]',
}


class Declaration:
    """One declared parameter: ``name``, ``parameter`` (its default) and ``descriptor``."""

    __slots__ = ('name', 'parameter', 'descriptor')

    def __init__(self, name, parameter, descriptor):
        self.name = name
        self.parameter = parameter
        self.descriptor = descriptor

    @property
    def value(self):
        """Return the default; None for a parameter declared without one."""
        return self.parameter.value

    @property
    def type_name(self):
        """Return the type: ``'double'``, ``'string[]'``, ... or ``'dynamic'`` (any)."""
        if self.descriptor.dynamic_typing:
            return 'dynamic'
        kind = self.descriptor.type or self.parameter.type_.value
        return _TYPE_NAMES.get(kind, 'not set')

    @property
    def range_text(self):
        """Return the inclusive range of a ranged number (``'[a, b]'``), else ``''``."""
        if self.descriptor.floating_point_range:
            r = self.descriptor.floating_point_range[0]
            return f'[{r.from_value:g}, {r.to_value:g}]'
        if self.descriptor.integer_range:
            r = self.descriptor.integer_range[0]
            return f'[{r.from_value}, {r.to_value}]'
        return ''


class _DeclarationsDone(Exception):
    """Raised by the stand-in at ``add_parameter_callbacks``: the declarations are read."""


class _Recorder(Node):
    """Stand-in base of a node class: records declarations, creates nothing."""

    def __init__(self, *args, **kwargs):   # noqa: D107 - no rcl node, on purpose
        self._recorded = {}
        self._parameter_overrides = {}

    def declare_parameter(self, name, value=None, descriptor=None, ignore_override=False):
        param = Parameter(name, value=value)
        self._recorded[name] = Declaration(name, param, descriptor)
        return param

    def get_parameter(self, name):
        return self._recorded[name].parameter

    def has_parameter(self, name):
        return name in self._recorded

    def resolve_topic_name(self, topic, *, only_expand=False):
        return topic

    def add_on_set_parameters_callback(self, callback):
        raise _DeclarationsDone()

    def _not_during_declarations(self, *args, **kwargs):
        raise RuntimeError('the node created an endpoint, timer or logger before '
                           'common.add_parameter_callbacks: declare every parameter first')

    create_publisher = create_subscription = create_service = create_client = \
        create_timer = get_logger = get_clock = _not_during_declarations


def declarations(node_class):
    """
    Return the parameters ``node_class`` declares, in declaration order.

    Parameters
    ----------
    node_class : type
        A node class of this package (its constructor declares every parameter, then
        calls :func:`uuv_smc.nodes.common.add_parameter_callbacks`).

    Returns
    -------
    list of Declaration
        Name, default and descriptor of each (rclpy's own ``use_sim_time`` left out).

    """
    stand_in = type(node_class.__name__, (node_class, _Recorder), {})
    node = stand_in.__new__(stand_in)
    try:
        node.__init__()
    except _DeclarationsDone:
        return list(node._recorded.values())
    raise RuntimeError(f'{node_class.__name__} never calls common.add_parameter_callbacks')


def _default_text(decl):
    value = decl.value
    if value is None:
        return 'none'
    if isinstance(value, str):
        return repr(value)
    if isinstance(value, (list, tuple)) or hasattr(value, 'tolist'):
        items = list(value)
        if items and all(isinstance(v, str) for v in items):
            return '[' + ', '.join(items) + ']'
        if len(items) > 6:
            return f'{len(items)} values'
        return '[' + ', '.join(f'{v:g}' if isinstance(v, float) else str(v)
                               for v in items) + ']'
    return f'{value:g}' if isinstance(value, float) else str(value)


def node_usage(node_class, executable, width=99):
    """
    Return the ``--help`` text of a node: usage line, what it is, every parameter.

    Parameters
    ----------
    node_class : type
        The node class.
    executable : str
        The executable's name (``smc_controller``).
    width : int
        Line width of the wrapped descriptions.

    Returns
    -------
    str
        The text, ending with a newline.

    """
    doc = (node_class.__doc__ or '').strip().split('\n\n')[0]
    lines = [f'usage: ros2 run uuv_smc {executable} [--ros-args ...]',
             f'       {executable} [--ros-args ...]   (the console script of a virtual '
             'environment)']
    lines += [f'       {extra}' for extra in getattr(node_class, 'EXTRA_USAGE', ())]
    lines += ['', ' '.join(doc.split()), '',
              'ROS arguments: --ros-args -p NAME:=VALUE --params-file FILE.yaml '
              '-r FROM:=TO -r __ns:=/NS', '',
              'parameters (NAME: type = default [range]; read-only ones are set at start '
              'only),', "and rclpy's use_sim_time: bool = False:"]
    indent = ' ' * 6
    for decl in declarations(node_class):
        desc = decl.descriptor
        head = f'  {decl.name}: {decl.type_name} = {_default_text(decl)}'
        if decl.range_text:
            head += f' {decl.range_text}'
        if desc.read_only:
            head += ' (read-only)'
        lines += textwrap.wrap(head, width=width, subsequent_indent=indent,
                               break_on_hyphens=False, break_long_words=False)
        text = desc.description
        if desc.additional_constraints:
            text += f' [{desc.additional_constraints}]'
        lines += textwrap.wrap(text, width=width, initial_indent=indent,
                               subsequent_indent=indent, break_on_hyphens=False,
                               break_long_words=False)
    return '\n'.join(lines) + '\n'


def wants_help(argv):
    """Return True if ``-h`` or ``--help`` comes before any ``--ros-args`` in ``argv``."""
    for arg in argv:
        if arg == '--ros-args':
            return False
        if arg in ('-h', '--help'):
            return True
    return False
