"""The bounded YAML reader (cosim.common.yamlio) and the scenario loader's file errors: hostile or
broken input gives a clear error with the file and line, fast, without echoing content."""

from __future__ import annotations

import os
import time
from pathlib import Path

import pytest
import yaml

from cosim.common.errors import ScenarioError
from cosim.common.yamlio import MAX_DEPTH, MAX_YAML_BYTES, YamlLimitError, load_yaml
from cosim.config.scenario import load_scenario, parse_scenario

BOMB = "a: &a [x, x, x, x, x, x, x, x, x]\n" + "".join(
    f"{c}: &{c} [*{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}]\n"
    for p, c in zip("abcdefgh", "bcdefghi", strict=True))


def test_an_alias_bomb_is_refused_at_once() -> None:
    t0 = time.perf_counter()
    with pytest.raises(YamlLimitError, match=r"line 2: aliases"):
        load_yaml(BOMB)
    with pytest.raises(ScenarioError, match=r"bomb.yaml:2: .*aliases"):
        parse_scenario(BOMB, "bomb.yaml")
    assert time.perf_counter() - t0 < 1.0


def test_deep_nesting_duplicate_keys_and_size_are_refused() -> None:
    with pytest.raises(YamlLimitError, match=f"deeper than {MAX_DEPTH}"):
        load_yaml("[" * (MAX_DEPTH + 5) + "]" * (MAX_DEPTH + 5))
    assert load_yaml("[" * 10 + "1" + "]" * 10) is not None
    with pytest.raises(ScenarioError, match=r"dup.yaml:3: .*duplicate key .stop_time_s."):
        parse_scenario("name: x\nstop_time_s: 1.0\nstop_time_s: 2.0\n", "dup.yaml")
    with pytest.raises(YamlLimitError, match="exceed the limit"):
        load_yaml("a: " + "x" * (MAX_YAML_BYTES + 1))
    assert load_yaml("base: &b 1\nother: 2\n") == {"base": 1, "other": 2}  # anchors alone are fine
    with pytest.raises(yaml.YAMLError):
        load_yaml("x: !!python/object/apply:os.system [id]")  # safe tags only


def test_file_errors_name_the_file_and_echo_nothing(tmp_path: Path) -> None:
    garbage = tmp_path / "garbage.yaml"
    garbage.write_bytes(b"name: \xff\xfe\x00secret")
    with pytest.raises(ScenarioError, match=r"garbage.yaml.*not UTF-8") as e:
        load_scenario(garbage)
    assert "secret" not in str(e.value)
    with pytest.raises(ScenarioError, match="is a directory"):
        load_scenario(tmp_path)
    with pytest.raises(ScenarioError, match="no such file"):
        load_scenario(tmp_path / "missing.yaml")
    if os.geteuid() != 0:  # root reads anything
        locked = tmp_path / "locked.yaml"
        locked.write_text("name: x\n")
        locked.chmod(0)
        with pytest.raises(ScenarioError, match="cannot be read"):
            load_scenario(locked)


@pytest.mark.parametrize("text", ['name: x\nsecret: [TOPSECRET, {a: b\nstop_time_s: 1\n', 'name: "TOPSECRET\n'])
def test_yaml_errors_quote_no_content(text: str) -> None:
    """Syntax errors say what is wrong and where, not the line (PyYAML's message quotes it)."""
    with pytest.raises(ScenarioError) as e:
        parse_scenario(text, "f.yaml")
    assert "TOPSECRET" not in str(e.value) and "f.yaml" in str(e.value)
