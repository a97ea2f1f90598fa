"""What a run simulates, from the command line: the configuration with every override, the mission, the step.

One code path for both engines (and ``raps bench``), so a graph run and an in-process run of the same
command line simulate the same thing. The mission comes from :func:`raps_controller.mission_file.resolve`
(found, read, bounded, built with its track, checked, on the run's gradient). The configuration is
loaded with, lowest first: the mission's own ``overrides`` (a scenario's parameters), its track
(``track.*``: the gradient and, with a track file, the gradient profile along the chainage), then
``--set`` and ``--initial-soc`` (:mod:`raps_bringup.run.overrides`), all validated together as one
file would be.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from raps_bringup.run import overrides
from raps_bringup.run.run_config import Config, load_config
from raps_controller import mission_file
from raps_controller.mission import Mission, check_step
from raps_core.parameters import COMMAND_LINE, check_step_s
from raps_core.share import vehicle_config
from raps_bringup.run.options import RunOptions


@dataclass(frozen=True)
class RunInputs:
    config: Config                     # with the mission's, the track's and the command line's values
    config_path: Path
    resolved: mission_file.ResolvedMission
    mission: Mission                   # with the run's gradient
    step_s: float


def load(config: str | Path | None, mission: str | None, *, gradient_permille: float | None = None,
         step_s: float | None = None, cli: Mapping[str, Mapping[str, Any]] | None = None,
         cli_origins: Mapping[tuple[str, str], str] | None = None) -> RunInputs:
    """Resolve and validate a run's inputs; ValueError naming the culprit and where its value came from
    (the file, the mission, ``cli_origins``' entry for a value of ``cli``, else the command line)."""
    config_path = Path(vehicle_config() if config is None else config)
    resolved = mission_file.resolve(mission, gradient_permille=gradient_permille)
    from_mission = resolved.config_overrides()
    origins = {**overrides.labelled(from_mission, f"mission {resolved.path}"),
               **overrides.labelled(cli, COMMAND_LINE), **(cli_origins or {})}
    cfg = load_config(config_path, overrides=overrides.merge(from_mission, cli), origins=origins)
    dt = cfg.step_s if step_s is None else check_step_s(step_s, "--step-s")
    check_step(resolved.mission, dt)
    return RunInputs(cfg, config_path.resolve(), resolved, resolved.mission, dt)


def from_args(args: RunOptions) -> RunInputs:
    """:func:`load` for a ``raps run`` (or ``raps bench``) command line."""
    return load(args.config, args.mission,
                gradient_permille=args.gradient_permille,
                step_s=args.step_s, cli=overrides.of(args.set, args.initial_soc))
