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
Bag I/O without rclpy: rosbag2 reading and writing with the ``rosbags`` library.

:mod:`~uuv_smc.bag.topics` (the contract's topics and the Jazzy type store),
:mod:`~uuv_smc.bag.writer` (:class:`~uuv_smc.bag.writer.BagWriter`),
:mod:`~uuv_smc.bag.reader` (:func:`~uuv_smc.bag.reader.read_bag`, with its topic
selection in :mod:`~uuv_smc.bag.selection` and its CDR decoders in
:mod:`~uuv_smc.bag.cdr`) and :mod:`~uuv_smc.bag.messages` (message factories for tests,
benchmarks and the demo). Layering: ``core`` <- ``bag`` <- ``nodes`` <- ``tools``; this
package imports only ``uuv_smc.core`` (and :mod:`uuv_smc.progress`).
"""
