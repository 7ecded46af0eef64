"""A sweep on a real Dask cluster into a real S3-compatible store, all started by the test on
loopback: moto's server, ``dask scheduler`` and two ``dask worker`` processes, each worker in its own
empty working and temporary folder (no folder in common with the client or with each other).
The table must be the local run's; every process started here is stopped here."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from sortie.errors import OutputError
from sortie.runner.record.out_store import OutStore
from sortie.runner.studies.sweep import run_sweep
from sortie.runner.studies.sweep_file import parse_sweep
from tests.conftest import HANG_GUARD_S
from tests.runner.test_sweep_store import drop_sweep_text, without_timing

pytest.importorskip("moto.server", reason="moto[server] (a test dependency) is not installed")
pytest.importorskip("s3fs", reason="s3fs (a test dependency) is not installed")
distributed = pytest.importorskip("distributed")

BIN = Path(sys.executable).parent
FAKE_CREDENTIALS = {"AWS_ACCESS_KEY_ID": "sortie-test-key", "AWS_SECRET_ACCESS_KEY": "sortie-test-secret-value",
                    "AWS_DEFAULT_REGION": "us-east-1", "AWS_EC2_METADATA_DISABLED": "true"}


def _start(command: list[str], cwd: Path, env: dict, pattern: str, log: Path) -> tuple[subprocess.Popen, str]:
    """Start ``command`` and wait for the line of its log matching ``pattern``; (process, the match's group 1)."""
    cwd.mkdir(parents=True, exist_ok=True)
    with log.open("wb") as sink:
        process = subprocess.Popen(command, cwd=cwd, env=env, stdout=sink, stderr=subprocess.STDOUT)
    hung_after = time.monotonic() + HANG_GUARD_S
    while True:
        found = re.search(pattern, log.read_text(errors="replace"))
        if found:
            return process, found.group(1)
        assert process.poll() is None, f"{command[0]} ended: {log.read_text(errors='replace')[-2000:]}"
        assert time.monotonic() < hung_after, f"{command[0]} did not start in {HANG_GUARD_S:g} s"
        time.sleep(0.05)


def _stop(processes: list[subprocess.Popen]) -> None:
    for process in processes:
        if process.poll() is None:
            process.terminate()
    for process in processes:
        try:
            process.wait(timeout=30)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


@pytest.fixture(scope="module")
def s3_endpoint(tmp_path_factory):
    """moto's S3 server on 127.0.0.1 (a free port it picks), with a bucket; its endpoint URL."""
    folder = tmp_path_factory.mktemp("moto")
    env = {**os.environ, **FAKE_CREDENTIALS}
    process, endpoint = _start([str(BIN / "moto_server"), "-H", "127.0.0.1", "-p", "0"], folder, env,
                               r"Running on (http://127\.0\.0\.1:\d+)", folder / "moto.log")
    try:
        yield endpoint
    finally:
        _stop([process])


@pytest.fixture
def s3_env(s3_endpoint, monkeypatch):
    """This process reaches the moto server as S3 through the usual environment variables."""
    import fsspec

    for name, value in {**FAKE_CREDENTIALS, "AWS_ENDPOINT_URL": s3_endpoint}.items():
        monkeypatch.setenv(name, value)
    fsspec.filesystem("s3").clear_instance_cache()
    fs = fsspec.filesystem("s3", skip_instance_cache=True)
    if not fs.exists("sortie-test"):
        fs.mkdir("sortie-test")
    yield fsspec.filesystem("s3", skip_instance_cache=True)
    fsspec.filesystem("s3").clear_instance_cache()


@pytest.mark.slow  # 65 s and 126 s measured on the loaded 2-core machine: processes started and stopped
@pytest.mark.jsbsim
def test_a_sweep_on_a_dask_cluster_into_s3_gives_the_local_table(s3_env, s3_endpoint, tmp_path):
    local = run_sweep(parse_sweep(drop_sweep_text(6)), tmp_path / "local", workers=2, plot=False)
    env = {**os.environ, **FAKE_CREDENTIALS, "AWS_ENDPOINT_URL": s3_endpoint, "DASK_DISTRIBUTED__WORKER__DAEMON": "False"}
    started = []
    try:
        scheduler, address = _start([str(BIN / "dask"), "scheduler", "--host", "127.0.0.1", "--port", "0",
                                     "--no-dashboard"], tmp_path / "scheduler", env,
                                    r"Scheduler at:\s+(tcp://127\.0\.0\.1:\d+)", tmp_path / "scheduler.log")
        started.append(scheduler)
        for name in ("worker-1", "worker-2"):
            home = tmp_path / name  # its own empty folder: its working directory and its TMPDIR
            worker, _ = _start([str(BIN / "dask"), "worker", address, "--nthreads", "1", "--nworkers", "1",
                                "--no-dashboard", "--host", "127.0.0.1", "--local-directory", str(home / "dask")],
                               home, {**env, "TMPDIR": str(home)}, r"(Registered to)", tmp_path / f"{name}.log")
            started.append(worker)
        with distributed.Client(address, set_as_default=False, timeout="60s") as client:
            client.wait_for_workers(2, timeout=HANG_GUARD_S)
            stored = run_sweep(parse_sweep(drop_sweep_text(6)), "s3://sortie-test/sweeps", dask_address=client,
                               plot=False)
            # each worker flew cases in its own folder: each has left nothing there but Dask's own
            flown_by = client.run(lambda: os.getcwd())
            # --resume from the store: every case.json is read back from S3, nothing flies again
            resumed = run_sweep(parse_sweep(drop_sweep_text(6)), "s3://sortie-test/sweeps", dask_address=client,
                                plot=False, resume=True)
    finally:
        _stop(started)
    pd.testing.assert_frame_equal(without_timing(stored.table), without_timing(local.table))
    assert resumed.record.resumed_cases == 6
    pd.testing.assert_frame_equal(resumed.table, stored.table)
    assert len(set(flown_by.values())) == 2
    for name in ("worker-1", "worker-2"):
        assert sorted(p.name for p in (tmp_path / name).iterdir()) == ["dask"]
    with s3_env.open("sortie-test/sweeps/drop/results.parquet", "rb") as file:
        pd.testing.assert_frame_equal(pd.read_parquet(file), stored.table)
    for case in stored.table["name"]:
        assert s3_env.exists(f"sortie-test/sweeps/drop/cases/{case}/trace.parquet")
        assert s3_env.exists(f"sortie-test/sweeps/drop/cases/{case}/case.json")
    record = s3_env.cat("sortie-test/sweeps/drop/sweep.json").decode()
    assert FAKE_CREDENTIALS["AWS_SECRET_ACCESS_KEY"] not in record and FAKE_CREDENTIALS["AWS_ACCESS_KEY_ID"] not in record
    assert json.loads(record)["status_counts"] == {"completed": 6}


def test_a_bucket_that_does_not_exist_is_a_one_line_error(s3_env):
    with pytest.raises(OutputError) as caught:
        OutStore("s3://no-such-bucket/sweeps").check_writable()
    message = str(caught.value)
    assert message.startswith("--out: value 's3://no-such-bucket/sweeps': cannot write to the store")
    assert "bucket does not exist" in message and "\n" not in message


def test_missing_credentials_are_a_one_line_error(s3_env, monkeypatch, tmp_path):
    import fsspec

    for name in ("AWS_ACCESS_KEY_ID", "AWS_SECRET_ACCESS_KEY"):
        monkeypatch.delenv(name)
    monkeypatch.setenv("AWS_SHARED_CREDENTIALS_FILE", str(tmp_path / "none"))
    monkeypatch.setenv("AWS_CONFIG_FILE", str(tmp_path / "none"))
    fsspec.filesystem("s3").clear_instance_cache()
    with pytest.raises(OutputError, match=r"cannot write to the store \(NoCredentialsError: Unable to locate "
                                          r"credentials\); expected .* credentials that may write to it"):
        OutStore("s3://sortie-test/sweeps").check_writable()
