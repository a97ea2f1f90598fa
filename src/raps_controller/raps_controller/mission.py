"""Mission profiles: the phases of seed 002 Table 2, track profiles and a YAML format for custom missions.

A mission is a flat sequence of phases on a track, either of one constant gradient or a track file:

- ``traction``: start from standstill, run at ``speed_mps`` and stop after ``distance_m``, or at the
  chainage ``to_chainage_m`` (Table 2 "traction start / traction work / traction stop");
- ``equipment``: crane / platform movement for ``duration_s``, vehicle standing;
- ``work_stop``: standing for work execution for ``duration_s``.

Standing phases may override the equipment power of their kind (``equipment_power_w``); otherwise
the defaults of the ``loads`` section apply (see :mod:`raps_controller.loads`).

A track (``track:`` in the mission, a ``*.track.yaml`` file beside the missions or a path) gives the
line along its chainage: from each segment's ``chainage_m`` on, its gradient [‰] and speed limit
[km/h]. The vehicle starts at chainage 0 and its position is the chainage; the vehicle dynamics see
the gradient at their position (:meth:`Mission.track_parameters`), the supervisor the speed limits.
A mission may also carry ``overrides``: parameter values (``section.field: value``) its scenario
needs, applied on top of the vehicle configuration (:meth:`Mission.config_overrides`).

The built-in missions live as YAML in ``config/missions/`` (read by the engine and the nodes
alike; installed to ``share/raps_controller/config/missions``, see :func:`missions_dir`); the
format is documented in ``docs/missions.md``. A phase list may contain ``{repeat: N, phases: [...]}``
blocks, expanded here into the flat sequence. A mission is read from its name or file, bounded and
checked by :mod:`raps_controller.mission_file` (this module builds it from the parsed document).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

from raps_core.share import share_file
from raps_core.yaml_reader import brief

from raps_controller.track import Track, load_track

KIND_TRACTION = "traction"
KIND_EQUIPMENT = "equipment"
KIND_WORK_STOP = "work_stop"
KINDS = (KIND_TRACTION, KIND_EQUIPMENT, KIND_WORK_STOP)

PACKAGE_NAME = "raps_controller"
DEFAULT_MISSION = "work_cycle_40min"

_PHASE_FIELDS = {
    KIND_TRACTION: {"kind", "name", "speed_mps", "distance_m", "to_chainage_m"},
    KIND_EQUIPMENT: {"kind", "name", "duration_s", "equipment_power_w"},
    KIND_WORK_STOP: {"kind", "name", "duration_s", "equipment_power_w"},
}
_REQUIRED = {
    KIND_TRACTION: ("speed_mps",),
    KIND_EQUIPMENT: ("duration_s",),
    KIND_WORK_STOP: ("duration_s",),
}
# 100 km/h is the towed speed (SPEC §2); nothing in a mission may ask for more.
_MAX_SPEED_MPS = 100.0 / 3.6
_MAX_CHAINAGE_M = 1e7
# Phases a mission may expand to, counted before a repeat block is multiplied out (a 2-hour shift
# has 96; ``repeat: 1000000000`` would be built until memory ran out).
MAX_PHASES = 100_000
TRACK_SUFFIX = ".track.yaml"


@dataclass(frozen=True)
class Phase:
    """One mission phase (seed 002 Table 2). NaN marks a field the kind does not use."""

    kind: str
    name: str
    speed_mps: float = math.nan
    distance_m: float = math.nan
    duration_s: float = math.nan
    # NaN: the loads-section default for this kind.
    equipment_power_w: float = math.nan
    # A traction phase runs either ``distance_m`` from where it starts or to this chainage.
    to_chainage_m: float = math.nan

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"phase {self.name!r}: kind = {self.kind!r} is not one of {{{', '.join(KINDS)}}}")
        if self.kind == KIND_TRACTION:
            _check(self.name, "speed_mps", self.speed_mps, 0.0, _MAX_SPEED_MPS)
            if math.isnan(self.distance_m) == math.isnan(self.to_chainage_m):
                raise ValueError(f"phase {self.name!r}: a traction phase needs exactly one of distance_m "
                                 f"and to_chainage_m, got distance_m = {self.distance_m!r}, "
                                 f"to_chainage_m = {self.to_chainage_m!r}")
            if math.isnan(self.to_chainage_m):
                _check(self.name, "distance_m", self.distance_m, 0.0, math.inf)
            else:
                _check(self.name, "to_chainage_m", self.to_chainage_m, -_MAX_CHAINAGE_M, _MAX_CHAINAGE_M,
                       lo_closed=True)
        else:
            _check(self.name, "duration_s", self.duration_s, 0.0, math.inf)
            if not math.isnan(self.equipment_power_w):
                _check(self.name, "equipment_power_w", self.equipment_power_w, 0.0, math.inf,
                       lo_closed=True)


def _check_override(mission: str, key: Any, value: Any) -> None:
    """An override names ``section.field`` and gives a number, a boolean or a string."""
    if not isinstance(key, str) or key.count(".") != 1 or not all(key.split(".")):
        raise ValueError(f"mission {brief(mission)}: override {brief(key)} must be written section.field")
    if not isinstance(value, (bool, int, float, str)):
        raise ValueError(f"mission {brief(mission)}: override {key} = {brief(value)} must be a number, true/false "
                         "or a string")


def _check(phase: str, field: str, value: float, lo: float, hi: float, lo_closed: bool = False) -> None:
    bad = isinstance(value, bool) or not isinstance(value, (int, float)) or math.isnan(value)
    if bad or not (lo <= value if lo_closed else lo < value) or not value <= hi:
        raise ValueError(f"phase {brief(phase)}: {field} = {brief(value)} is outside the allowed range "
                         f"{'[' if lo_closed else '('}{lo:g}, {hi:g}]")


@dataclass(frozen=True)
class Mission:
    """A named sequence of phases on a track of constant gradient [‰, + uphill] or a :class:`Track`.

    ``overrides``: (``section.field``, value) pairs of the vehicle configuration the mission needs.
    """

    name: str
    phases: tuple[Phase, ...]
    gradient_permille: float = 0.0
    description: str = ""
    track: Track | None = None
    overrides: tuple[tuple[str, Any], ...] = ()

    def __post_init__(self) -> None:
        if not self.phases:
            raise ValueError(f"mission {self.name!r} has no phases")
        if not -100.0 <= self.gradient_permille <= 100.0:
            raise ValueError(f"mission {self.name!r}: gradient_permille = {self.gradient_permille!r} "
                             "is outside the allowed range [-100, 100]")
        if self.track is not None and self.gradient_permille != self.track.gradient_permille[0]:
            raise ValueError(f"mission {self.name!r} follows track {self.track.name!r}: its gradient_permille "
                             f"must be the track's first gradient {self.track.gradient_permille[0]!r}, "
                             f"got {self.gradient_permille!r}")
        for key, value in self.overrides:
            _check_override(self.name, key, value)

    def with_gradient(self, gradient_permille: float) -> "Mission":
        """The same phases on another gradient (``--gradient-permille``); not for a mission on a track."""
        if self.track is not None:
            raise ValueError(f"mission {self.name!r} follows track {self.track.name!r}, whose profile gives "
                             f"the gradient: gradient_permille = {brief(gradient_permille)} cannot replace it")
        return Mission(self.name, self.phases, float(gradient_permille), self.description, None, self.overrides)

    def track_parameters(self) -> dict[str, Any]:
        """The ``track.*`` values of the vehicle dynamics for this mission: the gradient, and with a
        track its profile (``profile_position_m``, ``profile_gradient_permille``)."""
        if self.track is None:
            return {"gradient_permille": self.gradient_permille}
        return {"gradient_permille": self.gradient_permille,
                "profile_position_m": self.track.chainage_m,
                "profile_gradient_permille": self.track.gradient_permille}

    def config_overrides(self) -> dict[str, dict[str, Any]]:
        """``overrides`` as ``{section: {field: value}}`` (the form ``engine.load_config`` takes)."""
        out: dict[str, dict[str, Any]] = {}
        for key, value in self.overrides:
            section, name = key.split(".", 1)
            out.setdefault(section, {})[name] = value
        return out

    def count(self, kind: str) -> int:
        return sum(1 for p in self.phases if p.kind == kind)

    def timed_duration_s(self) -> float:
        """Total duration of the standing (timed) phases [s]."""
        return sum(p.duration_s for p in self.phases if p.kind != KIND_TRACTION)


def _expand(items: Any, where: str, before: int = 0) -> list[Mapping[str, Any]]:
    """The flat phases of ``items``, ``repeat`` blocks multiplied out; ValueError past
    :data:`MAX_PHASES` phases (``before``: the phases already expanded ahead of these)."""
    if not isinstance(items, list):
        raise ValueError(f"{where}: 'phases' must be a list, got {type(items).__name__}")
    flat: list[Mapping[str, Any]] = []
    for n, item in enumerate(items):
        here = f"{where}[{n}]"
        if not isinstance(item, Mapping):
            raise ValueError(f"{here}: a phase must be a mapping, got {brief(item)}")
        if "repeat" in item:
            extra = sorted(set(item) - {"repeat", "phases"})
            if extra:
                raise ValueError(f"{here}: a repeat block takes only 'repeat' and 'phases', got {extra}")
            count = item["repeat"]
            if isinstance(count, bool) or not isinstance(count, int) or count < 1:
                raise ValueError(f"{here}: repeat = {brief(count)} must be an integer >= 1")
            if "phases" not in item:
                raise ValueError(f"{here}: a repeat block needs 'phases'")
            block = _expand(item["phases"], here + ".phases", before + len(flat))
            if before + len(flat) + len(block) * count > MAX_PHASES:
                raise ValueError(f"{here}: repeat = {count} of {len(block)} phases expands the mission to more "
                                 f"than {MAX_PHASES} phases")
            flat.extend(block * count)
        else:
            flat.append(item)
        if before + len(flat) > MAX_PHASES:
            raise ValueError(f"{where}: more than {MAX_PHASES} phases")
    return flat


def _phase_from_mapping(raw: Mapping[str, Any], index: int) -> Phase:
    kind = raw.get("kind")  # absence is reported below with the phase number
    label = f"phase {index}" + (f" ({brief(raw['name'])})" if "name" in raw else "")
    if kind not in KINDS:
        raise ValueError(f"{label}: kind = {brief(kind)} is not one of {{{', '.join(KINDS)}}}")
    unknown = sorted(set(raw) - _PHASE_FIELDS[kind])
    if unknown:
        raise ValueError(f"{label}: unknown field(s) {', '.join(unknown)} for kind {brief(kind)}; "
                         f"allowed: {', '.join(sorted(_PHASE_FIELDS[kind]))}")
    missing = [f for f in _REQUIRED[kind] if f not in raw]
    if kind == KIND_TRACTION and "distance_m" not in raw and "to_chainage_m" not in raw:
        missing.append("distance_m (or to_chainage_m)")
    if missing:
        raise ValueError(f"{label}: missing field(s) {', '.join(missing)} for kind {brief(kind)}")
    values = {k: v for k, v in raw.items() if k not in ("kind", "name")}
    for field, value in values.items():
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"{label}: {field} = {brief(value)} must be a number")
    name = str(raw["name"]) if "name" in raw else f"{kind} {index}"
    try:
        return Phase(kind=kind, name=name, **{k: float(v) for k, v in values.items()})
    except ValueError as err:
        # Phase names itself as "phase 'name': ..."; the loader's label adds the phase number.
        raise ValueError(f"{label}: {str(err).split(': ', 1)[1]}") from None


def resolve_track(reference: str, base_dir: Path | None = None) -> Track:
    """A track by path (relative to ``base_dir``, the mission file's folder) or by the name of a
    ``<name>.track.yaml`` among the built-in missions."""
    candidate = Path(reference)
    if base_dir is not None and not candidate.is_absolute():
        candidate = base_dir / candidate
    if candidate.suffix in (".yaml", ".yml") or candidate.exists():
        return load_track(candidate)
    builtin = missions_dir() / f"{reference}{TRACK_SUFFIX}"
    if not builtin.exists():
        raise ValueError(f"unknown track {brief(reference)}: not a file and not one of "
                         f"{', '.join(builtin_track_names()) or 'the (no) built-in tracks'}")
    return load_track(builtin)


def mission_from_mapping(document: Mapping[str, Any], source: str = "<mapping>",
                         base_dir: Path | None = None) -> Mission:
    """Build a :class:`Mission` from the parsed YAML document (top-level key ``mission``); a track
    file is looked up relative to ``base_dir`` first."""
    if not isinstance(document, Mapping) or "mission" not in document:
        raise ValueError(f"{source}: expected a top-level 'mission:' mapping")
    body = document["mission"]
    if not isinstance(body, Mapping):
        raise ValueError(f"{source}: 'mission' must be a mapping, got {brief(body)}")
    allowed = {"name", "description", "gradient_permille", "phases", "track", "overrides"}
    unknown = sorted(set(body) - allowed)
    if unknown:
        raise ValueError(f"{source}: unknown mission field(s) {', '.join(unknown)}; "
                         f"allowed: {', '.join(sorted(allowed))}")
    for key in ("name", "phases"):
        if key not in body:
            raise ValueError(f"{source}: mission.{key} is required")
    gradient = body["gradient_permille"] if "gradient_permille" in body else 0.0
    if isinstance(gradient, bool) or not isinstance(gradient, (int, float)):
        raise ValueError(f"{source}: mission.gradient_permille = {brief(gradient)} must be a number")
    track = None
    if "track" in body:
        if "gradient_permille" in body:
            raise ValueError(f"{source}: a mission on a track takes its gradient from the track; "
                             "remove mission.gradient_permille")
        if not isinstance(body["track"], str):
            raise ValueError(f"{source}: mission.track = {brief(body['track'])} must be a track name or file")
        track = resolve_track(body["track"], base_dir)
        gradient = track.gradient_permille[0]
    overrides = body["overrides"] if "overrides" in body else {}
    if not isinstance(overrides, Mapping):
        raise ValueError(f"{source}: mission.overrides must be a mapping of section.field: value")
    raw_phases = _expand(body["phases"], f"{source}: mission.phases")
    try:
        phases = tuple(_phase_from_mapping(raw, i) for i, raw in enumerate(raw_phases))
        return Mission(name=str(body["name"]), phases=phases, gradient_permille=float(gradient),
                       description=str(body["description"]) if "description" in body else "",
                       track=track, overrides=tuple(sorted(overrides.items())))
    except ValueError as err:
        raise ValueError(f"{source}: {err}") from None


def check_step(mission: Mission, step_s: float) -> None:
    """Refuse a timed phase shorter than the simulation step: a phase lasts whole steps, so it would
    last a step longer than written (and a mission of many of them outruns its step limit)."""
    for index, phase in enumerate(mission.phases):
        if phase.kind != KIND_TRACTION and phase.duration_s < step_s * (1.0 - 1e-9):
            raise ValueError(f"mission {brief(mission.name)}: phase {index} ({brief(phase.name)}): duration_s = "
                             f"{phase.duration_s:g} is shorter than the step of {step_s:g} s; write at least "
                             f"{step_s:g} s or run with a shorter --step-s")


def missions_dir() -> Path:
    """Folder of the built-in missions: ``share/raps_controller/config/missions`` on the ament index."""
    return share_file(PACKAGE_NAME, "config", "missions")


def builtin_names() -> list[str]:
    return sorted(p.stem for p in missions_dir().glob("*.yaml") if not p.name.endswith(TRACK_SUFFIX))


def builtin_track_names() -> list[str]:
    return sorted(p.name[:-len(TRACK_SUFFIX)] for p in missions_dir().glob(f"*{TRACK_SUFFIX}"))


def traction_profile_s(phase: Phase, accel_mps2: float,
                       decel_mps2: float) -> tuple[float, float, float, float]:
    """Times of the speed reference of a traction phase: (t_accel_end, t_cruise_end, t_stop, v_peak).

    Trapezoid: accelerate at ``accel_mps2`` to the phase speed, cruise, brake at ``decel_mps2`` to
    stop at ``distance_m``; a triangle (lower peak speed) when the distance is too short to reach it.
    """
    return leg_profile_s(phase.speed_mps, phase.distance_m, accel_mps2, decel_mps2)


def leg_profile_s(speed_mps: float, distance_m: float, accel_mps2: float,
                  decel_mps2: float) -> tuple[float, float, float, float]:
    """:func:`traction_profile_s` for a run of ``distance_m`` at up to ``speed_mps`` from standstill."""
    v = speed_mps
    d = distance_m
    d_ramps = v * v / (2.0 * accel_mps2) + v * v / (2.0 * decel_mps2)
    if d_ramps > d:
        v = math.sqrt(2.0 * d * accel_mps2 * decel_mps2 / (accel_mps2 + decel_mps2))
        d_ramps = d
    t_accel = v / accel_mps2
    t_cruise = t_accel + (d - d_ramps) / v
    return t_accel, t_cruise, t_cruise + v / decel_mps2, v


def speed_reference_mps(elapsed_s: float, profile: Sequence[float], accel_mps2: float,
                        decel_mps2: float) -> float:
    """Speed reference of a traction phase at ``elapsed_s`` into it, from :func:`traction_profile_s`."""
    t_accel, t_cruise, t_stop, v = profile
    if elapsed_s <= t_accel:
        return accel_mps2 * elapsed_s
    if elapsed_s <= t_cruise:
        return v
    if elapsed_s < t_stop:
        return decel_mps2 * (t_stop - elapsed_s)
    return 0.0


def accel_reference_mps2(elapsed_s: float, profile: Sequence[float], accel_mps2: float,
                         decel_mps2: float) -> float:
    """Acceleration of the speed reference at ``elapsed_s``: the slope of :func:`speed_reference_mps`."""
    t_accel, t_cruise, t_stop, _ = profile
    if elapsed_s <= t_accel:
        return accel_mps2
    if elapsed_s <= t_cruise:
        return 0.0
    if elapsed_s < t_stop:
        return -decel_mps2
    return 0.0
