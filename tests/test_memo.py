"""The disk layer of set-up results (cosim.common.memo): bit-identical round trip, recomputed when
the file is broken or the sources change, off by environment."""

from __future__ import annotations

from pathlib import Path

import pytest

from cosim.common.memo import _sources_digest, disk_memo


@pytest.fixture()
def cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setenv("SLOSH_COSIM_CACHE", str(tmp_path / "cache"))
    monkeypatch.delenv("SLOSH_COSIM_MEMO", raising=False)
    return tmp_path / "cache"


def _memoised(tmp_path: Path, source_text: str) -> tuple:
    src = tmp_path / "source.py"
    src.write_text(source_text)
    _sources_digest.cache_clear()  # the sources are hashed once per process
    calls: list[tuple] = []

    @disk_memo("test", (src,), lambda v: {"v": v}, lambda d: d["v"])
    def f(a: float, b: str) -> list[float]:
        calls.append((a, b))
        return [a / 3.0, 0.1 + 0.2, float(len(b))]

    return f, calls


def test_round_trip_is_bit_identical_and_computed_once(cache: Path, tmp_path: Path) -> None:
    f, calls = _memoised(tmp_path, "v1")
    first = f(1.0, "xy")
    f2, calls2 = _memoised(tmp_path, "v1")  # a new process, in effect: only the disk copy is shared
    assert f2(1.0, "xy") == first and calls2 == []
    assert f2(2.0, "xy") != first and calls2 == [(2.0, "xy")]
    assert len(calls) == 1


def test_broken_files_and_changed_sources_recompute(cache: Path, tmp_path: Path) -> None:
    f, _ = _memoised(tmp_path, "v1")
    f(1.0, "a")
    for p in cache.rglob("*.json"):
        p.write_text("{not json")
    f2, calls = _memoised(tmp_path, "v1")
    assert f2(1.0, "a") == [1.0 / 3.0, 0.1 + 0.2, 1.0] and calls == [(1.0, "a")]
    f3, calls3 = _memoised(tmp_path, "v2")  # the code that computes it changed
    f3(1.0, "a")
    assert calls3 == [(1.0, "a")]
    assert not list(cache.rglob("*.tmp"))


def test_off_by_environment(cache: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("SLOSH_COSIM_MEMO", "off")
    f, calls = _memoised(tmp_path, "v1")
    f(1.0, "a")
    f(1.0, "a")
    assert len(calls) == 2 and not cache.exists()


def test_the_defaults_from_disk_equal_the_computed_ones(cache: Path) -> None:
    """The geometry-based DMTP defaults and the modes through the disk layer and computed fresh."""
    from cosim.pendulum.defaults import _default_values, default_dmtp
    from cosim.physics.modal import _lateral_modes_cached
    from cosim.physics.tank import EllipticalTank

    tank = EllipticalTank()
    fresh = default_dmtp(tank, 0.6).as_dict()
    _default_values.cache_clear()
    assert _default_values("dmtp", tank, 0.6) == fresh  # computed, written
    _default_values.cache_clear()
    assert _default_values("dmtp", tank, 0.6) == fresh  # read back
    _lateral_modes_cached.cache_clear()
    a = _lateral_modes_cached(1.24, 0.9, 0.8, 3, 9.81, 1000.0, 24)
    _lateral_modes_cached.cache_clear()
    b = _lateral_modes_cached(1.24, 0.9, 0.8, 3, 9.81, 1000.0, 24)
    assert (a.modes[1].omega_radps == b.modes[1].omega_radps and
            (a.modes[0].surface_shape == b.modes[0].surface_shape).all())
