"""A mission from its name, file or mapping to the checked :class:`~raps_controller.mission.Mission` a run
simulates, in one pass: found, read once, bounded, built with its track, checked, on the run's gradient.

Every reader of a mission goes through :func:`resolve` (``raps run`` of both engines, ``raps bench``,
a study's variants, the supervisor node):

- which file: a bare name (no folder, no ``.yaml``) is the built-in mission of that name even if a
  file of that name lies in the working directory (write ``./name`` for the file); a path is a file,
  relative to ``base_dir`` when given (a study's folder);
- the file is a regular file of bounded size, parsed by the one bounded YAML reader
  (:func:`raps_core.yaml_reader.read_yaml`: ``1e3`` is a number), and so is its track file
  (:func:`raps_controller.track.load_track`);
- bounded expansion: ``repeat`` blocks nest at most :data:`MAX_REPEAT_DEPTH` deep and expand to at
  most :data:`MAX_PHASES` phases, counted without expanding them (a ``repeat: 1000000000`` or an
  alias bomb is refused, not built until memory runs out);
- finite durations, distances and speeds, and a mission that lasts at most :data:`MAX_MISSION_S`
  (an infinite or astronomic work stop is refused, not stepped forever);
- the run's gradient (``--gradient-permille``), refused for a mission on a track.

:meth:`ResolvedMission.config_overrides` is what the mission sets in the vehicle configuration (its
``overrides`` and its track), lowest of the command line's layers. The graph hands the supervisor node
:func:`normalized_mission_text` written to a file, so the node reads exactly the mission validated
here (numbers in a form every YAML reader takes the same way, the track file by absolute path).
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import yaml

from raps_controller import mission as missions
from raps_controller.mission import MAX_PHASES, Mission
from raps_core.yaml_reader import read_yaml

MAX_REPEAT_DEPTH = 8
MAX_MISSION_S = 31 * 24 * 3600.0     # a month of simulated time

__all__ = ["MAX_MISSION_S", "MAX_PHASES", "MAX_REPEAT_DEPTH", "ResolvedMission", "check_expansion",
           "check_mission", "from_document", "mission_path", "normalized_document",
           "normalized_mission_text", "resolve"]


@dataclass(frozen=True)
class ResolvedMission:
    """A validated mission (on the run's gradient), the file it came from, its parsed document and a
    note for the user."""

    mission: Mission
    path: Path
    document: Any
    note: str = ""

    def config_overrides(self) -> dict[str, dict[str, Any]]:
        """The mission's values of the vehicle configuration: its ``overrides``, then its track
        (``track.*``: the gradient and, with a track file, the profile along the chainage)."""
        out = self.mission.config_overrides()
        out.setdefault("track", {}).update(self.mission.track_parameters())
        return out


def mission_path(text: str, base_dir: Path | None = None) -> tuple[Path, str]:
    """The file a mission reference names, and a note when a file in the way was not taken."""
    candidate = Path(text)
    if base_dir is not None and not candidate.is_absolute():
        candidate = base_dir / candidate
    explicit = Path(text).suffix in (".yaml", ".yml") or os.sep in text or text.startswith(".")
    if explicit:
        return candidate, ""
    names = missions.builtin_names()
    if text in names:
        note = (f"note: using the built-in mission {text!r}, not the file {text!r} here (write "
                f"./{text} for the file)" if candidate.exists() else "")
        return missions.missions_dir() / f"{text}.yaml", note
    if candidate.exists():
        return candidate, ""
    raise ValueError(f"unknown mission {text!r}: not a file and not one of {', '.join(names)}")


def resolve(text: str | None, *, gradient_permille: float | None = None,
            base_dir: Path | None = None) -> ResolvedMission:
    """The mission ``text`` names (None: the default), validated, on ``gradient_permille`` (None: its
    own); ValueError naming the culprit."""
    path, note = mission_path(missions.DEFAULT_MISSION if text is None else text, base_dir)
    document = read_yaml(path, "mission file")
    mission = from_document(document, str(path), path.parent, gradient_permille)
    return ResolvedMission(mission, path.resolve(), document, note)


def from_document(document: Any, source: str, base_dir: Path | None = None,
                  gradient_permille: float | None = None) -> Mission:
    """A parsed mission document (top-level ``mission:``) bounded, built and checked; a track file is
    looked up relative to ``base_dir`` first."""
    check_expansion(document, source)
    mission = missions.mission_from_mapping(document, source, base_dir)
    check_mission(mission, source)
    return mission if gradient_permille is None else mission.with_gradient(gradient_permille)


def check_expansion(document: Any, source: str) -> None:
    """Refuse phases that would expand past the bounds, counting ``repeat`` blocks without expanding."""
    body = document.get("mission") if isinstance(document, Mapping) else None
    if not isinstance(body, Mapping):
        return   # mission_from_mapping names what is wrong
    memo: dict[int, int] = {}

    def count(items: Any, depth: int, where: str) -> int:
        if not isinstance(items, list):
            return 0
        if id(items) in memo:
            return memo[id(items)]
        total = 0
        for n, item in enumerate(items):
            if isinstance(item, Mapping) and "repeat" in item:
                times = item["repeat"]
                if isinstance(times, bool) or not isinstance(times, int) or times < 1:
                    times = 1   # refused with its place by the mission loader
                if depth >= MAX_REPEAT_DEPTH:
                    raise ValueError(f"{source}: {where}[{n}]: repeat blocks nest more than "
                                     f"{MAX_REPEAT_DEPTH} deep")
                total += min(times, MAX_PHASES + 1) * count(item.get("phases"), depth + 1,
                                                            f"{where}[{n}].phases")
            else:
                total += 1
            if total > MAX_PHASES:
                raise ValueError(f"{source}: {where} expand to more than {MAX_PHASES} phases "
                                 "(repeat counts multiply)")
        memo[id(items)] = total
        return total

    count(body.get("phases"), 0, "mission.phases")


def check_mission(mission: Mission, source: str) -> None:
    """Finite phases and a bounded duration (the loader allows ``inf``)."""
    estimate_s = 0.0
    for index, phase in enumerate(mission.phases):
        label = f"{source}: phase {index} ({phase.name!r})"
        for field in ("speed_mps", "distance_m", "duration_s", "equipment_power_w", "to_chainage_m"):
            value = getattr(phase, field)
            if math.isinf(value):
                raise ValueError(f"{label}: {field} = {value!r} must be finite")
        if phase.kind == missions.KIND_TRACTION:
            distance = phase.distance_m if not math.isnan(phase.distance_m) else 0.0
            estimate_s += distance / phase.speed_mps if phase.speed_mps > 0.0 else math.inf
        else:
            estimate_s += phase.duration_s
        if estimate_s > MAX_MISSION_S:
            raise ValueError(f"{label}: the mission lasts more than {MAX_MISSION_S:g} s of simulated time "
                             f"(31 days) at its phases' speeds and durations")


def normalized_document(resolved: ResolvedMission) -> dict[str, Any]:
    """The mission document as parsed here, a track file by absolute path (so it reads the same from
    any folder)."""
    body = dict(resolved.document["mission"])
    track = body.get("track")
    if isinstance(track, str):
        local = Path(track) if Path(track).is_absolute() else resolved.path.parent / track
        if local.suffix in (".yaml", ".yml") or local.exists():
            body["track"] = str(local.resolve())
    return {"mission": body}


def normalized_mission_text(resolved: ResolvedMission) -> str:
    """The mission document for the supervisor node (:func:`normalized_document`) as YAML."""
    return yaml.safe_dump(normalized_document(resolved), sort_keys=False, allow_unicode=True)
