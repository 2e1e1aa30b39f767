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
    # X-Forwarded-For/-Proto only from the configured proxies (service.yaml trusted_proxies):
    # uvicorn's own default would trust them from loopback, where any local user (or a client
    # of a proxy that passes the header on) could name any address and so dodge the login
    # throttle, which is keyed on the client address.
    proxies = list(settings.trusted_proxies)
    uvicorn.run(
        app,
        host=host,
        port=port,
        server_header=False,
        proxy_headers=bool(proxies),
        forwarded_allow_ips=proxies or None,
        timeout_graceful_shutdown=GRACEFUL_S,
        log_level="info",
    )
    return 0
