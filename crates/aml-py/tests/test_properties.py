"""Property tests: any value Python can give AML comes back unchanged, and anything else
(values, programs) gives an exception, never a crash."""

from __future__ import annotations

import io
import math
from collections.abc import Iterator
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import aml

INT64 = st.integers(min_value=-(2**63), max_value=2**63 - 1)
SCALARS = st.one_of(INT64, st.booleans(), st.floats(allow_nan=False), st.text(max_size=20))
VALUES = st.recursive(SCALARS, lambda inner: st.one_of(st.lists(inner, max_size=5), st.tuples(inner, inner)), max_leaves=30)
NOT_VALUES = st.one_of(
    st.none(),
    st.binary(max_size=5),
    st.dictionaries(st.text(max_size=3), INT64, max_size=2),
    st.complex_numbers(allow_nan=False),
    st.sets(INT64, max_size=2),
    st.integers(min_value=2**63),
)

SETTINGS = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


def normal(value: Any) -> Any:
    """What AML gives back for a Python value: bools as 0/1, sequences as tuples."""
    if isinstance(value, bool):
        return int(value)
    if isinstance(value, (list, tuple)):
        return tuple(normal(v) for v in value)
    return value


def same(a: Any, b: Any) -> bool:
    if isinstance(a, tuple) and isinstance(b, tuple):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (math.isinf(a) and a == b)
    return type(a) is type(b) and a == b


@pytest.fixture(scope="module")
def quiet_shell() -> Iterator[aml.Shell]:
    with aml.Shell(output=io.StringIO()) as shell:
        shell.define("ECHO", lambda x: x)
        yield shell


@SETTINGS
@given(VALUES)
def test_values_round_trip(quiet_shell: aml.Shell, value: Any) -> None:
    quiet_shell["X"] = value
    assert same(quiet_shell["X"], normal(value))
    # And through a Python function AML calls: AML to Python to AML.
    assert same(quiet_shell.eval("ECHO(X)"), normal(value))


@SETTINGS
@given(st.lists(NOT_VALUES, min_size=1, max_size=3), st.integers(min_value=0, max_value=3))
def test_values_aml_cannot_hold_are_type_errors(quiet_shell: aml.Shell, bad: list[Any], at: int) -> None:
    value: list[Any] = [1, 2, 3]
    value.insert(min(at, len(value)), bad[0])
    with pytest.raises(TypeError):
        quiet_shell["X"] = value
    with pytest.raises(TypeError):
        quiet_shell.call("ECHO", value)


@SETTINGS
@given(st.text(alphabet=st.sampled_from(list("<>(),;:=+-*/' ABCXYZ0123.\nIFTHENDOBEGINDSUBR$")), max_size=60))
def test_any_program_text_gives_a_result_or_an_aml_error(quiet_shell: aml.Shell, source: str) -> None:
    # A syntax or runtime error is fine; a bare AmlError would be an internal error (a panic).
    try:
        quiet_shell.run(source, timeout=5)
    except (aml.AmlSyntaxError, aml.AmlRuntimeError):
        pass
