"""Drive notebooks 02 and 03 in JupyterLab in a real (headless) browser.

``make notebooks`` executes the notebooks with nbclient, which never renders a widget; this
script checks what a user sees: it starts JupyterLab on a free local port, opens each
notebook (converted from its jupytext ``.py`` into a temporary directory), runs all cells
from the browser and then

* ``02_planner_weights``: waits for the widgets (sliders, the continuity toggle, *Run*) and
  the first plan; switches the continuity to ``g1``, presses *Run* and waits for the
  ``g1`` plan to replace the ``g2`` one (the widget round trip through the kernel);
* ``03_tracking_weights`` (no widgets: it is driven by its settings cell) runs in its fast
  mode and must show its figures and no error.

It needs JupyterLab (``pip install -e .[notebooks]``), Playwright's Python package
(``pip install -e .[browser]``; no browser download needed) and a Chromium, e.g. Debian's
(``apt-get install chromium``):

    python notebooks/browser_check.py [--chromium /usr/bin/chromium] [--shots DIR]

Exit code 0 when every check passed, 1 otherwise (the failing check is printed), 2 for bad
usage or a missing tool. Takes one to a few minutes (the notebooks plan and track for real).
"""

from __future__ import annotations

import argparse
import os
import secrets
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
# Chromium as root in a closed network: no sandbox, no background connections (Playwright
# gives it a fresh, empty profile).
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                 "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync"]
FAST_CELL = "import os\nos.environ['CI'] = '1'  # browser_check: the notebook's fast mode"
TIMEOUT_MS = 300_000


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def convert(name: str, into: Path, fast: bool) -> Path:
    """``notebooks/NAME.py`` as ``INTO/NAME.ipynb`` (with a first cell setting CI if fast)."""
    import jupytext
    from nbformat.v4 import new_code_cell

    nb = jupytext.read(HERE / f"{name}.py")
    nb.metadata.pop("jupytext", None)  # a plain notebook here, not one paired with a .py
    if fast:
        nb.cells.insert(0, new_code_cell(FAST_CELL))
    target = into / f"{name}.ipynb"
    jupytext.write(nb, target)
    return target


