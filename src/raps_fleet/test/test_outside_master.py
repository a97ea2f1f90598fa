"""An outside VDA 5050 master (vda5050-sdk's MasterClient, outside_master.py) against this project's
VDA 5050 vehicle side (Vda5050Agent + MqttBridge on a stand-in vehicle, raps_fleet.standin_vda5050) over a
real mosquitto: it checks the vehicle's maps before dispatch (VDA 5050 §6.7.1), sends an order and sees
it finished. The same master against the live node graph: tests/test_live.py."""
from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

# The helper beside this file (not a package: loaded by path, as tests/test_live.py loads it).
_spec = importlib.util.spec_from_file_location("raps_fleet_outside_master", Path(__file__).with_name("outside_master.py"))
outside_master = importlib.util.module_from_spec(_spec)
sys.modules[_spec.name] = outside_master          # dataclasses look their module up there
_spec.loader.exec_module(outside_master)
dispatch_and_finish = outside_master.dispatch_and_finish


def test_an_outside_master_checks_maps_dispatches_and_sees_the_order_finished(mosquitto):
    url = f"mqtt://127.0.0.1:{mosquitto}"
    vehicle = subprocess.Popen([sys.executable, "-m", "raps_fleet.standin_vda5050", "--broker", url,
                                "--serial", "apla-7", "--rate", "50"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True)
    try:
        assert vehicle.stdout.readline().strip() == "ONLINE apla-7", vehicle.stderr.read()[-2000:]
        outcome = dispatch_and_finish(url, "apla-7", timeout_s=30.0)
    finally:
        vehicle.terminate()
        vehicle.wait(timeout=10)
    assert "no-such-map" in outcome.refused_unknown_map        # the SDK's own map check, nothing published
    assert outcome.maps == [("site", "ENABLED")]
    assert outcome.accepted and outcome.final is not None and outcome.final.order_id == "sdk-1", outcome.final
    assert outcome.final.last_node_id == "station" and not outcome.final.node_states and not outcome.final.driving
    assert outcome.errors == []                                 # every state passed the SDK's schema check
