"""The config's value checks, as pydantic validators, and the one place where pydantic's
ValidationError becomes the project's one-line ConfigError.

A check raises `Invalid`: a PydanticCustomError whose context holds the message's words before
and after the key path (`before` + `sequences[1] (s).synthetic` + `after`), because pydantic
knows the path only once the error has bubbled up to the top of the document.
"""

from __future__ import annotations

import difflib
import math
import os
import re
import shlex
import shutil
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from pydantic import ValidationError, ValidationInfo
from pydantic_core import InitErrorDetails, PydanticCustomError

from slam_bench.core.input_files import check_input
from slam_bench.errors import ConfigError

ERROR_TYPE = "slam_bench_config"
# Used as a folder name. fullmatch, not `$`: `$` also matches before a trailing newline.
NAME_RE = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*")
# A name becomes a folder and a part of file names (e.g. `<algorithm>.png` in the report), whose
# length the file system caps (255 bytes a component); 64 also keeps report tables readable.
NAME_MAX_LEN = 64
NAMED_LISTS = ("sequences", "algorithms")  # their entries are named `[i] (name)` in messages


def Invalid(
    after: str, before: str = "", *, whole: bool = False, key: str | None = None
) -> PydanticCustomError:
    """`whole`: the message names its keys itself (checks across keys, run at the top);
    `key`: the problem is that of this key of the mapping being checked (a check run before
    pydantic reaches the key's own)."""
    return PydanticCustomError(
        ERROR_TYPE,
        "{before}{after}",
        {"before": before, "after": after, "whole": whole, "key": key},
    )


# ---------------------------------------------------------------------------------------------
# From pydantic's errors to one line


def config_error(exc: ValidationError, data: Any, label: str) -> ConfigError:
    """The first problem, as `<file>: <key path> <problem>` (each section keeps only its first:
    first_problem)."""
    first = exc.errors(include_url=False)[0]
    loc = tuple(first["loc"])
    ctx = first.get("ctx") or {}
    if first["type"] == ERROR_TYPE:
        if ctx.get("whole"):
            return ConfigError(f"{label}: {ctx['after']}")
        if ctx.get("key") is not None:
            loc += (ctx["key"],)
        return ConfigError(f"{label}: {ctx['before']}{where(loc, data)}{ctx['after']}")
    # pydantic's own checks, behind ours (a required key, an unknown key and every value's
    # type are checked by the section before pydantic sees them)
    return ConfigError(f"{label}: {where(loc, data)}: {first['msg']}")


def first_problem(exc: ValidationError, order: Sequence[Any]) -> ValidationError:
    """Only the problem of the key that comes first in `order` (a problem of the mapping as a
    whole before any; one key's problems in pydantic's order), so that one line tells the
    problem that the section's checks meet first."""
    rank = {key: i for i, key in enumerate(order)}
    errors = exc.errors(include_url=False)
    first = min(errors, key=lambda e: rank.get(e["loc"][0], len(rank)) if e["loc"] else -1)
    detail: InitErrorDetails = {
        "type": PydanticCustomError(first["type"], first["msg"], first.get("ctx")),
        "loc": first["loc"],
        "input": first["input"],
    }
    return ValidationError.from_exception_data(exc.title, [detail])


def where(loc: tuple[Any, ...], data: Any) -> str:
    """`sequences[1] (s).synthetic`: list entries by index and, once it is a valid one, name."""
    if not loc:
        return "top level"
    out = ""
    node = data
    for i, part in enumerate(loc):
        if isinstance(part, int):
            out += f"[{part}]"
            item = node[part] if isinstance(node, list) and part < len(node) else None
            shorthand = isinstance(item, str) and loc[i - 1 : i] == ("algorithms",)
            name = item if shorthand else _get(item, "name")
            named = i > 0 and loc[i - 1] in NAMED_LISTS and loc[i + 1 : i + 2] != ("name",)
            if named and isinstance(name, str) and _valid_name(name):
                out += f" ({name})"
            node = item
        else:
            out += f".{part}" if out else str(part)
            node = _get(node, part)
    return out


def _get(node: Any, key: Any) -> Any:
    return node.get(key) if isinstance(node, dict) else None


