"""The example dispatch policy (raps_fleet.fleet_manager.Dispatcher) fed results by hand."""
from __future__ import annotations

from raps_fleet.fleet_manager import Dispatcher, work_orders
from raps_fleet.tasks import OUTCOME_COMPLETED, OUTCOME_REFUSED, TaskResult


def test_a_refusal_charging_cannot_cure_is_not_offered_to_that_vehicle_again():
    d = Dispatcher(["a", "b"], work_orders([600.0, 300.0], [60.0, 60.0], [0.0, 0.0]))
    d.observe_soc("a", 0.8)
    d.observe_soc("b", 0.8)
    assert d.next_task("a").task_id == "a-w1"
    assert d.next_task("b").task_id == "b-w2"
    d.ended("a", TaskResult("a-w1", OUTCOME_COMPLETED))
    d.ended("b", TaskResult("b-w2", OUTCOME_REFUSED, "step 1 (to w2: drive to 300 m): the leg from 600 m to "
                                                     "300 m runs backwards, and this vehicle cannot reverse"))
    assert d.next_task("b") is None                      # not sent to charge, not offered w2 again
    assert not d.finished
    assert d.next_task("a").task_id == "a-w2"            # another vehicle takes it
    d.ended("a", TaskResult("a-w2", OUTCOME_COMPLETED))
    assert d.finished and d.completed == ["w1", "w2"]


def test_an_energy_refusal_sends_the_vehicle_to_charge_and_gives_it_the_order_again():
    d = Dispatcher(["a"], work_orders([600.0], [60.0], [0.0]))
    d.observe_soc("a", 0.5)
    d.next_task("a")
    d.ended("a", TaskResult("a-w1", OUTCOME_REFUSED, "not enough energy for step 1: needs 3 kWh"))
    assert d.next_task("a").task_id.startswith("a-charge")
    d.ended("a", TaskResult("a-charge-2", OUTCOME_COMPLETED))
    assert d.next_task("a").task_id == "a-w1"


def test_a_vehicle_that_refused_every_order_leaves_the_dispatcher_finished():
    d = Dispatcher(["a"], work_orders([300.0], [60.0], [0.0]))
    d.observe_soc("a", 0.8)
    d.next_task("a")
    d.ended("a", TaskResult("a-w1", OUTCOME_REFUSED, "runs backwards"))
    assert d.next_task("a") is None and d.finished
