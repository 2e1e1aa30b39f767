"""Runs the service on uvicorn: loopback unless told otherwise."""

from __future__ import annotations

import logging
from pathlib import Path

import uvicorn

from slam_bench.service.app import create_app
from slam_bench.service.settings import load_settings

__all__ = ["DEFAULT_HOST", "DEFAULT_PORT", "serve"]

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8080
GRACEFUL_S = 5  # open event streams must not hold a shutdown up


def serve(data: Path, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT) -> int:
    settings = load_settings(data)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s: %(message)s")
    app = create_app(settings)
    # proxy_headers with uvicorn's default forwarded_allow_ips (127.0.0.1): a reverse proxy on
    # this machine may set X-Forwarded-For/-Proto, nobody else can.
    uvicorn.run(
        app,
        host=host,
        port=port,
        server_header=False,
        proxy_headers=True,
        timeout_graceful_shutdown=GRACEFUL_S,
        log_level="info",
    )
    return 0
