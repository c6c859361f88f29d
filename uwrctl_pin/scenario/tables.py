"""The one reader of TOML tables: numbers, vectors, strings, and unknown keys named.

Every section of a scenario, a sweep spec and a gains file reads its tables through these:
a number is a finite float (a TOML number, or an arithmetic string on ``pi`` evaluated with
bounded work), an unknown key is named with the nearest valid one and the list of valid
ones (:func:`check_keys`), a wrong type names the key and the value.
"""

from __future__ import annotations

import ast
import difflib
import math
import operator
import re
from collections.abc import Callable, Collection
from typing import Any

from .. import limits
from ..exceptions import ScenarioError, UwrctlError

__all__ = ["number", "vector", "string", "table", "check_keys", "nearest_hint"]


def nearest_hint(key: str, allowed: Collection[str]) -> str:
    """``" (did you mean 'x'?)"`` for the closest valid key, or ``""`` when none is close."""
    close = difflib.get_close_matches(str(key), sorted(map(str, allowed)), n=1, cutoff=0.6)
    return f" (did you mean '{close[0]}'?)" if close else ""


def check_keys(data: dict, allowed: Collection[str], where: str, source: str = "",
               error: type[UwrctlError] = ScenarioError, allowed_label: str | None = None
               ) -> None:
    """Refuse a key of ``data`` not in ``allowed``: ``<source>: unknown key '<where>.<key>'``.

    The message gives the nearest valid key and every valid one. ``where`` is the table's
    dotted name (``water``, ``plant.foot``, ...); ``error`` the class to raise.
    """
    unknown = sorted(set(data) - set(allowed))
    if unknown:
        prefix = f"{source}: " if source else ""
        label = allowed_label if allowed_label is not None else f"allowed in [{where}]"
        raise error(f"{prefix}unknown key '{where}.{unknown[0]}'"
                    f"{nearest_hint(unknown[0], allowed)}; {label}: "
                    f"{', '.join(sorted(map(str, allowed)))}")


_BINARY: dict[type[ast.operator], Callable[[Any, Any], Any]] = {
    ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
    ast.Div: operator.truediv, ast.Pow: operator.pow}
_UNARY: dict[type[ast.unaryop], Callable[[Any], Any]] = {
    ast.USub: operator.neg, ast.UAdd: operator.pos}


def number(value: Any, key: str) -> float:
    """A finite float from a TOML number or an arithmetic string on pi (bounded work)."""
    if isinstance(value, bool):
        raise ScenarioError(f"scenario key '{key}' must be a number, got {value!r}")
    if isinstance(value, int | float):
        try:
            number = float(value)
        except OverflowError:
            raise ScenarioError(f"scenario key '{key}': {str(value)[:20]}... is too large "
                                f"for a float") from None
    elif isinstance(value, str):
        if len(value) > limits.MAX_NUMBER_TEXT:
            raise ScenarioError(f"scenario key '{key}': the number string is "
                                f"{len(value)} characters long, more than the limit "
                                f"{limits.MAX_NUMBER_TEXT}")
        try:
            number = _evaluate(ast.parse(value.strip(), mode="eval").body)
        except (SyntaxError, ValueError, ZeroDivisionError, TypeError, OverflowError,
                RecursionError, MemoryError) as exc:
            raise ScenarioError(
                f"scenario key '{key}': cannot read {value!r} as a number ({exc})"
            ) from None
    else:
        raise ScenarioError(f"scenario key '{key}' must be a number, "
                            f"got {type(value).__name__}")
    if not math.isfinite(number):
        raise ScenarioError(f"scenario key '{key}' must be finite, got {value!r}")
    return number


def _evaluate(node: ast.AST) -> float:
    """Float arithmetic on numbers and pi; every step is O(1) and stays finite and real."""
    if isinstance(node, ast.Constant) and isinstance(node.value, int | float) \
            and not isinstance(node.value, bool):
        value = float(node.value)  # OverflowError for an integer beyond a float
    elif isinstance(node, ast.Name) and node.id == "pi":
        value = math.pi
    elif isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
        left, right = _evaluate(node.left), _evaluate(node.right)
        if isinstance(node.op, ast.Pow):
            if abs(right) > limits.MAX_EXPONENT:
                raise ValueError(f"exponent {right:g} is beyond +-{limits.MAX_EXPONENT}")
            if left < 0 and right != int(right):
                raise ValueError("a negative number to a fractional power is not real")
            if left == 0 and right < 0:
                raise ZeroDivisionError("0 to a negative power")
        value = _BINARY[type(node.op)](left, right)
    elif isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
        value = _UNARY[type(node.op)](_evaluate(node.operand))
    else:
        raise ValueError("only numbers, pi and + - * / ** are allowed")
    if not (isinstance(value, float) and math.isfinite(value)):
        raise OverflowError("the result is not a finite real number")
    return value


def vector(value: Any, key: str) -> list[float]:
    """A list of finite floats (one number is a list of one)."""
    if isinstance(value, list):
        return [number(x, f"{key}[{i}]") for i, x in enumerate(value)]
    return [number(value, key)]


def table(data: dict, key: str, allowed: set[str],
          required: set[str] | frozenset[str] = frozenset()) -> dict:
    """``data`` if it is a table of ``allowed`` keys holding the ``required`` ones."""
    if not isinstance(data, dict):
        raise ScenarioError(f"scenario key '{key}' must be a table, got {type(data).__name__}")
    unknown = sorted(set(data) - allowed)
    if unknown:
        raise ScenarioError(
            f"unknown scenario key '{key + '.' if key else ''}{unknown[0]}'"
            f"{nearest_hint(unknown[0], allowed)}; "
            f"allowed in [{key or 'top level'}]: {', '.join(sorted(allowed))}"
        )
    missing = sorted(required - set(data))
    if missing:
        raise ScenarioError(f"scenario is missing required key '{key}.{missing[0]}'")
    return data


def string(value: Any, key: str) -> str:
    """``value`` if it is a string."""
    if not isinstance(value, str):
        raise ScenarioError(f"scenario key '{key}' must be a string, got {value!r}")
    return value


#: A scenario's name: it names its output folder (``results/<name>-<controller>``), so one
#: harmless path component: letters, digits, ``-``, ``_`` and ``.``, not starting with a
#: dot, at most 100 characters (no separator, no ``..``, no newline, never absolute).
NAME_PATTERN = re.compile(r"[A-Za-z0-9_-][A-Za-z0-9._-]{0,99}")


def name(value: Any, key: str = "name", source: str = "") -> str:
    """``value`` if it is a string that can name a folder (:data:`NAME_PATTERN`)."""
    text = string(value, key)
    if not NAME_PATTERN.fullmatch(text):
        where = f"{source}: " if source else ""
        raise ScenarioError(
            f"{where}scenario key '{key}' must be letters, digits, '-', '_' or '.' (not "
            f"starting with '.', at most 100 characters): it names the output folder; got "
            f"{text!r:.120}")
    return text
