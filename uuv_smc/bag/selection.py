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
Which topic of a bag holds each stream :func:`uuv_smc.bag.reader.read_bag` reads.

A named topic is matched by its exact full name first, then as a suffix
(``odometry/filtered`` matches ``/bluerov2/odometry/filtered``); an unnamed one by the
contract's basename (``/bluerov2/odom`` matches ``odom``), optionally under a namespace.
Several candidates of an accepted type are an error naming them and the flag that picks one.
"""

from uuv_smc.bag.topics import STREAM_TYPES
from uuv_smc.core.errors import BagError


#: Command-line flag naming each stream (for the messages of :func:`pick_topic`).
FLAGS = {'odom': '--odom-topic', 'trajectory': '--trajectory-topic',
         'cmd_wrench': '--wrench-topic', 'thruster_cmd': '--thrust-topic',
         'velocity': '--velocity-topic'}


def _absolute(name):
    return '/' + str(name).strip().strip('/')


def _matches(connections, spec, namespace):
    """
    Return the topic names ``spec`` selects: ``(exact, by_suffix)``.

    ``exact``: the topic whose full name is ``spec`` (a relative ``spec`` also under
    ``namespace``); ``by_suffix``: topics under ``namespace`` whose name ends with the
    components of ``spec`` (a basename for a one-component ``spec``).
    """
    names = sorted({c.topic for c in connections})
    ns = _absolute(namespace) if namespace.strip('/') else ''
    wanted = {_absolute(spec)}
    if ns and not str(spec).startswith('/'):
        wanted.add(ns + _absolute(spec))
    exact = [n for n in names if _absolute(n) in wanted]
    tail = _absolute(spec)
    suffix = [n for n in names if (_absolute(n) == tail or _absolute(n).endswith(tail))
              and (not ns or _absolute(n).startswith(ns + '/'))]
    return exact, suffix


def pick_topic(connections, role, namespace, required, path, spec=None):
    """
    Select the topic of one stream; return ``(name, connections)`` or ``(None, [])``.

    A named topic (``spec``) is matched exactly first, then as a suffix; an unnamed one
    by the contract's basename ``role``. Several candidates of an accepted type are an
    error naming them and the flag that selects one.
    """
    accepted = STREAM_TYPES[role]
    what = ' or '.join(accepted)
    flag = FLAGS.get(role, '--namespace')
    named = spec is not None and str(spec).strip('/ ') != ''
    key = str(spec).strip() if named else role
    exact, suffix = _matches(connections, key, namespace)
    names = exact if named and len(exact) == 1 else suffix
    if not names:
        if required:
            have = ', '.join(sorted({c.topic for c in connections})) or 'none'
            hint = ''
            if role == 'trajectory' and not named:
                hint = (f', or evaluate the state against its first pose held with {flag} '
                        'none')
            raise BagError(f'{path}: no {key!r} topic ({what}) in the bag (topics: {have}); '
                           f'name one with {flag}{hint}')
        return None, []
    if len(names) > 1:
        typed = [n for n in names
                 if all(c.msgtype in accepted for c in connections if c.topic == n)]
        if len(typed) > 1:
            raise BagError(f'{path}: several topics match {key!r}: {", ".join(typed)}; name '
                           f'one with {flag} (e.g. {flag} {typed[0]})'
                           + (' or select a vehicle with --namespace'
                              if flag != '--namespace' else ''))
        names = typed or names[:1]
    found = [c for c in connections if c.topic == names[0]]
    types = sorted({c.msgtype for c in found})
    wrong = [t for t in types if t not in accepted]
    if wrong or len(types) > 1:
        raise BagError(f'{path}: topic {names[0]!r} has type {", ".join(types)}, expected '
                       f'{what}')
    return names[0], found
