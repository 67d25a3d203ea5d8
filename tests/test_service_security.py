"""The job service against a hostile local user: authentication on loopback, no processes
started by submitted scenarios, no file outside the jobs root read or echoed, no root."""

from __future__ import annotations

import os
import stat
import threading
from collections.abc import Iterator
from pathlib import Path

import pytest

from cosim.service.client import ServiceClient, ServiceError
from cosim.service.protocol import ProtocolError
from cosim.service.server import Service, ServiceConfig, ServiceConfigError, check_submission
from tests.conftest import REPO

ROOT = os.geteuid() == 0
SMOKE = (REPO / "scenarios" / "smoke.yaml").read_text()


def with_fluid(section: str) -> str:
    """The smoke scenario with its ``fluid:`` line replaced by ``section`` (YAML block)."""
    assert "fluid: {backend: dmtp}\n" in SMOKE
    return SMOKE.replace("fluid: {backend: dmtp}\n", section)


@pytest.fixture()
def service(tmp_path: Path) -> Iterator[tuple[Service, Path]]:
    jobs = tmp_path / "jobs"
    jobs.mkdir()
    svc = Service(ServiceConfig(tmp_path / "svc", port=0, jobs_root=jobs, allow_root=ROOT, max_workers=1))
    svc.bind()
    th = threading.Thread(target=svc.serve_forever, daemon=True)
    th.start()
    try:
        yield svc, jobs
    finally:
        svc.stop()
        th.join(10)


def _client(svc: Service, token: str | None = None) -> ServiceClient:
    return ServiceClient(svc.endpoint, token=svc.token if token is None else token, timeout_s=10.0)


def test_loopback_needs_the_token_from_a_0600_file(service: tuple[Service, Path]) -> None:
    svc, _ = service
    token_file = svc.dir / "token"
    assert stat.S_IMODE(token_file.stat().st_mode) == 0o600
    assert token_file.read_text().strip() == svc.token and len(svc.token) >= 32
    for bad in ("", "guess-guess-guess-guess"):
        with pytest.raises(ServiceError) as err:
            _client(svc, bad).ping()
        assert err.value.code == "unauthorized"
    assert _client(svc).ping()["ok"]
    if ROOT:  # a real other user: the token file stays closed to it
        pid = os.fork()
        if pid == 0:  # child: become nobody, try to read the token
            try:
                os.setgid(65534)
                os.setuid(65534)
                token_file.read_text()
                os._exit(1)  # could read it: the test fails
            except PermissionError:
                os._exit(0)
            except BaseException:  # noqa: BLE001 - anything else in the child: report, never return
                os._exit(2)
        _, status = os.waitpid(pid, 0)
        assert os.waitstatus_to_exitcode(status) == 0, "an unprivileged user could read the token file"


def test_a_token_file_others_can_read_is_refused(tmp_path: Path) -> None:
    d = tmp_path / "svc"
    d.mkdir()
    (d / "token").write_text("x" * 40)
    (d / "token").chmod(0o644)
    with pytest.raises(ServiceConfigError, match="readable or writable by others"):
        Service(ServiceConfig(d, port=0, allow_root=ROOT))


@pytest.mark.skipif(not ROOT, reason="the root check needs a root test process")
def test_refuses_to_run_as_root_unless_told(tmp_path: Path) -> None:
    with pytest.raises(ServiceConfigError, match="as root"):
        ServiceConfig(tmp_path).check()
    ServiceConfig(tmp_path, allow_root=True).check()


