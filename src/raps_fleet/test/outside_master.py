"""A VDA 5050 master control that nobody in this project wrote: the ``vda5050-sdk`` package's MasterClient
(PyPI, MIT; requirements.txt), used as its README shows it (MasterConfig, OrderBuilder, dispatch with
``require_maps``, wait_for), over a real broker. Shared by test_outside_master.py (stand-in vehicles)
and tests/test_live.py (the live node graph)."""
from __future__ import annotations

import asyncio
from dataclasses import dataclass, field
from typing import Any

import pytest

vda5050_sdk = pytest.importorskip("vda5050", reason="vda5050-sdk is not installed (requirements.txt)")
from vda5050 import Action, BlockingType, MapError, MasterClient, MasterConfig, OrderBuilder  # noqa: E402


@dataclass
class Outcome:
    """What the master saw: the map check's refusal of an order on an unknown map, the vehicle's maps
    before dispatch, the accepted dispatch, the final state of the order, and every error reported."""

    refused_unknown_map: str = ""
    maps: list[tuple[str, str]] = field(default_factory=list)
    accepted: bool = False
    final: Any = None
    errors: list[str] = field(default_factory=list)


def work_order(order_id: str, manufacturer: str, serial: str, map_id: str, x_m: float, duration_s: float) -> Any:
    work = Action(action_id=f"{order_id}-work", action_type="work", blocking_type=BlockingType.HARD,
                  action_parameters=[{"key": "duration", "value": duration_s},
                                     {"key": "equipmentPower", "value": 2000.0}])
    return (OrderBuilder(order_id=order_id, manufacturer=manufacturer, serial_number=serial)
            .add_node("start", x=0.0, y=0.0, map_id=map_id)
            .add_edge("start", "station")
            .add_node("station", x=x_m, y=0.0, map_id=map_id, actions=[work])
            .build())


async def _run(url: str, manufacturer: str, serial: str, x_m: float, duration_s: float, timeout_s: float) -> Outcome:
    outcome = Outcome()
    target = f"{manufacturer}/{serial}"
    # validate_messages: the SDK checks every state against its own copy of the official schemas.
    async with MasterClient(MasterConfig(broker_url=url, validate_messages=True)) as master:
        master.on_error(lambda e: outcome.errors.append(f"{e.error_type}: {e.error}"))
        assert await master.wait_for(target, lambda s: s.state is not None, timeout=timeout_s), "no state"
        try:
            await master.dispatch(work_order("elsewhere", manufacturer, serial, "no-such-map", x_m, duration_s),
                                  target, require_maps=True)
        except MapError as err:
            outcome.refused_unknown_map = str(err)
        session = await master.session(target)
        outcome.maps = [(m.map_id, str(getattr(m.map_status, "value", m.map_status))) for m in session.state.maps or []]
        order = work_order("sdk-1", manufacturer, serial, outcome.maps[0][0], x_m, duration_s)
        outcome.accepted = (await master.dispatch(order, target, require_maps=True)).accepted

        def finished(s: Any) -> bool:
            st = s.state
            return (st is not None and st.order_id == "sdk-1" and not st.node_states and st.last_node_id == "station"
                    and any(a.action_id == "sdk-1-work" and str(getattr(a.action_status, "value", a.action_status))
                            == "FINISHED" for a in st.action_states))

        await master.wait_for(target, finished, timeout=timeout_s)
        outcome.final = (await master.session(target)).state
    return outcome


def dispatch_and_finish(url: str, serial: str, *, manufacturer: str = "RAPS", x_m: float = 30.0,
                        duration_s: float = 5.0, timeout_s: float = 60.0) -> Outcome:
    """The master's session with one vehicle: wait for its state, refuse an order on a map it does not
    have, check its maps, dispatch a drive with a work action on its map and wait until it is done."""
    return asyncio.run(_run(url, manufacturer, serial, x_m, duration_s, timeout_s))
