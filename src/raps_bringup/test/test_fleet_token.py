"""``raps run --live --fleet-token-file FILE`` / ``RAPS_FLEET_TOKEN``: the token reaches every task server
through a parameter file only this user reads, never a command line (the goals it lets in and keeps out:
tests/test_live.py)."""
from __future__ import annotations

import stat

import pytest
import yaml

from raps_bringup.graph import fleet_token, graph_processes, live, service_live
from raps_bringup.run.options import RunOptions


def test_the_token_from_a_file_or_the_environment_and_refusals(tmp_path):
    path = tmp_path / "token"
    path.write_text("s3cret fleet\nignored\n")
    assert fleet_token.token_of(str(path), {}) == "s3cret fleet"
    assert fleet_token.token_of(None, {fleet_token.TOKEN_ENV: "from-env"}) == "from-env"
    assert fleet_token.token_of(None, {}) == ""
    (tmp_path / "empty").write_text("\n")
    for bad, environ, words in ((str(tmp_path / "missing"), {}, "cannot be read"),
                                (str(tmp_path / "empty"), {}, "is empty"),
                                (None, {fleet_token.TOKEN_ENV: "x" * 300}, "1..256 printable")):
        with pytest.raises(ValueError, match=words):
            fleet_token.token_of(bad, environ)


@pytest.mark.parametrize("composed", [None, "2"])
def test_task_servers_read_the_token_from_a_private_file_not_their_command_line(tmp_path, monkeypatch, composed):
    monkeypatch.setenv(fleet_token.TOKEN_ENV, "s3cret-fleet")
    args = RunOptions(live=True, vehicles=3, composed=composed)
    cfg = live.config_for(args, live.vehicles_of(args), tmp_path)
    token_file = tmp_path / fleet_token.PARAMS_NAME
    assert stat.S_IMODE(token_file.stat().st_mode) == 0o600
    assert yaml.safe_load(token_file.read_text()) == {"/**": {"ros__parameters": {"fleet_token": "s3cret-fleet"}}}
    processes = graph_processes.side_processes(cfg)
    assert len(processes) == (3 if composed is None else 2)
    for process in processes:
        assert "s3cret-fleet" not in " ".join(process.command)
        assert process.command.count(str(token_file)) == (1 if composed is None else len(
            [a for a in process.command if a == "--vehicle"]))


def test_the_service_vehicles_task_servers_take_the_token_too(tmp_path):
    token = tmp_path / "token"
    token.write_text("van-fleet\n")
    args = RunOptions(live=True, vehicle="service_van", vehicles=2, fleet_token_file=str(token))
    cfg = service_live.config_for(args, service_live.vehicles_of(args), tmp_path / "run")
    token_file = tmp_path / "run" / fleet_token.PARAMS_NAME
    assert yaml.safe_load(token_file.read_text()) == {"/**": {"ros__parameters": {"fleet_token": "van-fleet"}}}
    processes = graph_processes.side_processes(cfg)
    assert len(processes) == 2
    for process in processes:
        assert "van-fleet" not in " ".join(process.command) and str(token_file) in process.command
    with pytest.raises(ValueError, match="cannot be read"):
        service_live.config_for(RunOptions(live=True, vehicle="service_van", fleet_token_file=str(tmp_path / "no")),
                                service_live.vehicles_of(args), tmp_path / "run2")
