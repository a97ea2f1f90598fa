"""The fleet token of a live run: the shared secret every task server wants in a Task goal.

``raps run --live --fleet-token-file FILE`` (the file's first line) or the environment variable
``RAPS_FLEET_TOKEN`` gives it; never a command-line value, which any user of the machine sees in the
process list (``ps``, ``/proc/PID/cmdline``) and which a shell keeps in its history. The run writes it
into a parameter file of its own folder that only its user may read (mode 0600), and every task server
reads it from there (``fleet_token``, raps_fleet.task_server_node): the nodes' command lines name the
file, not the token. A goal without the token, or with another one, is rejected.
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Mapping

TOKEN_ENV = "RAPS_FLEET_TOKEN"
PARAMS_NAME = "fleet_token.yaml"
MAX_TOKEN_CHARS = 256


def _checked(token: str, where: str) -> str:
    if not token:
        raise ValueError(f"{where}: the fleet token is empty (give 1..{MAX_TOKEN_CHARS} printable characters)")
    if len(token) > MAX_TOKEN_CHARS or not token.isprintable():
        raise ValueError(f"{where}: the fleet token must be 1..{MAX_TOKEN_CHARS} printable characters "
                         f"(got {len(token)} characters)")
    return token


def token_of(token_file: str | None, environ: Mapping[str, str] = os.environ) -> str:
    """The run's fleet token ("" = none): the file's first line, else ``RAPS_FLEET_TOKEN``; ValueError
    naming the source if it is unreadable, empty or unprintable."""
    if token_file:
        try:
            lines = Path(token_file).read_text(encoding="utf-8").splitlines()
        except (OSError, UnicodeDecodeError) as err:
            raise ValueError(f"--fleet-token-file {token_file}: cannot be read ({err.__class__.__name__})") from None
        return _checked(lines[0].strip() if lines else "", f"--fleet-token-file {token_file}")
    value = environ.get(TOKEN_ENV)
    return "" if value is None else _checked(value.strip(), TOKEN_ENV)


def write_params(token: str, directory: Path) -> Path:
    """A parameter file giving every node ``fleet_token``, readable by this user only; its path."""
    import yaml
    path = directory / PARAMS_NAME
    directory.mkdir(parents=True, exist_ok=True)
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    with os.fdopen(fd, "w", encoding="utf-8") as f:
        yaml.safe_dump({"/**": {"ros__parameters": {"fleet_token": token}}}, f)
    os.chmod(path, 0o600)
    return path.resolve()
