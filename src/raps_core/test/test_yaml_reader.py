"""The one YAML reader: bounded before anything is built, one reading of numbers."""
from __future__ import annotations

import os
import threading
import time

import pytest

from raps_core import yaml_reader
from raps_core.yaml_reader import MAX_DEPTH, MAX_NODES, parse_yaml, read_yaml


def _laughs(levels: int, use: str = "") -> str:
    lines = ['a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    lines += [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 10)}]" for i in range(1, levels + 1)]
    return "\n".join(lines) + "\n" + use


def test_a_billion_laughs_is_refused_while_it_is_composed():
    start = time.monotonic()
    with pytest.raises(ValueError, match=f"expands to more than {MAX_NODES} nodes") as info:
        parse_yaml(_laughs(9, "phases: *a9\n"), "m.yaml")
    assert time.monotonic() - start < 1.0
    assert "lol" not in str(info.value) and "\n" not in str(info.value)


def test_aliases_within_the_budget_are_read():
    document = parse_yaml(_laughs(3, "x: *a3\n"))
    assert len(document["x"]) == 10 and document["x"][0][0][0][0] == "lol"
    assert parse_yaml("base: &b {a: 1}\nother: {<<: *b, c: 2}\n")["other"] == {"a": 1, "c": 2}


def test_a_recursive_alias_and_deep_nesting_are_refused():
    with pytest.raises(ValueError, match="recursive alias"):
        parse_yaml("a: &x [1, *x]\n")
    with pytest.raises(ValueError, match=f"nested more than {MAX_DEPTH} levels"):
        parse_yaml("a: " + "[" * MAX_DEPTH + "]" * MAX_DEPTH)         # the mapping is a level too
    assert parse_yaml("a: " + "[" * (MAX_DEPTH - 1) + "]" * (MAX_DEPTH - 1))


def test_a_key_given_twice_is_refused_with_both_lines():
    with pytest.raises(ValueError, match=r"key 'b' is given twice \(first at line 2\) at line 4"):
        parse_yaml("a: 1\nb: 2\nc: 3\nb: 4\n")
    with pytest.raises(ValueError, match="given twice"):
        parse_yaml("a: {x: 1, x: 2}\n")


@pytest.mark.parametrize("text, value", [("1e6", 1e6), ("1.0e300", 1e300), ("-2E-3", -2e-3), (".5", 0.5),
                                         ("7", 7), ("-0", 0), ("+3", 3), (".inf", float("inf")), ("true", True),
                                         ("~", None), ("2026-12-24", "2026-12-24"), ("'0x10'", "0x10"),
                                         ("y", "y"), ("n", "n"), ("1e", "1e"), ("_", "_")])
def test_scalars_are_read_by_the_yaml_1_2_core_schema(text, value):
    assert parse_yaml(f"a: {text}\n")["a"] == value


@pytest.mark.parametrize("text", ["0x10", "0o17", "0b101", "1_000", "-1_000.5", "010", "007", "1:30", "190:20:30",
                                  "yes", "No", "on", "OFF"])
def test_scalars_yaml_1_1_reads_otherwise_are_refused(text):
    with pytest.raises(ValueError, match=f"'{text}' is read differently by YAML 1.1 and 1.2 readers.*line 1"):
        parse_yaml(f"a: {text}\n")


def test_python_tags_and_second_documents_are_refused():
    with pytest.raises(ValueError, match="could not determine a constructor"):
        parse_yaml("a: !!python/object/apply:os.system [echo]\n")
    with pytest.raises(ValueError, match="expected a single document"):
        parse_yaml("--- 1\n--- 2\n")


def test_only_regular_files_of_bounded_size_are_read(tmp_path):
    with pytest.raises(ValueError, match="not a regular file"):
        read_yaml("/dev/zero", "track file")
    fifo = tmp_path / "pipe.yaml"
    os.mkfifo(fifo)
    done = []
    reader = threading.Thread(target=lambda: done.append(pytest.raises(ValueError, read_yaml, fifo)), daemon=True)
    reader.start()
    reader.join(5.0)
    assert done and "not a regular file" in str(done[0].value)     # refused at once, no writer needed
    with pytest.raises(ValueError, match="a directory"):
        read_yaml(tmp_path)
    big = tmp_path / "big.yaml"
    big.write_bytes(b"a: 1\n" + b"#" * yaml_reader.MAX_FILE_BYTES)
    with pytest.raises(ValueError, match="more than the 1048576 a mission file may have"):
        read_yaml(big, "mission file")
    with pytest.raises(ValueError, match="not UTF-8"):
        (tmp_path / "bin.yaml").write_bytes(b"a: \xff\xfe\n")
        read_yaml(tmp_path / "bin.yaml")
    with pytest.raises(ValueError, match="No such file"):
        read_yaml(tmp_path / "none.yaml")


def test_brief_cuts_a_value_for_a_message():
    text = yaml_reader.brief([[list(range(1000))] * 1000] * 1000)
    assert len(text) <= 80
