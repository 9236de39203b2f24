"""``semipark export-tracker``: a C package that builds with make and replays its case."""

from __future__ import annotations

import os
import re
import subprocess
from pathlib import Path

import pytest

from scenarios.cli import main
from scenarios.commands import export_tracker as export_cmd
from tracker.compiler import find_compiler
from tracker.rti_export import PARAMETER_MEANING


@pytest.fixture(scope="module")
def exported(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("export")
    assert main(["export-tracker", "--seconds", "4", "--out", str(out)]) == 0
    return out


def test_the_package_holds_sources_header_makefile_and_case(exported: Path) -> None:
    for name in ("semipark_rti.c", "semipark_rti.h", "rti_step.c", "rti_step.h", "rti_data.c",
                 "main.c", "Makefile", "case.csv"):
        assert (exported / name).stat().st_size > 0, name
    header = (exported / "rti_step.h").read_text()
    assert "int rti_step(rti_memory* m, const casadi_real* p, int phase, casadi_real* u," in header
    for name, meaning in PARAMETER_MEANING.items():
        assert f"#define RTI_P_{name.upper()} " in header
        assert meaning.split(" (")[0][:30] in " ".join(header.split()), name
    rows = (exported / "case.csv").read_text().splitlines()
    assert rows[0].startswith("phase,p0,p1,") and rows[0].endswith(",v,steer_rate")
    assert len(rows) == 1 + 40  # 4 s of 0.1 s steps


def test_the_exported_program_builds_and_replays_the_inputs(exported: Path) -> None:
    env = dict(os.environ, CC=" ".join(find_compiler()))
    subprocess.run(["make", "-s", "-C", str(exported)], check=True, env=env,
                   capture_output=True, timeout=600)
    proc = subprocess.run([str(exported / "run_case"), str(exported / "case.csv")], check=True,
                          capture_output=True, text=True, timeout=120)
    summary = dict(re.findall(r"(\w+) (\S+)", proc.stdout.strip().splitlines()[-1]))
    assert int(summary["steps"]) == 40 and int(summary["failed"]) == 0
    # The same step as the Python tracker, to the last bit here (≤ 1e-9 is the contract).
    assert float(summary["max_abs_du"]) <= 1e-9
    assert 0 < float(summary["median_us"]) <= float(summary["p99_us"]) <= float(summary["max_us"])


def test_unwritable_out_exits_2_before_generating(tmp_path: Path, capsys,
                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    def never(*_args: object) -> None:
        raise AssertionError("planned although --out is unwritable")

    monkeypatch.setattr(export_cmd, "plan_scenario", never)
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert main(["export-tracker", "--out", str(blocker / "sub")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("semipark: error: --out") and "Traceback" not in err
    assert [p.name for p in tmp_path.iterdir()] == ["file"]


def test_rti_c_without_a_compiler_exits_2_naming_it(tmp_path: Path, capsys,
                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("PATH", str(tmp_path))
    monkeypatch.delenv("CC", raising=False)
    argv = ["track", "--set", "tracker.solver=rti-c", "--out", str(tmp_path / "o")]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("semipark: error: no C compiler found")
    assert "cc, gcc, clang" in err and "Traceback" not in err


@pytest.mark.parametrize(("argv", "needle"), [
    (["--set", "tracker.qp_solver=osqp"], "tracker.qp_solver: 'osqp' has no C code"),
    (["--seconds", "-1"], "--seconds must be a finite number > 0"),
])
def test_bad_export_input_exits_2(tmp_path: Path, capsys, argv: list[str], needle: str) -> None:
    assert main(["export-tracker", *argv, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err
