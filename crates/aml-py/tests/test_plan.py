"""aml.plan: STRIPS plans from Python, for tasks in PDDL text or the textbook's form."""

from __future__ import annotations

from pathlib import Path

import pytest

import aml

REPO = Path(__file__).resolve().parents[3]
BLOCKS = REPO / "crates" / "aml-plan" / "test_data" / "blocks"

OPS = [
    ("PICKUP", ["X"], ["ONTABLE(X)", "CLEAR(X)", "HANDEMPTY"], ["ONTABLE(X)", "CLEAR(X)", "HANDEMPTY"], ["HOLDING(X)"]),
    ("PUTDOWN", ["X"], ["HOLDING(X)"], ["HOLDING(X)"], ["ONTABLE(X)", "CLEAR(X)", "HANDEMPTY"]),
    ("STACK", ["X", "Y"], ["HOLDING(X)", "CLEAR(Y)"], ["HOLDING(X)", "CLEAR(Y)"], ["HANDEMPTY", "ON(X,Y)", "CLEAR(X)"]),
    ("UNSTACK", ["X", "Y"], ["HANDEMPTY", "CLEAR(X)", "ON(X,Y)"], ["HANDEMPTY", "CLEAR(X)", "ON(X,Y)"], ["HOLDING(X)", "CLEAR(Y)"]),
]
START: list[str | tuple[str, ...]] = ["CLEAR(B)", "CLEAR(C)", ("ON", "C", "A"), "HANDEMPTY", "ONTABLE(A)", "ONTABLE(B)"]
TEXTBOOK = [("UNSTACK", "C", "A"), ("PUTDOWN", "C"), ("PICKUP", "B"), ("STACK", "B", "C"), ("PICKUP", "A"), ("STACK", "A", "B")]


def test_the_textbook_task_gives_the_textbook_plan() -> None:
    assert aml.plan(OPS, (START, ["ON(B,C)", "ON(A,B)"])) == TEXTBOOK
    assert aml.plan(OPS, (START, ["ON(B,C)", "ON(A,B)"]), search="GBFS HFF") == TEXTBOOK


def test_pddl_text_plans_like_aml_plan() -> None:
    domain = (BLOCKS / "domain.pddl").read_text()
    problem = (BLOCKS / "sussman.pddl").read_text()
    plan = aml.plan(domain, problem, "UCS")
    assert len(plan) == 6 and plan[0] == ("UNSTACK", "C", "A")


def test_no_plan_and_bad_tasks_raise_with_the_kind() -> None:
    with pytest.raises(aml.AmlRuntimeError) as no_plan:
        aml.plan(OPS, (["ONTABLE(A)"], ["HOLDING(A)"]))
    assert no_plan.value.kind == "PLAN"
    with pytest.raises(aml.AmlRuntimeError) as bad:
        aml.plan(OPS, (START, ["FLYING(A)"]))
    assert bad.value.kind == "VALUE" and "no predicate FLYING" in bad.value.message
    with pytest.raises(aml.AmlRuntimeError) as bad_search:
        aml.plan(OPS, (START, ["ON(B,C)"]), "DFS")
    assert bad_search.value.kind == "VALUE"
    with pytest.raises(TypeError, match="domain"):
        aml.plan({"PICKUP": 1}, (START, []))  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        aml.plan(OPS, (START, []), time_limit="soon")  # type: ignore[arg-type]


def test_a_time_limit_ends_a_hopeless_search() -> None:
    # 12 blocks in a tower to be reversed, blind breadth-first: far more than 0.2 s of search.
    names = [f"B{i}" for i in range(12)]
    state: list[str | tuple[str, ...]] = [f"ON({a},{b})" for a, b in zip(names, names[1:])]
    state += [f"ONTABLE({names[-1]})", f"CLEAR({names[0]})", "HANDEMPTY"]
    goal: list[str | tuple[str, ...]] = [f"ON({b},{a})" for a, b in zip(names, names[1:])]
    with pytest.raises(aml.AmlRuntimeError) as late:
        aml.plan(OPS, (state, goal), "BFS", time_limit=0.2)
    assert late.value.kind == "PLAN" and "time limit" in late.value.message
