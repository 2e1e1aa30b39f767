"""The base of the config schema's models: a section of the YAML file, which refuses keys it
does not know (with a "did you mean") before pydantic checks their values, and keeps, of several
problems, the one its checks meet first (an entry's name, then the keys in the order of
problem_order), so that one line tells a file what it was told before the schema was
declarative. The value types every section uses are here too.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Annotated, Any, ClassVar

from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    ValidationError,
    ValidatorFunctionWrapHandler,
    model_validator,
)

from slam_bench.orchestration import config_values as v

__all__ = [
    "InFileOrder",
    "NonNegative",
    "OptStr",
    "PositiveFloat",
    "PositiveInt",
    "Section",
    "exactly_one",
]

PositiveInt = Annotated[int, BeforeValidator(v.positive_int)]
PositiveFloat = Annotated[float, BeforeValidator(v.positive_float)]
NonNegative = Annotated[float, BeforeValidator(v.non_negative)]
OptStr = Annotated[str | None, BeforeValidator(v.opt_str)]


class Section(BaseModel):
    """A mapping of the file: known keys only, checked before their values."""

    model_config = ConfigDict(extra="forbid", frozen=True, arbitrary_types_allowed=True)
    none_is_empty: ClassVar[bool] = True  # `limits:` with nothing under it is no limits

    @model_validator(mode="wrap")
    @classmethod
    def _checked(cls, data: Any, handler: ValidatorFunctionWrapHandler) -> Any:
        if data is None and cls.none_is_empty:
            data = {}
        section = v.mapping(data)
        cls.check_first(section)
        v.known_keys(section, tuple(cls.model_fields))
        section = cls.check_entry(section)
        try:
            return handler(section)
        except ValidationError as exc:
            order = cls.problem_order(section)
            raise (exc if order is None else v.first_problem(exc, order)) from None

    @classmethod
    def check_first(cls, data: dict[str, Any]) -> None:
        """Checks before the known-keys check (an entry's name, which every message names)."""

    @classmethod
    def check_entry(cls, data: dict[str, Any]) -> dict[str, Any]:
        """Checks across this section's keys, before their values."""
        return data

    @classmethod
    def problem_order(cls, data: dict[str, Any]) -> Sequence[str] | None:
        """The keys in the order their problems are told (one line tells the first);
        None: the order of the fields."""
        return None


class InFileOrder(Section):
    """A section whose keys are checked in the order the file gives them."""

    @classmethod
    def problem_order(cls, data: dict[str, Any]) -> Sequence[str] | None:
        return list(data)


def exactly_one(data: dict[str, Any], a: str, b: str) -> None:
    if (a in data) == (b in data):
        raise v.Invalid(f" needs exactly one of '{a}' or '{b}'")
