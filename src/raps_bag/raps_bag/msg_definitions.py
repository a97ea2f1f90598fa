"""Message definitions and type hashes of installed ROS 2 interfaces, found through the ament index.

``definition_text`` reproduces what rosbag2 (Jazzy) stores as an MCAP ``ros2msg`` schema:
rosbag2_cpp/src/rosbag2_cpp/message_definitions/local_message_definition_source.cpp,
``LocalMessageDefinitionSource::get_full_text``: the root ``.msg`` file verbatim, then each
dependency not emitted yet, depth first, dependencies of one definition in sorted order (a
``std::set``), each as ``"\\n" + "=" * 80 + "\\nMSG: pkg/Type\\n" + its .msg text``.

``type_hash`` reads the ``RIHS01_...`` hash rosidl writes to ``share/<pkg>/msg/<Type>.json``, the
value rosbag2 records as ``type_description_hash`` / ``topic_type_hash``.
``fields`` parses a ``.msg`` into its fields, for the column-wise CDR decoder (cdr_columns.py);
``recorded_layouts`` does the same for every type of a ``ros2msg`` schema a bag recorded, so a bag
is read with the layout it was written with, not the one installed now.
"""
from __future__ import annotations

import functools
import json
import re
from dataclasses import dataclass
from pathlib import Path

from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

DELIMITER = "=" * 80 + "\n"

# Same pattern and primitive set as local_message_definition_source.cpp, so the dependency walk
# (and therefore the schema text) matches rosbag2 byte for byte.
_MSG_FIELD_TYPE_REGEX = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
_DEFINITION_PRIMITIVES = frozenset({
    "bool", "byte", "char", "float32", "float64", "int8", "uint8",
    "int16", "uint16", "int32", "uint32", "int64", "uint64", "string"})
_ROS_NAME = r"[a-zA-Z][a-zA-Z0-9_]*"
_TYPE_NAME_REGEX = re.compile(rf"^({_ROS_NAME})/(?:({_ROS_NAME})/)?({_ROS_NAME})$")

# CDR size (= alignment) of each primitive; byte and char are octets.
PRIMITIVE_SIZES = {
    "bool": 1, "byte": 1, "char": 1, "int8": 1, "uint8": 1, "int16": 2, "uint16": 2,
    "int32": 4, "uint32": 4, "int64": 8, "uint64": 8, "float32": 4, "float64": 8}
PRIMITIVE_DTYPES = {
    "bool": "?", "byte": "u1", "char": "u1", "int8": "i1", "uint8": "u1", "int16": "<i2",
    "uint16": "<u2", "int32": "<i4", "uint32": "<u4", "int64": "<i8", "uint64": "<u8",
    "float32": "<f4", "float64": "<f8"}


class DefinitionNotFoundError(LookupError):
    """No .msg (or type description .json) for a type in any package on the ament index."""


@dataclass(frozen=True)
class Field:
    """One field of a .msg: ``type_name`` is a primitive, ``string`` or ``pkg/msg/Type``.

    ``array`` is None for a scalar, an int for a fixed-size array, -1 for an (unbounded or
    bounded) sequence. ``default`` is the default value written after the name (``int8
    direction 1``), None when there is none.
    """

    name: str
    type_name: str
    array: int | None
    default: str | None = None

    def default_value(self) -> bool | int | float | str:
        """The value a message has in this field when nothing set it (its default, else zero)."""
        if self.array is not None or self.type_name not in (*PRIMITIVE_SIZES, "string"):
            raise ValueError(f"{self.name}: only scalar primitives and strings have a default here")
        text = self.default
        if self.type_name == "string":
            return "" if text is None else text.strip("\"'")
        if self.type_name == "bool":
            return text is not None and text.lower() in ("true", "1")
        if self.type_name.startswith("float"):
            return 0.0 if text is None else float(text)
        return 0 if text is None else int(text, 0)


def split_type_name(type_name: str) -> tuple[str, str, str]:
    """``pkg/Type`` or ``pkg/msg/Type`` -> (pkg, "msg", Type)."""
    match = _TYPE_NAME_REGEX.match(type_name)
    if match is None:
        raise ValueError(f"type name must be pkg/Type or pkg/msg/Type, got {type_name!r}")
    package, namespace, name = match.groups()
    return package, namespace or "msg", name


def full_type_name(type_name: str) -> str:
    """The ``pkg/msg/Type`` spelling rosbag2 uses for topic types and schema names."""
    package, namespace, name = split_type_name(type_name)
    return f"{package}/{namespace}/{name}"


