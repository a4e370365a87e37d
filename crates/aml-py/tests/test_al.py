"""AL from Python: ``aml.Shell(lang="al")`` runs AL on the same session as AML."""

import io
import pathlib

import pytest

import aml

ROOT = pathlib.Path(__file__).resolve().parents[3]


def test_table_9_7_runs_as_printed_on_its_world() -> None:
    out = io.StringIO()
    with aml.Shell(world=ROOT / "robots" / "al_insertion.toml", output=out, lang="al") as shell:
        shell.run_file(ROOT / "scripts" / "table_9_7.al")
        # AL's variables are the session's; the bolt is down the bore, pressing 10 ounces.
        assert shell["TRIES"] == 1
        assert shell["GRASPED"] == 1
        tip = shell.objects()["bolt"].position
        assert tip == pytest.approx((20, 15, 0.1), abs=0.02)
        assert shell.sensors()["FZ"] == pytest.approx(10, abs=0.5)


def test_al_statements_and_units() -> None:
    out = io.StringIO()
    with aml.Shell(output=out, lang="al") as shell:
        shell.run("d ← 2.54*cm; PRINT(d + 1*inches);")
        assert out.getvalue().strip() == "2.0"
        # AML's eval sees AL's variables.
        assert shell.eval("D") == pytest.approx(1.0)
        with pytest.raises(aml.AmlSyntaxError, match="inches and degrees"):
            shell.run("bad ← d + 3*deg;")


def test_run_file_reads_aml_files_as_aml(tmp_path: pathlib.Path) -> None:
    program = tmp_path / "p.aml"
    program.write_text("X = 3;\n")
    with aml.Shell(output=io.StringIO(), lang="al") as shell:
        shell.run_file(program)
        assert shell["X"] == 3


def test_lang_is_checked() -> None:
    with pytest.raises(ValueError, match="'aml' or 'al'"):
        aml.Shell(lang="cobol")  # type: ignore[arg-type]
