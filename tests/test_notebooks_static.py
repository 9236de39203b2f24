"""Fast static checks of the notebooks (executing them is ``make notebooks``' job)."""

import importlib.util
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

jupytext = pytest.importorskip("jupytext", reason="needs the notebooks extra")

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOK_DIR = ROOT / "notebooks"
NOTEBOOKS = sorted(NOTEBOOK_DIR.glob("[0-9][0-9]_*.py"))
EXPECTED = ["01_curve_models.py", "02_planner_weights.py", "03_tracking_weights.py",
            "04_study.py"]


def _runner():
    spec = importlib.util.spec_from_file_location("run_notebooks",
                                                  NOTEBOOK_DIR / "run_notebooks.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


def test_the_four_notebooks_exist_and_the_runner_finds_them_in_order():
    assert [p.name for p in NOTEBOOKS] == EXPECTED
    assert [p.name for p in _runner().default_notebooks()] == EXPECTED


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_parses_as_py_percent_without_outputs(path):
    text = path.read_text(encoding="utf-8")
    assert "format_name: percent" in text.split("# ---", 2)[1], "jupytext py:percent header"
    nb = jupytext.reads(text, fmt="py:percent")
    code = [c for c in nb.cells if c.cell_type == "code"]
    markdown = [c for c in nb.cells if c.cell_type == "markdown"]
    assert nb.cells[0].cell_type == "markdown" and nb.cells[0].source.startswith("# ")
    assert len(code) >= 3 and len(markdown) >= 3
    for cell in code:
        assert cell.get("outputs", []) == [] and cell.get("execution_count") is None
        compile(cell.source, f"{path.name} cell", "exec")  # magics would be commented out
    assert nb.metadata["kernelspec"]["name"] == "python3"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_is_thin_portable_and_headless(path):
    text = path.read_text(encoding="utf-8")
    if path.name != "01_curve_models.py":  # the others sweep or run studies: small ones in CI
        assert 'os.environ.get("CI")' in text, "a fast mode for CI"
    assert "sys.path" not in text
    assert "plt.show(" not in text, "figures are displayed explicitly (headless-safe)"
    assert not re.search(r"[\"'](/work|/home|/Users|/tmp|[A-Za-z]:\\\\)", text), "no machine paths"
    assert "input(" not in text, "no interaction needed to run top to bottom"


def test_no_notebook_json_is_committed():
    git = shutil.which("git")
    if git is None or not (ROOT / ".git").exists():
        pytest.skip("not a git checkout")
    tracked = subprocess.run([git, "ls-files", "*.ipynb"], cwd=ROOT, capture_output=True,
                             text=True, check=True).stdout.split()
    assert tracked == [], f"notebooks are committed as jupytext .py files only: {tracked}"


def test_the_planner_widget_plans_only_on_the_run_button():
    text = (NOTEBOOK_DIR / "02_planner_weights.py").read_text(encoding="utf-8")
    assert "on_click(" in text and ".observe(" not in text and "interact(" not in text


def test_runner_rejects_a_missing_notebook_with_usage_error(capsys):
    with pytest.raises(SystemExit) as exc:
        _runner().main(["no_such_notebook.py"])
    assert exc.value.code == 2
    assert "no such notebook" in capsys.readouterr().err


def test_runner_locates_a_cell_in_the_py_file():
    text = "# %%\nx = 1\n\n# %%\ny = 1 / 0\n"
    assert _runner()._first_line(text, "y = 1 / 0") == 5
    assert _runner()._first_line(text, "") is None


OWN_PACKAGES = ("planner", "tracker", "vehicle", "scenarios")


def _own_imports(path: Path) -> list[tuple[str, str]]:
    """(module, name) for every import of one of the project's packages in a notebook."""
    import ast

    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.module:
            if node.module.split(".")[0] in OWN_PACKAGES:
                found += [(node.module, alias.name) for alias in node.names]
        elif isinstance(node, ast.Import):
            found += [(alias.name, "") for alias in node.names
                      if alias.name.split(".")[0] in OWN_PACKAGES]
    return found


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_imports_only_the_packages_exported_names(path):
    import importlib

    imports = _own_imports(path)
    assert imports, "the notebook uses the project's packages"
    for module, name in imports:
        assert module in OWN_PACKAGES, f"{path.name}: imports {module} (not a package root)"
        if name:
            exported = importlib.import_module(module).__all__
            assert name in exported, f"{path.name}: {module}.{name} is not in {module}.__all__"


def test_the_import_check_catches_a_reach_in(tmp_path):
    sample = tmp_path / "nb.py"
    sample.write_text("from scenarios.jobs.pipeline import track\nfrom planner import plan\n"
                      "import tracker.nmpc\n")
    assert _own_imports(sample) == [("scenarios.jobs.pipeline", "track"), ("planner", "plan"),
                                    ("tracker.nmpc", "")]
