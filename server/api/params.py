"""Path and query parameters as strict as the bodies: material names by the schema's pattern,
integers written in digits, numbers written as decimals. Python's ``int()`` and ``float()``
(pydantic's lax mode on a query string) would take ``3_2``, ``+32`` and `` 32``."""

from __future__ import annotations

import re
from typing import Annotated

from fastapi import Path
from pydantic import BeforeValidator
from pydantic_core import PydanticCustomError

from server.api.schemas import NAME_CHARS, NAME_EXAMPLE, NAME_PATTERN

_DIGITS = re.compile(r"-?[0-9]+")
_DECIMAL = re.compile(
    r"-?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?"
    r"|-?(?:nan|inf|infinity)",  # words pydantic then rejects as not finite
    re.IGNORECASE,
)


def _digits(value: object) -> object:
    if isinstance(value, str) and not _DIGITS.fullmatch(value):
        raise PydanticCustomError("int_parsing", "Input should be an integer written in digits")
    return value


def _decimal(value: object) -> object:
    if isinstance(value, str) and not _DECIMAL.fullmatch(value):
        raise PydanticCustomError("float_parsing", "Input should be a number written as a decimal")
    return value


Digits = BeforeValidator(_digits)
"""an integer query parameter is ``[-]digits``: ``Annotated[int, Query(...), Digits]`` (after
the ``Query``, whose bounds would otherwise not reach the schema)"""
Decimal = BeforeValidator(_decimal)
"""a number query parameter is ``[-]digits[.digits][e[+-]digits]`` (or nan / inf, which
``allow_inf_nan=False`` then rejects): ``Annotated[float, Query(...), Decimal]``"""
NamePath = Annotated[
    str,
    Path(
        min_length=1,
        max_length=NAME_CHARS,
        pattern=NAME_PATTERN,
        description="material name: 1-128 letters, digits, '_', '.', '-', starting with a "
        "letter or digit, without '..'",
        examples=[NAME_EXAMPLE],
    ),
]