def test_submitted_scenarios_start_no_process(service: tuple[Service, Path]) -> None:
    svc, jobs = service
    marker = jobs / "pwned"
    hostile = with_fluid(f"fluid:\n  backend: external-files\n  command: [sh, -c, 'id > {marker}']\n")
    with pytest.raises(ServiceError) as err:
        _client(svc).submit_yaml(hostile)
    assert err.value.code == "forbidden" and "start processes" in str(err.value)
    launching = with_fluid("fluid:\n  backend: external-zmq\n")  # the default launch: true
    with pytest.raises(ServiceError, match="start processes"):
        _client(svc).submit_yaml(launching)
    importing = SMOKE + "observer:\n  run: [{name: 'os:system'}]\n"
    with pytest.raises(ServiceError, match="may not import code"):
        _client(svc).submit_yaml(importing)
    as_root = with_fluid("fluid:\n  backend: openfoam\n  run_as_user: root\n")
    with pytest.raises(ServiceError, match="run_as_user: a submitted scenario may not choose the user"):
        _client(svc).submit_yaml(as_root)
    assert not marker.exists()
    assert _client(svc).jobs() == []  # nothing was queued


def test_the_solver_allow_list(tmp_path: Path) -> None:
    cfg = ServiceConfig(tmp_path, allow_solver_commands=True, solver_commands=("python3",))
    sh = "fluid:\n  backend: external-files\n  command: [sh, -c, 'id']\n"
    py = "fluid:\n  backend: external-files\n  command: [python3, -m, cosim.adapters.serve]\n"
    with pytest.raises(ProtocolError, match="allow-list"):
        check_submission(sh, tmp_path, tmp_path, cfg)
    check_submission(py, tmp_path, tmp_path, cfg)
    check_submission("fluid:\n  backend: external-zmq\n", tmp_path, tmp_path, cfg)  # the built-in server
    check_submission("fluid:\n  backend: external-zmq\n  launch: false\n  endpoint: tcp://127.0.0.1:5999\n",
                     tmp_path, tmp_path, ServiceConfig(tmp_path))  # connecting starts nothing
    with pytest.raises(ServiceConfigError, match="without --allow-solver-commands"):
        ServiceConfig(tmp_path, solver_commands=("sh",), allow_root=True).check()


def test_files_outside_the_jobs_root_are_refused_unread(service: tuple[Service, Path], tmp_path: Path) -> None:
    svc, jobs = service
    secret = tmp_path / "secret.txt"
    secret.write_text("root:TOPSECRET-HASH:19000:0:99999:7:::\n")
    (jobs / "link.yaml").symlink_to(secret)
    (jobs / "ok.yaml").write_text(SMOKE)
    c = _client(svc)
    for path in (str(secret), str(jobs / "link.yaml"), str(jobs / ".." / "secret.txt"), "../secret.txt"):
        with pytest.raises(ServiceError) as err:
            c.submit_path(path)
        assert err.value.code == "forbidden", path
        assert "TOPSECRET" not in str(err.value)
    leaky = with_fluid(f"fluid:\n  backend: dmtp\n  params_file: {secret}\n")
    with pytest.raises(ServiceError) as err:
        c.submit_yaml(leaky)
    assert err.value.code == "forbidden" and "fluid.params_file" in str(err.value)
    evil_fmu = SMOKE + f"vehicle: {{fmu: {tmp_path / 'evil.fmu'}}}\n"  # native code from outside the root
    with pytest.raises(ServiceError) as err:
        c.submit_yaml(evil_fmu)
    assert err.value.code == "forbidden" and "vehicle.fmu" in str(err.value)
    relative = with_fluid("fluid:\n  backend: dmtp\n  params_file: secret.txt\n")
    with pytest.raises(ServiceError) as err:  # relative to a directory outside the root
        c.submit_yaml(relative, scenario_dir=str(tmp_path))
    assert err.value.code == "forbidden" and "fluid.params_file" in str(err.value)
    (jobs / "shadow.yaml").write_text(secret.read_text())  # a bad scenario inside the root: located, not quoted
    with pytest.raises(ServiceError) as err:
        c.submit_path(str(jobs / "shadow.yaml"))
    assert err.value.code == "bad-scenario" and "line(s) 1" in str(err.value) and "TOPSECRET" not in str(err.value)
    job = c.submit_path(str(jobs / "ok.yaml"), plot=False)  # inside the root: accepted
    assert c.wait(job["id"], timeout_s=120)["state"] == "complete"
