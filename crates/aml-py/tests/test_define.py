"""Python functions called from AML."""

from __future__ import annotations

import gc
import io
import random
from pathlib import Path

import pytest

import aml
from conftest import SCRIPTS


def test_python_function_called_from_aml(shell: aml.Shell) -> None:
    seen: list[tuple[object, ...]] = []

    def area(w: float, h: float = 2.0) -> float:
        seen.append((w, h))
        return w * h

    shell.define("area", area)
    assert shell.eval("AREA(3)") == 6.0
    assert shell.eval("AREA(3, 4) + 1") == 13
    assert seen == [(3, 2.0), (3, 4)]
    shell.define("pair", lambda a, b: [b, a])
    assert shell.eval("PAIR(<1, 2>, 'x')") == ("x", (1, 2))
    shell.define("nothing", lambda: None)
    shell.run("NOTHING();")
    with pytest.raises(aml.AmlRuntimeError) as info:
        shell.eval("1 + NOTHING()")
    assert info.value.kind == "NOVALUE"


def test_arity_is_checked_by_aml(shell: aml.Shell) -> None:
    shell.define("two", lambda a, b: a + b)
    with pytest.raises(aml.AmlRuntimeError) as info:
        shell.eval("TWO(1)")
    assert info.value.kind == "ARITY"
    shell.define("any", lambda *xs: len(xs))
    assert shell.eval("ANY(1, 2, 3, 4)") == 4
    with pytest.raises(ValueError, match="keyword argument 'k'"):
        shell.define("kw", lambda *, k: k)


def test_a_locate_style_vision_function(out: io.StringIO) -> None:
    """A Python camera finds the bolt (the true pose plus a little noise: the bore leaves
    0.01 in of play) for the insertion task."""
    with aml.Shell(output=out) as shell:
        rng = random.Random(3)
        looks: list[str] = []

        def vision(name: str) -> aml.Frame:
            looks.append(name)
            true = shell.objects()[name]
            x, y, z = true.position
            return aml.Frame((x + rng.gauss(0, 0.002), y + rng.gauss(0, 0.002), z), true.rotation)

        shell.define("VISION", vision)
        found = aml.Frame.from_value(shell.eval("VISION('bolt')"))
        assert found.position == pytest.approx((25, 20, 0), abs=0.1)
        source = (SCRIPTS / "insert.aml").read_text()
        taught = "feeder    = <<25, 20, 0>, EULERROT(<0, 0, 0>)>;"
        assert source.count(taught) == 1
        shell.run(source.replace(taught, "feeder = VISION('bolt');"), name="insert-vision.aml")
        assert looks == ["bolt", "bolt"]
        assert shell.objects()["bolt"].position == pytest.approx((18, 15, 1.5), abs=0.05)


def test_exceptions_become_aml_errors_that_try_catches(shell: aml.Shell) -> None:
    def fails(x: int) -> int:
        raise ValueError(f"no part at {x}")

    shell.define("FAILS", fails)
    shell.run("TRY FAILS(3); CATCH(E) KIND = E(1); R = E(2); END;")
    assert shell.eval("KIND") == "USER"
    assert shell.eval("R") == "FAILS raised ValueError: no part at 3"
    with pytest.raises(aml.AmlRuntimeError) as info:
        shell.run("FAILS(4);")
    assert info.value.kind == "USER"
    assert isinstance(info.value.__cause__, ValueError)
    assert str(info.value.__cause__) == "no part at 4"


def test_unconvertible_results_are_type_errors(shell: aml.Shell) -> None:
    shell.define("BAD", lambda: {"a": 1})
    with pytest.raises(aml.AmlRuntimeError) as info:
        shell.eval("BAD()")
    assert info.value.kind == "TYPE"
    assert "BAD returned something AML cannot hold: a dict" in info.value.message
    shell.run("TRY BAD(); CATCH(E) K = E(1); END;")
    assert shell["K"] == "TYPE"


def test_functions_may_look_at_the_world_but_not_run_aml_on_their_shell(shell: aml.Shell) -> None:
    shell.define("HERE", lambda: shell.qposition()[0])
    assert shell.eval("HERE()") == shell.qposition()[0]
    shell.define("INNER", lambda: shell.eval("1"))
    with pytest.raises(aml.AmlRuntimeError) as info:
        shell.eval("INNER()")
    assert isinstance(info.value.__cause__, aml.ShellBusyError)
    other = aml.Shell(output=io.StringIO())
    shell.define("ELSEWHERE", lambda: other.eval("20 + 1"))
    assert shell.eval("ELSEWHERE()") == 21
    other.close()


def test_define_checks_its_arguments(shell: aml.Shell) -> None:
    with pytest.raises(TypeError, match="callable"):
        shell.define("X", 3)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="system subroutine"):
        shell.define("MOVE", lambda: 1)
    with pytest.raises(ValueError, match="not an AML name"):
        shell.define("2x", lambda: 1)
    with pytest.raises(TypeError):
        shell.define(3, lambda: 1)  # type: ignore[arg-type]


def test_a_shell_that_its_own_function_refers_to_is_collected(tmp_path: Path) -> None:
    """The cycle shell -> function -> shell is visible to Python's collector: once the shell
    is unreachable, gc frees it, and freeing it finishes its trace."""
    path = tmp_path / "cycle.mcap"

    def session() -> None:
        shell = aml.Shell(trace=path, output=io.StringIO())
        shell.define("HERE", lambda: shell.qposition()[0])
        shell.run("X = HERE();")

    session()
    gc.collect()
    assert aml.read_trace(path).cut_short is None, "the shell was not freed"