def _valid_name(name: str) -> bool:
    return len(name) <= NAME_MAX_LEN and NAME_RE.fullmatch(name) is not None


def cli_check(check: Callable[[Any], Any], value: Any, where: str, flag: str) -> Any:
    """A command-line flag checked by its key's own check, with the same words."""
    try:
        return check(value)
    except PydanticCustomError as exc:
        ctx = exc.context or {}
        raise ConfigError(f"{where}: {ctx['before']}{flag}{ctx['after']}") from None


# ---------------------------------------------------------------------------------------------
# Keys and kinds


def known_keys(section: Any, allowed: Sequence[str]) -> None:
    for key in section:
        if key not in allowed:
            raise Invalid(suggest(str(key), allowed), before=f"unknown key '{key}' in ")


def suggest(word: str, choices: Sequence[str]) -> str:
    close = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.6)
    return f" (did you mean '{close[0]}'?)" if close else ""


def mapping(value: Any) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise Invalid(f" must be a mapping, got {kind(value)}")
    return value


def kind(value: Any) -> str:
    if value is None:
        return "nothing"
    return {
        list: "a list",
        str: "a string",
        bool: "a boolean",
        int: "an integer",
        float: "a number",
        dict: "a mapping",
    }.get(type(value), type(value).__name__)


def non_empty_list(section: str) -> Callable[[Any], list[Any]]:
    def check(value: Any) -> list[Any]:
        if not isinstance(value, list) or not value:
            raise Invalid(f"'{section}' must be a non-empty list", whole=True)
        return value

    return check


def name(value: Any, reserved: Callable[[str], bool] | None = None) -> str:
    """`reserved`: names the results folder itself uses beside the sequence folders."""
    if isinstance(value, str) and len(value) > NAME_MAX_LEN:
        raise Invalid(
            f" is {len(value)} characters long, more than {NAME_MAX_LEN} (it becomes a folder name)"
        )
    if not isinstance(value, str) or not NAME_RE.fullmatch(value):
        raise Invalid(
            f" {value!r} must be letters, digits, '_', '-' or '.' (it becomes a folder name)"
        )
    if reserved is not None and reserved(value):
        from slam_bench.results import layout

        raise Invalid(
            f" {value!r} is reserved: the results folder holds"
            f" {', '.join(sorted(layout.RESERVED_TOP_LEVEL))} beside the sequence folders"
        )
    return value


def named_entry(entry: dict[str, Any], reserved: Callable[[str], bool] | None = None) -> None:
    """An entry of `sequences:` or `algorithms:` is named before anything else is checked, so
    that every other message can name it."""
    if "name" not in entry:
        raise Invalid(" is missing 'name'")
    at_key("name", lambda x: name(x, reserved), entry["name"])


def at_key(key: str, check: Callable[[Any], Any], value: Any) -> Any:
    """`check` of one key's value, run by the check of the mapping that holds it (before
    pydantic reaches the key), its message still naming the key."""
    try:
        return check(value)
    except PydanticCustomError as exc:
        ctx = exc.context or {}
        raise Invalid(ctx["after"], ctx["before"], key=key) from None


def unique(names: list[str], section: str) -> None:
    seen: set[str] = set()
    for n in names:
        if n in seen:
            raise Invalid(f"duplicate name '{n}' in {section}", whole=True)
        seen.add(n)


# ---------------------------------------------------------------------------------------------
# Numbers and words


