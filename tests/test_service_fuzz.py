"""10,000 hostile frames at the job service, with and without its token: every one gets a
well-formed error or ok reply within 2 s, none an internal error, and the service stays small
and alive. The frames are generated from one seed (``SLOSH_TEST_SEED`` overrides it)."""

from __future__ import annotations

import json
import os
import random
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from cosim.service.client import ServiceClient
from tests.conftest import REPO
from tests.test_service import _start, _stop

N_FRAMES = 10_000
REPLY_WITHIN_S = 2.0
MAX_RSS_MB = 200.0
SMOKE = (REPO / "scenarios" / "smoke.yaml").read_text()
TYPES = ("ping", "submit", "jobs", "status", "cancel", "result")
FIELDS = ("v", "type", "token", "scenario_yaml", "scenario_path", "scenario_dir", "name", "plot", "state", "limit",
          "job_id")


def _value(rng: random.Random, depth: int = 0) -> object:
    """A JSON value of any type and size, now and then a pathological one."""
    kind = rng.randrange(12)
    if kind == 0:
        return None
    if kind == 1:
        return rng.choice([True, False])
    if kind == 2:
        return rng.choice([0, -1, 1, 2**63, -(2**70), 10**40, 7])
    if kind == 3:
        return rng.choice([0.5, -1e308, 1e-320, 3.0e9])
    if kind == 4:
        return "".join(chr(rng.randrange(0x20, 0x2FFF)) for _ in range(rng.randrange(0, 40)))
    if kind == 5:
        return rng.choice(["../../etc/shadow", "/etc/passwd", "x" * 70, "", "queued", "job-1", "\x00\x01"])
    if kind == 6 and depth < 3:
        return [_value(rng, depth + 1) for _ in range(rng.randrange(0, 4))]
    if kind == 7 and depth < 3:
        return {rng.choice(FIELDS): _value(rng, depth + 1) for _ in range(rng.randrange(0, 4))}
    if kind == 8:
        return "y" * rng.choice([513, 5000, 70_000])
    return rng.choice(TYPES)


def _yaml(rng: random.Random) -> str:
    """The smoke scenario mutated: lines dropped, doubled or cut, numbers bent, or a bomb."""
    lines = SMOKE.splitlines()
    kind = rng.randrange(8)
    if kind == 0:
        return "a: &a [x, x, x, x, x, x, x, x, x]\n" + "".join(
            f"{c}: &{c} [{', '.join(['*' + chr(ord(c) - 1)] * 9)}]\n" for c in "bcdefgh")
    if kind == 1:
        return "x:\n" + "".join("  " * i + "- \n" for i in range(1, 120))
    if kind == 2:
        return SMOKE.replace("stop_time_s: 6.0", f"stop_time_s: {rng.choice(['1e400', '-1', 'nan', '0', '9' * 50])}")
    if kind == 3:
        return bytes(rng.randrange(256) for _ in range(rng.randrange(1, 300))).decode("latin-1")
    for _ in range(rng.randrange(1, 6)):
        i = rng.randrange(len(lines))
        op = rng.randrange(4)
        if op == 0:
            del lines[i]
        elif op == 1:
            lines.insert(i, lines[i])
        elif op == 2:
            lines[i] = lines[i][: rng.randrange(len(lines[i]) + 1)]
        else:
            lines[i] = lines[i].replace(":", rng.choice([": !!python/object:os.system", ":: ", " : [", ": *x"]), 1)
    return "\n".join(lines) + "\n"


def _frames(seed: int, token: str) -> Iterator[bytes]:
    rng = random.Random(seed)
    for _ in range(N_FRAMES):
        kind = rng.randrange(10)
        if kind == 0:  # bytes
            yield bytes(rng.randrange(256) for _ in range(rng.randrange(0, 300)))
        elif kind == 1:  # broken JSON
            good = json.dumps({"v": 1, "type": rng.choice(TYPES), "token": token})
            yield good[: rng.randrange(len(good))].encode()
        elif kind == 2:  # pathological JSON
            yield rng.choice([b"[" * 100_000, b'{"v":' * 50_000, b"1" * 5000, b'{"v": 1e999999}', b'{"v": NaN}',
                              b'{"v": 1, "v": 2, "type": "ping"}', b'"ping"', b"null", b"\xef\xbb\xbf{}"])
        elif kind in (3, 4):  # a request of a known type with random fields, token or not
            msg: dict[str, object] = {"v": 1, "type": rng.choice(TYPES)}
            for _ in range(rng.randrange(0, 4)):
                msg[rng.choice(FIELDS)] = _value(rng)
            if rng.random() < 0.7:
                msg["token"] = token
            yield json.dumps(msg).encode()
        elif kind in (5, 6, 7):  # a submitted scenario, with the token
            msg = {"v": 1, "type": "submit", "token": token, "plot": False}
            if rng.random() < 0.8:
                msg["scenario_yaml"] = _yaml(rng)
            else:
                msg["scenario_path"] = rng.choice(["/etc/shadow", "../../../etc/passwd", "/proc/self/environ",
                                                   "/dev/zero", str(REPO / "scenarios"), "no/such.yaml"])
            if rng.random() < 0.2:
                msg["scenario_dir"] = rng.choice(["/", "/etc", "..", str(REPO)])
            yield json.dumps(msg).encode()
        elif kind == 8:  # the right shape with a wrong token
            yield json.dumps({"v": 1, "type": rng.choice(TYPES), "token": token[::-1], "job_id": "x"}).encode()
        else:  # large
            yield json.dumps({"v": 1, "type": "ping", "token": token,
                              "name": "z" * rng.choice([1000, 500_000, 1_100_000])}).encode()


def _rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    return float("nan")


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="reads the service's memory from /proc")
def test_ten_thousand_hostile_frames_get_clear_replies(tmp_path: Path) -> None:
    seed = int(os.environ.get("SLOSH_TEST_SEED", "20261217"))
    proc, client, _ = _start(tmp_path, workers=1)
    try:
        token = client.token
        assert token
        codes: dict[str, int] = {}
        slowest, accepted = 0.0, []
        for frame in _frames(seed, token):
            t0 = time.monotonic()
            reply = client.raw(frame, timeout_s=10.0)
            slowest = max(slowest, time.monotonic() - t0)
            assert reply.get("v") == 1 and isinstance(reply.get("ok"), bool), reply
            if reply["ok"]:
                codes["ok"] = codes.get("ok", 0) + 1
                if "job" in reply and reply["job"]["state"] in ("queued", "running"):
                    accepted.append(reply["job"]["id"])
                    client.cancel(reply["job"]["id"])  # a mutation that is still a scenario: do not run it
                continue
            codes[reply["code"]] = codes.get(reply["code"], 0) + 1
            assert reply["code"] != "internal", (frame[:200], reply)
            assert "root:" not in reply["error"] and "PATH=" not in reply["error"]  # no file content echoed
        rss = _rss_mb(proc.pid)
        print(f"service fuzz (seed {seed}): {N_FRAMES} frames, replies {codes}, slowest {slowest:.3f} s, "
              f"service RSS {rss:.0f} MB, {len(accepted)} accepted mutations cancelled")
        assert slowest < REPLY_WITHIN_S
        assert rss < MAX_RSS_MB
        assert proc.poll() is None and ServiceClient(client.endpoint, token=token).ping()["ok"]
        assert codes.get("unauthorized", 0) > 0 and codes.get("invalid-scenario", 0) + codes.get("invalid", 0) > 0
    finally:
        _stop(proc)
