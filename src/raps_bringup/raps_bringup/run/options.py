"""What `raps run` was asked for, as one frozen value: built once from the command line
(:func:`raps_bringup.cli.run_cmd.options_from`) and passed down to both engines, the graph's
orchestrator, the live fleet and the service vehicles' runs. Each field's default is the command
line's, so a caller (``raps bench``, a test) names only what differs.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

DEFAULT_MISSION = "work_cycle_40min"
DEFAULT_VEHICLE = "apla100e"


@dataclass(frozen=True)
class RunOptions:
    engine: str = "graph"
    mission: str = DEFAULT_MISSION
    gradient_permille: float | None = None
    step_s: float | None = None
    out: str | None = None
    namespace: str | None = None
    vehicles: int = 1
    realtime: bool = False
    reliable: bool = False
    cpus: frozenset[int] | None = None
    composed: str | None = None
    live: bool = False
    rate: float | None = None
    fleet: str | None = None
    vda5050: str | None = None
    # --fleet-token-file: the live run's fleet token, its first line (raps_bringup.graph.fleet_token)
    fleet_token_file: str | None = None
    json: bool = False
    # --set SECTION.FIELD=VALUE, in the order given (a later one wins)
    set: tuple[str, ...] = ()
    initial_soc: float | None = None
    vehicle: str = DEFAULT_VEHICLE
    config: str | None = None
    # None: ROS_DOMAIN_ID, else 0; -1: the lowest free one (raps_bringup.dds.domain_lease)
    domain_id: int | None = None
    # a service vehicle: add the Table 3-1 pack study to its report
    packs: bool = False
    # the bag's MCAP chunk compression (raps_bag.bag_writer.COMPRESSIONS)
    bag_compression: str = "zstd"
    # --no-plots: the report without its PNG plots (raps analyze --plots makes them later from the bag)
    plots: bool = True

    @property
    def namespaces(self) -> tuple[str, ...]:
        """``--namespace`` and ``--vehicles`` as absolute namespaces ("" = the root namespace)."""
        base = "" if not self.namespace else "/" + self.namespace.strip("/")
        if self.vehicles == 1:
            return (base,)
        return tuple(f"{base}/vehicle_{i}" for i in range(1, self.vehicles + 1))

    def given(self, defaults: Mapping[str, Any]) -> list[str]:
        """The names of ``defaults`` whose value here differs from the one given there."""
        return [name for name, unset in defaults.items() if self.__dict__[name] != unset]
