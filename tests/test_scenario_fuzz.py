"""The scenario loader against generated hostile and broken files (property-based): every one
is a Scenario or a ScenarioError naming the file (exit 2 from the CLI), never a traceback,
fast and in bounded memory."""

from __future__ import annotations

import time
import tracemalloc
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cosim.common.errors import ScenarioError
from cosim.config.scenario import load_scenario
from tests.conftest import REPO

SHIPPED = sorted((REPO / "scenarios").glob("*.yaml"))
TEXTS = [p.read_text() for p in SHIPPED]
NASTY = ["1e400", "-1e400", ".nan", "-.inf", "99999999999999999999999999", "-0", "''", "null", "[]", "{}",
         "!!binary aGVsbG8=", "0x7fffffffffffffff", "~", "*a", "&a x", "'\\x00'", "\"\\uffff\"",
         "[[[[[[[[[[1]]]]]]]]]]", "yes", "2001-12-14", "|\n  block"]


def _mutate(text: str, edits: list[tuple[int, int, int]]) -> str:
    lines = text.splitlines()
    for kind, i, j in edits:
        if not lines:
            break
        i %= len(lines)
        if kind == 0:  # a value replaced by a nasty one
            head, sep, _ = lines[i].partition(": ")
            lines[i] = f"{head}{sep or ': '}{NASTY[j % len(NASTY)]}"
        elif kind == 1:  # a line dropped
            del lines[i]
        elif kind == 2:  # a line duplicated (duplicate keys)
            lines.insert(i, lines[i])
        elif kind == 3:  # indentation broken
            lines[i] = " " * (j % 7) + lines[i].lstrip()
        else:  # a line truncated
            lines[i] = lines[i][: j % (len(lines[i]) + 1)]
    return "\n".join(lines) + "\n"


MAX_MB = 200.0


def _check(tmp: Path, data: bytes) -> None:
    """A Scenario or a ScenarioError naming the file, in < 2 s and < 200 MB of Python memory."""
    p = tmp / "case.yaml"
    p.write_bytes(data)
    tracemalloc.start()
    t0 = time.perf_counter()
    try:
        load_scenario(p)
    except ScenarioError as exc:
        assert str(p) in str(exc)
    finally:
        peak = tracemalloc.get_traced_memory()[1] / 2**20
        tracemalloc.stop()
    assert time.perf_counter() - t0 < 2.0
    assert peak < MAX_MB, f"{peak:.0f} MB"


@pytest.fixture(scope="module")
def tmp(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("fuzz")


@settings(max_examples=800, deadline=None, suppress_health_check=list(HealthCheck))
@given(st.sampled_from(range(len(TEXTS))),
       st.lists(st.tuples(st.integers(0, 4), st.integers(0, 10_000), st.integers(0, 10_000)), min_size=1, max_size=6))
def test_mutated_shipped_scenarios(tmp: Path, which: int, edits: list[tuple[int, int, int]]) -> None:
    _check(tmp, _mutate(TEXTS[which], edits).encode())


@settings(max_examples=300, deadline=None, suppress_health_check=list(HealthCheck))
@given(st.one_of(st.binary(max_size=2000), st.text(max_size=500).map(str.encode)))
def test_random_bytes_and_text(tmp: Path, data: bytes) -> None:
    _check(tmp, data)


@pytest.mark.parametrize("depth", [10, 63, 64, 65, 5000])
def test_deep_nesting_and_alias_bombs(tmp: Path, depth: int) -> None:
    _check(tmp, ("name: x\nstop_time_s: 1\ntank: " + "[" * depth + "1" + "]" * depth + "\n").encode())
    bomb = "a: &a [" + ",".join(["x"] * 9) + "]\n" + "".join(
        f"{c}: &{c} [{','.join(['*' + p] * 9)}]\n" for p, c in zip("abcdefgh", "bcdefghi", strict=True))
    _check(tmp, bomb.encode())


def test_a_file_at_the_size_limit(tmp: Path) -> None:
    from cosim.common.yamlio import MAX_YAML_BYTES

    _check(tmp, b"name: x\nstop_time_s: 1\ndescription: " + b"y" * (MAX_YAML_BYTES - 40) + b"\n")
    _check(tmp, b"name: x\ndescription: " + b"y" * (MAX_YAML_BYTES + 10) + b"\n")  # over: refused unread
