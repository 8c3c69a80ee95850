"""Parameter writes over a slow link: a PARAM_VALUE that answers an earlier, resent read is
not taken for the write's echo."""

from __future__ import annotations

import pytest

from coopnav_mav.mavlink import MavlinkLink
from coopnav_mav.mavlink.flavour import PX4
from coopnav_mav.mavlink.mission_protocol import MissionClient
from mock_vehicles import Faults, Fleet, free_udp_port_block

pytestmark = pytest.mark.integration
SPEEDUP = 20.0


@pytest.mark.timeout(60)
def test_a_write_after_a_resent_read_waits_for_its_own_echo():
    client_timeout_s = 0.5
    # each way 0.4 s of wall time: every read is answered only after it was sent again, so
    # the second answer (the old value) comes while the write waits for its echo
    latency_s = 0.4 * SPEEDUP
    with (
        Fleet(
            count=1,
            speedup=SPEEDUP,
            base_port=free_udp_port_block(1),
            faults=Faults(latency_s=latency_s),
        ) as fleet,
        MavlinkLink(fleet.client_urls[0], time_scale=SPEEDUP) as link,
    ):
        assert link.wait_vehicles(1, 20.0) == [1]
        client = MissionClient(link, 1, timeout_s=client_timeout_s)
        wanted = [("NAV_DLL_ACT", 3.0, 6), ("COM_DL_LOSS_T", 14.0, 2)]  # INT32 params
        before = client.write_params(wanted, PX4.bytewise_params)
        assert before == {"NAV_DLL_ACT": 0.0, "COM_DL_LOSS_T": 10.0}
        mock = fleet.vehicles[0]
        assert (mock.params.get("gcs_action"), mock.params.get("gcs_timeout")) == (3, 14)