def _share_file(type_name: str, suffix: str) -> Path:
    package, namespace, name = split_type_name(type_name)
    try:
        share = Path(get_package_share_directory(package))
    except PackageNotFoundError as err:
        raise DefinitionNotFoundError(
            f"package {package!r} of {type_name} is not on the ament index "
            "(AMENT_PREFIX_PATH); source the workspace") from err
    path = share / namespace / f"{name}{suffix}"
    if not path.is_file():
        raise DefinitionNotFoundError(f"{type_name}: no {path}")
    return path


@functools.lru_cache(maxsize=None)
def msg_text(type_name: str) -> str:
    """The .msg file of a type, verbatim."""
    return _share_file(type_name, ".msg").read_text(encoding="utf-8")


def _dependencies(text: str, package: str) -> list[str]:
    found = set()
    for match in _MSG_FIELD_TYPE_REGEX.finditer(text):
        dep = match.group(1)
        if dep in _DEFINITION_PRIMITIVES:
            continue
        found.add(dep if "/" in dep else f"{package}/{dep}")
    return sorted(found)


@functools.lru_cache(maxsize=None)
def definition_text(type_name: str) -> str:
    """Full ``ros2msg`` schema text of a type, as rosbag2 Jazzy writes it."""
    seen: set[str] = set()

    def append_recursive(name: str) -> str:
        package = split_type_name(name)[0]
        text = msg_text(name)
        result = text
        for dep in _dependencies(text, package):
            if dep not in seen:
                seen.add(dep)
                result += "\n" + DELIMITER + f"MSG: {dep}\n" + append_recursive(dep)
        return result

    return append_recursive(type_name)


@functools.lru_cache(maxsize=None)
def type_hash(type_name: str) -> str:
    """The RIHS01 type description hash rosidl generated for a type."""
    path = _share_file(type_name, ".json")
    wanted = full_type_name(type_name)
    hashes = json.loads(path.read_text(encoding="utf-8"))["type_hashes"]
    for entry in hashes:
        if entry["type_name"] == wanted:
            return entry["hash_string"]
    raise DefinitionNotFoundError(f"{path} has no type hash for {wanted}")


def _strip_comment(line: str) -> str:
    # A '#' inside a quoted string default would be cut too; no message we read has one.
    return line.split("#", 1)[0].strip()


@functools.lru_cache(maxsize=None)
def fields(type_name: str) -> tuple[Field, ...]:
    """Fields of an installed message in declaration order (constants left out)."""
    return parse_fields(type_name, msg_text(type_name))


def parse_fields(type_name: str, text: str) -> tuple[Field, ...]:
    """Fields of the ``.msg`` text ``text`` of ``type_name`` in declaration order (constants left out)."""
    package = split_type_name(type_name)[0]
    result = []
    for raw in text.splitlines():
        line = _strip_comment(raw)
        if not line:
            continue
        parts = line.split(None, 1)
        if len(parts) != 2:
            raise ValueError(f"{type_name}: cannot parse field line {raw!r}")
        type_part, rest = parts
        name = re.split(r"[\s=]", rest, maxsplit=1)[0]
        if "=" in rest.split(None, 1)[0] or re.match(r"^\w+\s*=", rest):
            continue  # constant
        after_name = rest[len(name):].strip()
        array = None
        bracket = re.match(r"^(.*)\[(.*)\]$", type_part)
        if bracket:
            type_part, size = bracket.groups()
            array = int(size) if size.isdigit() else -1
        base = re.sub(r"<=\d+$", "", type_part)  # bounded string
        if base in PRIMITIVE_SIZES or base in ("string", "wstring"):
            element = base
        elif base == "Header":  # ROS 1 shorthand, still accepted by rosidl
            element = "std_msgs/msg/Header"
        elif "/" in base:
            element = full_type_name(base)
        else:
            element = full_type_name(f"{package}/{base}")
        result.append(Field(name=name, type_name=element, array=array, default=after_name or None))
    return tuple(result)


_RECORDED_SECTION = re.compile(r"\n" + "=" * 80 + r"\nMSG: (\S+)\n")


@functools.lru_cache(maxsize=256)
def recorded_layouts(type_name: str, definition: str) -> dict[str, tuple[Field, ...]]:
    """Fields of ``type_name`` and of each type it uses, from a recorded ``ros2msg`` schema.

    The schema is the root type's ``.msg`` text followed by one ``MSG: pkg/Type`` section per
    dependency (the layout ``definition_text`` writes and rosbag2 records); keys are ``pkg/msg/Type``.
    Cached: every namespace of a fleet bag records the same schema, and the reader asks twice a topic.
    The result is shared; do not change it.
    """
    parts = _RECORDED_SECTION.split(definition)
    texts = {full_type_name(type_name): parts[0]}
    for dep, text in zip(parts[1::2], parts[2::2]):
        texts[full_type_name(dep)] = text
    return {name: parse_fields(name, text) for name, text in texts.items()}
