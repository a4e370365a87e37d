"""Property tests of aml.plan: any task Python can give, well formed or not, gives a plan or
an exception, never a crash; and a plan found applies step by step and reaches the goal."""

from __future__ import annotations

from typing import Any

from hypothesis import given, settings
from hypothesis import strategies as st

import aml

NAMES = st.sampled_from(["A", "B", "C", "X", "Y", "ON", "CLEAR", "P", "", "ON(", "Q(A,", "9"])
FACTS = st.one_of(NAMES, st.lists(NAMES, max_size=3), st.builds(lambda p, a: f"{p}({a})", NAMES, NAMES))
JUNK = st.recursive(st.one_of(st.integers(), st.floats(allow_nan=False), NAMES), lambda i: st.lists(i, max_size=4), max_leaves=12)
OPERATORS = st.lists(
    st.one_of(
        st.tuples(NAMES, st.lists(NAMES, max_size=2), st.lists(FACTS, max_size=3), st.lists(FACTS, max_size=2), st.lists(FACTS, max_size=2)),
        JUNK,
    ),
    max_size=3,
)
PROBLEMS = st.one_of(st.tuples(st.lists(FACTS, max_size=4), st.lists(FACTS, max_size=2)), JUNK, st.text(max_size=30))


@settings(max_examples=300, deadline=None)
@given(OPERATORS, PROBLEMS)
def test_any_task_plans_or_raises(operators: Any, problem: Any) -> None:
    try:
        aml.plan(operators, problem, time_limit=1.0)
    except (aml.AmlRuntimeError, TypeError):
        pass


# A small well-formed world: move a token between places, possibly with walls.
PLACES = ["P1", "P2", "P3", "P4"]
MOVE = ("GO", ["X", "Y"], ["AT(X)", "LINK(X,Y)"], ["AT(X)"], ["AT(Y)"])


@settings(max_examples=100, deadline=None)
@given(st.sets(st.tuples(st.sampled_from(PLACES), st.sampled_from(PLACES)), max_size=8), st.sampled_from(PLACES), st.sampled_from(PLACES))
def test_a_plan_found_applies_and_reaches_the_goal(links: set[tuple[str, str]], start: str, goal: str) -> None:
    state = [f"AT({start})"] + [f"LINK({a},{b})" for a, b in sorted(links)]
    try:
        plan = aml.plan([MOVE], (state, [f"AT({goal})"]))
    except aml.AmlRuntimeError as error:
        # No plan: then the goal is not reachable over the links.
        assert error.kind == "PLAN"
        reach, frontier = {start}, [start]
        while frontier:
            here = frontier.pop()
            for a, b in links:
                if a == here and b not in reach:
                    reach.add(b)
                    frontier.append(b)
        assert goal not in reach
        return
    at = start
    for step in plan:
        assert step[0] == "GO" and step[1] == at and (step[1], step[2]) in links
        at = step[2]
    assert at == goal
