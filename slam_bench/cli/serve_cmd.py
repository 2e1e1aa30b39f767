"""`slam-bench serve --data DIR`: the testing service (web pages and JSON API) on loopback.

`--add-user NAME` (password from stdin, or asked twice on a terminal) and `--add-token NAME`
(prints a new API token) manage DIR/auth.json and exit; the running service sees the change.
"""

from __future__ import annotations

import argparse
import getpass
import sys
from pathlib import Path

from slam_bench.errors import ConfigError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--data",
        type=Path,
        required=True,
        help="the service's folder: library/, uploads/, jobs/, jobs.sqlite,"
        " service.yaml (settings), auth.json (users and tokens)",
    )
    parser.add_argument(
        "--host", default="127.0.0.1", help="address to bind (default 127.0.0.1: this machine only)"
    )
    parser.add_argument("--port", type=int, default=8080, help="port (default 8080)")
    parser.add_argument(
        "--add-user", metavar="NAME", help="add or change a user (password from stdin) and exit"
    )
    parser.add_argument(
        "--add-token", metavar="NAME", help="print a new API token acting as NAME and exit"
    )


def run(args: argparse.Namespace) -> int:
    if not 0 < args.port < 65536:
        raise ConfigError(f"--port {args.port}: must be 1..65535")
    data = args.data.resolve()
    if data.exists() and not data.is_dir():
        raise ConfigError(f"--data {data}: is not a folder")
    data.mkdir(parents=True, exist_ok=True)
    if args.add_user or args.add_token:
        from slam_bench.service.auth import Credentials

        creds = Credentials(data)
        if args.add_user:
            creds.add_user(args.add_user, _password())
            print(f"serve: user {args.add_user} saved in {creds.path}", file=sys.stderr)
        if args.add_token:
            print(creds.add_token(args.add_token))
        return 0
    from slam_bench.service.server import serve

    return serve(data, args.host, args.port)


def _password() -> str:
    if not sys.stdin.isatty():
        return sys.stdin.readline().rstrip("\n")
    first = getpass.getpass("password: ")
    if first != getpass.getpass("again: "):
        raise ConfigError("the two passwords differ")
    return first
