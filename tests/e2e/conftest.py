"""The end-to-end tests' shared pieces: a real service per test (see serving.py)."""

import sys
from pathlib import Path

import pytest

# The CLI tests build their logs with the unit tests' log makers (tests/unit/test_fitting.py): importable whether
# or not the unit tests were collected in the same run.
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "unit"))


@pytest.fixture()
def server(paper_policy_file, tmp_path):
    """A real ``hvacil serve`` of the paper policy, stopped after the test."""
    pytest.importorskip("httpx")
    pytest.importorskip("fastapi")
    pytest.importorskip("uvicorn")
    from serving import Server

    srv = Server(paper_policy_file, tmp_path / "state", tmp_path / "log.jsonl")
    yield srv
    if srv.process.poll() is None:
        srv.stop()