def start_lab(root: Path, port: int, token: str) -> subprocess.Popen[bytes]:
    """JupyterLab serving ``root``; the kernels import this checkout (PYTHONPATH)."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        p for p in (str(ROOT), os.environ.get("PYTHONPATH", "")) if p)}
    env.pop("CI", None)  # 02 shows its widgets only outside CI mode
    cmd = [sys.executable, "-m", "jupyterlab", "--no-browser", f"--port={port}",
           "--ip=127.0.0.1", f"--ServerApp.root_dir={root}", f"--IdentityProvider.token={token}",
           "--LabApp.expose_app_in_browser=True", "--allow-root"]
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    url = f"http://127.0.0.1:{port}/api/status?token={token}"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise RuntimeError(f"JupyterLab exited: {proc.stderr.read().decode()[-2000:]}")
        try:
            with urllib.request.urlopen(url, timeout=2):
                return proc
        except OSError:
            time.sleep(0.5)
    proc.terminate()
    raise RuntimeError("JupyterLab did not answer within 120 s")


def open_and_run_all(page: Any, port: int, token: str, name: str) -> None:
    """Open the notebook, wait for its kernel, run every cell from the browser."""
    page.goto(f"http://127.0.0.1:{port}/lab/tree/{name}.ipynb?token={token}")
    page.wait_for_function("() => window.jupyterapp !== undefined", timeout=TIMEOUT_MS)
    page.wait_for_selector(".jp-Notebook .jp-Cell", timeout=TIMEOUT_MS)
    page.wait_for_function(
        "() => { const w = window.jupyterapp.shell.currentWidget;"
        " return w && w.sessionContext && w.sessionContext.session"
        " && w.sessionContext.session.kernel"
        " && w.sessionContext.session.kernel.status === 'idle'; }", timeout=TIMEOUT_MS)
    page.evaluate("() => window.jupyterapp.commands.execute('notebook:run-all-cells')")


def wait_idle(page: Any) -> None:
    """Until no cell is queued or running (the prompt shows ``[*]`` while it is)."""
    page.wait_for_timeout(1000)
    page.wait_for_function(
        "() => !Array.from(document.querySelectorAll('.jp-InputPrompt'))"
        ".some(e => e.textContent.includes('*'))", timeout=TIMEOUT_MS, polling=1000)


def errors_on(page: Any) -> list[str]:
    """Text of every error output in the notebook."""
    return [str(t) for t in page.locator(
        ".jp-OutputArea-output[data-mime-type='application/vnd.jupyter.stderr']"
        ", .jp-RenderedText[data-mime-type='application/vnd.jupyter.error']").all_inner_texts()
            if "Traceback" in t or "Error" in t]


def check_02(page: Any, port: int, token: str) -> None:
    """The planner widgets: first plan, then g1 through the toggle and Run."""
    open_and_run_all(page, port, token, "02_planner_weights")
    run = page.locator(".widget-button", has_text="Run")
    run.wait_for(timeout=TIMEOUT_MS)
    for label in ("w_length", "w_heading", "w_smooth", "R_min [m]", "model", "continuity"):
        page.locator(".widget-label", has_text=label).first.wait_for(timeout=TIMEOUT_MS)
    page.get_by_text("hybrid/g2: solved").first.wait_for(timeout=TIMEOUT_MS)
    wait_idle(page)  # the closing sweep runs after the widgets' first plan
    page.locator(".widget-toggle-button", has_text="g1").first.click()
    run.click()
    page.get_by_text("hybrid/g1: solved").first.wait_for(timeout=TIMEOUT_MS)
    if page.get_by_text("hybrid/g2: solved").count():
        raise AssertionError("02: after Run the g2 plan is still shown beside the g1 one")
    if errors_on(page):
        raise AssertionError(f"02: error output: {errors_on(page)[0][:500]}")


def check_03(page: Any, port: int, token: str) -> None:
    """The tracking notebook in its fast mode: figures, no errors."""
    open_and_run_all(page, port, token, "03_tracking_weights")
    wait_idle(page)
    images = page.locator(".jp-OutputArea-output img").count()
    if images < 3:
        raise AssertionError(f"03: {images} figure(s) rendered, expected at least 3")
    if errors_on(page):
        raise AssertionError(f"03: error output: {errors_on(page)[0][:500]}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--chromium", default="/usr/bin/chromium", help="browser executable")
    ap.add_argument("--shots", type=Path, default=None, help="save a screenshot per notebook")
    args = ap.parse_args(argv)
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        print("browser_check: needs playwright (pip install -e .[browser])", file=sys.stderr)
        return 2
    if not Path(args.chromium).exists():
        print(f"browser_check: no browser at {args.chromium} (--chromium PATH)", file=sys.stderr)
        return 2
    failed = 0
    with tempfile.TemporaryDirectory(prefix="semipark-lab-") as tmp:
        root = Path(tmp)
        convert("02_planner_weights", root, fast=False)
        convert("03_tracking_weights", root, fast=True)
        port, token = _free_port(), secrets.token_hex(16)
        lab = start_lab(root, port, token)
        try:
            with sync_playwright() as pw:
                browser = pw.chromium.launch(executable_path=args.chromium,
                                             args=CHROMIUM_ARGS)
                for name, check in (("02_planner_weights", check_02),
                                    ("03_tracking_weights", check_03)):
                    page = browser.new_page(viewport={"width": 1400, "height": 1000})
                    t0 = time.monotonic()
                    try:
                        check(page, port, token)
                        print(f"{name}: ok ({time.monotonic() - t0:.0f} s)", flush=True)
                    except Exception as exc:  # report every notebook, then fail
                        failed += 1
                        print(f"{name}: FAILED: {exc}", flush=True)
                    if args.shots:
                        args.shots.mkdir(parents=True, exist_ok=True)
                        page.screenshot(path=str(args.shots / f"{name}.png"), full_page=True)
                    page.close()
                browser.close()
        finally:
            lab.terminate()
            lab.wait(timeout=30)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