def positive_int(value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise Invalid(f" must be a positive integer, got {value!r}")
    return value


def int_in(lo: int, hi: int) -> Callable[[Any], int]:
    def check(value: Any) -> int:
        if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
            raise Invalid(f" must be an integer in {lo}..{hi}, got {value!r}")
        return value

    return check


def number(value: Any) -> float:
    """Finite: no rate, gap, offset or limit of this config means anything as NaN or inf."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise Invalid(f" must be a number, got {kind(value)} {value!r}")
    if not math.isfinite(value):
        raise Invalid(f" must be a finite number, got {value!r}")
    return float(value)


def positive_float(value: Any) -> float:
    v = number(value)
    if not v > 0:
        raise Invalid(f" must be > 0, got {value!r}")
    return v


def non_negative(value: Any) -> float:
    v = number(value)
    if v < 0:
        raise Invalid(f" must be >= 0, got {value!r}")
    return v


def choice(choices: Sequence[str] | Callable[[], Sequence[str]]) -> Callable[[Any], str]:
    """`choices` may be a function, for lists that cost an import to know."""

    def check(value: Any) -> str:
        known = tuple(choices() if callable(choices) else choices)
        if value not in known:
            raise Invalid(
                f" must be one of {', '.join(known)}, got {value!r}{suggest(str(value), known)}"
            )
        return value

    return check


def opt_str(value: Any) -> str | None:
    if value is None:
        return None
    if not isinstance(value, str) or not value:
        raise Invalid(f" must be a non-empty string, got {value!r}")
    return value


def str_map(allowed: Sequence[str] | None, coerce: bool = False) -> Callable[[Any], dict[str, str]]:
    """A mapping of non-empty strings; `coerce`: numbers and booleans become their text (env)."""

    def check(value: Any) -> dict[str, str]:
        if value is None:
            return {}
        section = mapping(value)
        if allowed is not None:
            known_keys(section, allowed)
        out: dict[str, str] = {}
        for k, v in section.items():
            if coerce and isinstance(v, (int, float, bool)):
                v = str(v).lower() if isinstance(v, bool) else str(v)
            if not isinstance(k, str) or not isinstance(v, str) or not v:
                raise Invalid(f".{k} must be a non-empty string, got {v!r}")
            out[k] = v
        return out

    return check


# ---------------------------------------------------------------------------------------------
# Files and programs (relative to the config file: the validation context's `base_dir`)


def base_dir(info: ValidationInfo) -> Path:
    context = info.context or {}
    return Path(context.get("base_dir") or Path.cwd())


def existing_path(value: Any, base: Path, allow_dir: bool = True) -> Path:
    if isinstance(value, Path):
        value = str(value)
    if not isinstance(value, str) or not value:
        raise Invalid(f" must be a path string, got {value!r}")
    p = Path(os.path.expanduser(value))
    p = p if p.is_absolute() else base / p
    if not p.exists():
        raise Invalid(f": '{value}' does not exist ({p})")
    try:  # a FIFO would block the reader that opens it, later and silently
        check_input(p, "input", allow_dir=allow_dir, error=ConfigError)
    except ConfigError as exc:
        raise Invalid(f": {exc}") from None
    return p


def command(value: Any, base: Path) -> list[str]:
    if isinstance(value, str):
        argv = shlex.split(value)
    elif isinstance(value, list) and all(isinstance(a, (str, int, float)) for a in value):
        argv = [str(a) for a in value]
    else:
        raise Invalid(" must be a list of strings (argv) or a string")
    if not argv:
        raise Invalid(" is empty")
    exe = argv[0]
    if "/" in exe:
        p = Path(os.path.expanduser(exe))
        p = p if p.is_absolute() else base / p
        if not p.is_file():
            raise Invalid(f": executable '{exe}' not found ({p})")
        if not os.access(p, os.X_OK):
            raise Invalid(f": '{exe}' is not executable ({p})")
        argv[0] = str(p)
    elif shutil.which(exe) is None:
        raise Invalid(f": executable '{exe}' not found on PATH")
    return argv


DASK_SCHEMES = ("tcp", "tls", "ws", "wss", "ucx")  # distributed's network schemes
SCHEDULER_RE = re.compile(
    rf"^(?:(?:{'|'.join(DASK_SCHEMES)})://)?(?:[A-Za-z0-9](?:[A-Za-z0-9.-]*[A-Za-z0-9])?"
    r"|\[[0-9A-Fa-f:.]+\]):(?P<port>[0-9]{1,5})\Z"
)


def scheduler(value: Any) -> str | None:
    """A Dask address, `[scheme://]host:port`: checked here because distributed answers a
    malformed one with a bare ValueError, or a 20 s connect timeout for port 99999."""
    address = opt_str(value)
    if address is None:
        return None
    m = SCHEDULER_RE.match(address)
    if m is None or not 1 <= int(m.group("port")) <= 65535:
        raise Invalid(
            f" {address!r} is not a Dask scheduler address"
            f" ([{'|'.join(DASK_SCHEMES)}://]host:port, port 1..65535, e.g. tcp://10.0.0.5:8786)"
        )
    return address


def one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())
