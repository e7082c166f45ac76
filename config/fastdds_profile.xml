<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Copyright 2026 The uuv_smc Authors

  Licensed under the Apache License, Version 2.0 (the "License");
  you may not use this file except in compliance with the License.
  You may obtain a copy of the License at

      http://www.apache.org/licenses/LICENSE-2.0

  Unless required by applicable law or agreed to in writing, software
  distributed under the License is distributed on an "AS IS" BASIS,
  WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
  See the License for the specific language governing permissions and
  limitations under the License.

  Fast DDS participant defaults of the uuv_smc nodes (docs/reliability.md, "Restart").
  Loaded by every uuv_smc node started from its console script unless
  FASTRTPS_DEFAULT_PROFILES_FILE or FASTDDS_DEFAULT_PROFILES_FILE is already set; point
  that variable at this file for the other processes of the vehicle too.

  A restarted participant is matched only once it has received the announcement of
  each peer; Fast DDS announces every 3 s by default (lease 20 s), so a restarted
  controller waited up to 3 s for the simulator. Announcing every 0.25 s bounds that
  wait; the lease of 5 s also drops a killed peer after 5 s instead of 20 s.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="uuv_smc_participant" is_default_profile="true">
    <rtps>
      <builtin>
        <discovery_config>
          <leaseDuration><sec>5</sec></leaseDuration>
          <leaseAnnouncement><sec>0</sec><nanosec>250000000</nanosec></leaseAnnouncement>
        </discovery_config>
      </builtin>
    </rtps>
  </participant>
</profiles>
