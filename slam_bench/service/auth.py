"""Who may change things: users with passwords (argon2id hashes) and API tokens.

DIR/auth.json (mode 0600) holds `{"users": {name: argon2 hash}, "tokens": {sha256: name}}`.
Passwords are hashed with argon2-cffi's defaults (argon2id); API tokens are 32 random bytes,
so a plain SHA-256 of them is enough to store and is cheap to check on every request.
The session cookie's signing key is DIR/session.key (0600), made once.
"""

from __future__ import annotations

import hashlib
import hmac
import json
import secrets
import threading
import time
from pathlib import Path

from argon2 import PasswordHasher
from argon2.exceptions import InvalidHashError, VerificationError

from slam_bench.errors import ConfigError
from slam_bench.results import atomic
from slam_bench.service.paths import check_name

__all__ = [
    "AUTH_FILE",
    "SESSION_KEY_FILE",
    "Credentials",
    "LoginThrottle",
    "session_key",
    "new_csrf_token",
    "same_token",
]

AUTH_FILE = "auth.json"
SESSION_KEY_FILE = "session.key"
_HASHER = PasswordHasher()
# Checked when the user does not exist, so a wrong name costs as long as a wrong password.
_DUMMY_HASH = _HASHER.hash("not a password of anyone")


def _write_private(path: Path, data: bytes) -> None:
    atomic.write_bytes(path, data, mode=0o600)


class Credentials:
    """The users and tokens of DIR/auth.json, reloaded when the file changes."""

    def __init__(self, data: Path) -> None:
        self.path = Path(data) / AUTH_FILE
        self._lock = threading.Lock()
        self._mtime: float | None = None
        self._users: dict[str, str] = {}
        self._tokens: dict[str, str] = {}
        self._load()

    def _load(self) -> None:
        try:
            mtime = self.path.stat().st_mtime
        except FileNotFoundError:
            self._users, self._tokens, self._mtime = {}, {}, None
            return
        if mtime == self._mtime:
            return
        try:
            doc = json.loads(self.path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise ConfigError(f"{self.path}: unreadable credentials ({exc})") from None
        self._users = dict(doc.get("users") or {})
        self._tokens = dict(doc.get("tokens") or {})
        self._mtime = mtime

    def _save(self) -> None:
        doc = {"users": self._users, "tokens": self._tokens}
        _write_private(self.path, json.dumps(doc, indent=1, sort_keys=True).encode())
        self._mtime = self.path.stat().st_mtime

    def add_user(self, name: str, password: str) -> None:
        check_name(name, "user name")
        if len(password) < 8:
            raise ConfigError("password must have at least 8 characters")
        with self._lock:
            self._load()
            self._users[name] = _HASHER.hash(password)
            self._save()

    def add_token(self, name: str) -> str:
        """A new API token acting as user `name`; only its hash is kept."""
        check_name(name, "token owner")
        token = secrets.token_urlsafe(32)
        with self._lock:
            self._load()
            self._tokens[_digest(token)] = name
            self._save()
        return token

    def check_password(self, name: str, password: str) -> bool:
        with self._lock:
            self._load()
            stored = self._users.get(name)
        try:
            ok = _HASHER.verify(stored or _DUMMY_HASH, password)
        except (VerificationError, InvalidHashError):
            return False
        return ok and stored is not None

    def token_user(self, token: str) -> str | None:
        with self._lock:
            self._load()
            return self._tokens.get(_digest(token))

    def has_users(self) -> bool:
        with self._lock:
            self._load()
            return bool(self._users or self._tokens)


class LoginThrottle:
    """At most `attempts` failed logins per (client address, user name) in `window_s`; then
    that pair waits out the window (429). Keyed on both, so nobody can lock a user out from
    elsewhere; in memory, so a restart forgets (argon2's cost is the other brake)."""

    def __init__(self, attempts: int = 5, window_s: float = 300.0) -> None:
        self.attempts, self.window_s = attempts, window_s
        self._failures: dict[tuple[str, str], list[float]] = {}
        self._lock = threading.Lock()

    def _recent(self, key: tuple[str, str], now: float) -> list[float]:
        kept = [t for t in self._failures.get(key, []) if now - t < self.window_s]
        if kept:
            self._failures[key] = kept
        else:
            self._failures.pop(key, None)
        return kept

    def blocked(self, client: str, user: str) -> bool:
        with self._lock:
            return len(self._recent((client, user), time.monotonic())) >= self.attempts

    def failed(self, client: str, user: str) -> None:
        with self._lock:
            now = time.monotonic()
            self._failures[(client, user)] = [*self._recent((client, user), now), now]

    def succeeded(self, client: str, user: str) -> None:
        with self._lock:
            self._failures.pop((client, user), None)


def _digest(token: str) -> str:
    return hashlib.sha256(token.encode("utf-8", "surrogatepass")).hexdigest()


def session_key(data: Path) -> str:
    """The signing key of session cookies, made on first start and kept (0600)."""
    path = Path(data) / SESSION_KEY_FILE
    try:
        return path.read_text(encoding="ascii").strip()
    except FileNotFoundError:
        key = secrets.token_urlsafe(48)
        _write_private(path, key.encode())
        return key


def new_csrf_token() -> str:
    return secrets.token_urlsafe(32)


def same_token(a: str | None, b: str | None) -> bool:
    return bool(a) and bool(b) and hmac.compare_digest(str(a), str(b))
