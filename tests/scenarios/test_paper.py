"""The paper's published numbers as regression data (tolerance 0.005 on 2-decimal prints)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pytest

from scenarios.commands import paper as paper_cmd
from scenarios.paper.schemes import (
    CUBIC_SCHEMES,
    PaperEntry,
    PaperReport,
    dubins_bounds,
    finite_difference_min_radius,
    reproduce,
)
from scenarios.spec.errors import InputError

PRINTED = 0.005  # half a unit in the paper's last printed digit
ENTRY_KEYS = {
    "label",
    "control_points",
    "length_m",
    "min_radius_m",
    "start_heading_deg",
    "end_heading_deg",
}


@pytest.fixture(scope="module")
def report() -> PaperReport:
    return reproduce()


def _by_label(entries: tuple[PaperEntry, ...], label: str) -> PaperEntry:
    return next(e for e in entries if e.label == label)


def test_quadratic_printed_values(report: PaperReport) -> None:
    q = report.quadratic
    assert [e.label for e in q] == [
        "P1=(-5, 10)", "P1=(-5, 20)", "P1=(0, 20)", "P1=(5, 30)", "P1=(10, 30)", "P1=(10, 35)"
    ]  # fmt: skip
    assert _by_label(q, "P1=(-5, 20)").length_m == pytest.approx(41.34, abs=PRINTED)
    assert _by_label(q, "P1=(5, 30)").min_radius_m == pytest.approx(40.00, abs=PRINTED)
    # (-5, 20) is the shortest of the six, as the paper says
    assert min(q, key=lambda e: e.length_m).label == "P1=(-5, 20)"
    # (5, 30) has the largest minimum radius, as the paper says
    assert max(q, key=lambda e: e.min_radius_m).label == "P1=(5, 30)"


def test_quadratic_where_the_paper_sampled(report: PaperReport) -> None:
    """Exact minima differ from the paper; finite differences on 100 samples give its prints."""
    e = _by_label(report.quadratic, "P1=(0, 20)")
    assert e.min_radius_m == pytest.approx(18.86, abs=PRINTED)  # printed 19.46
    assert finite_difference_min_radius(e.curve, 100) == pytest.approx(19.46, abs=PRINTED)
    assert "19.46" in e.note and "18.86" in e.note
    assert e.end_heading_deg == pytest.approx(90.0, abs=1e-9)
    e = _by_label(report.quadratic, "P1=(-5, 10)")
    assert e.min_radius_m == pytest.approx(1.25, abs=1e-6)  # printed 1.30
    assert finite_difference_min_radius(e.curve, 100) == pytest.approx(1.30, abs=PRINTED)


def test_cubic_table_2(report: PaperReport) -> None:
    assert len(report.cubic) == 10
    for i, (e, row) in enumerate(zip(report.cubic, CUBIC_SCHEMES, strict=True)):
        paper_r, paper_l = row[4], row[5]
        assert e.label == f"Scheme {i + 1}"
        assert e.length_m == pytest.approx(paper_l, abs=PRINTED), e.label
        if i == 1:  # scheme 2: exactly 15/14 m; the paper's 1.08 is a sampled value
            assert e.min_radius_m == pytest.approx(15 / 14, rel=1e-6)
            assert "1.08" in e.note
        else:
            assert e.min_radius_m == pytest.approx(paper_r, abs=PRINTED), e.label
        assert e.start_heading_deg == pytest.approx(0.0, abs=1e-9)
        assert e.end_heading_deg == pytest.approx(90.0, abs=1e-9)
    assert all(e.min_radius_m < 15.0 for e in report.cubic)  # "none achieve 15 m"
    assert max(report.cubic, key=lambda e: e.min_radius_m).label == "Scheme 8"


def test_bspline_scheme_2(report: PaperReport) -> None:
    assert len(report.bspline) == 6
    s2 = report.bspline[1]
    assert s2.length_m == pytest.approx(44.08, abs=PRINTED)
    assert s2.min_radius_m == pytest.approx(17.79, abs=PRINTED)
    np.testing.assert_allclose(s2.control_points[:, 0], [-10, -7, 1, 3, 0])
    np.testing.assert_allclose(s2.control_points[:, 1], [10, 14, 28, 42, 50])
    # "only Scheme 2 satisfies the constraint"
    assert [e.min_radius_m >= 15.0 for e in report.bspline] == [
        False, True, False, False, False, False
    ]  # fmt: skip
    # the curve interpolates its data points
    for e in report.bspline:
        np.testing.assert_allclose(e.curve.point(np.array([0.0, 1.0])), e.control_points[[0, -1]])


def test_hybrid_and_the_impossible_claim(report: PaperReport) -> None:
    (h,) = report.hybrid
    assert h.paper_length_m == 40.5 and h.paper_min_radius_m == 15.06
    assert h.min_radius_m >= 15.0
    assert h.start_heading_deg == pytest.approx(0.0, abs=1e-9)
    assert h.end_heading_deg == pytest.approx(90.0, abs=1e-9)
    assert h.length_m >= report.dubins_bounds_m[0.0]
    assert report.straight_line_m == pytest.approx(41.23, abs=PRINTED)
    assert 40.5 < report.straight_line_m < report.dubins_bounds_m[0.0]
    assert "IMPOSSIBLE" in h.note and "49.10" in h.note
    assert list(h.extra["point_names"]) == [
        "P0", "C1", "C2", "J1", "Cm", "J2", "C3", "C4", "P3"
    ]  # fmt: skip
    assert np.all(np.asarray(h.extra["joint_curvature_jumps_per_m"]) > 1e-3)  # only G1


def test_dubins_bounds_from_design() -> None:
    b = dubins_bounds()
    for heading, ref in ((0.0, 49.10), (10.0, 46.29), (20.0, 44.23), (30.0, 42.83)):
        assert b[heading] == pytest.approx(ref, abs=PRINTED)


def test_json_keys_and_order(report: PaperReport) -> None:
    payload = report.to_json()
    assert list(payload) == ["quadratic", "cubic", "bspline", "hybrid"]
    assert [len(v) for v in payload.values()] == [6, 10, 6, 1]
    for entries in payload.values():
        for entry in entries:
            assert ENTRY_KEYS <= set(entry)
            assert all(len(p) == 2 for p in entry["control_points"])
    json.dumps(payload, allow_nan=False)  # strict JSON: no inf / nan
    assert payload["bspline"][1]["control_points"][1] == [-7.0, 14.0]  # data points


def test_finite_difference_radius_rejects_few_samples(report: PaperReport) -> None:
    with pytest.raises(ValueError, match="n_samples must be >= 3"):
        finite_difference_min_radius(report.quadratic[0].curve, 2)


def _args(*argv: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    paper_cmd.add_arguments(parser)
    return parser.parse_args(list(argv))


def test_paper_command_writes_json_and_prints(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "paper.json"
    assert paper_cmd.run(_args("--json", str(out))) == 0
    text = capsys.readouterr().out
    assert "Table 2" in text and "IMPOSSIBLE" in text and "41.34" in text
    payload = json.loads(out.read_text())
    assert payload["cubic"][7]["length_m"] == pytest.approx(49.62, abs=PRINTED)


def test_paper_command_writes_figures(tmp_path: Path) -> None:
    assert paper_cmd.run(_args("--out", str(tmp_path / "figs"))) == 0
    pngs = sorted(p.name for p in (tmp_path / "figs").glob("*.png"))
    assert len(pngs) == 7 and pngs[0].startswith("fig04")
    assert all((tmp_path / "figs" / p).stat().st_size > 10_000 for p in pngs)


def test_paper_command_unwritable_output(tmp_path: Path) -> None:
    blocker = tmp_path / "a-file"
    blocker.write_text("not a directory")
    with pytest.raises(InputError, match="cannot write"):
        paper_cmd.run(_args("--out", str(blocker / "figs")))
    with pytest.raises(InputError):
        paper_cmd.run(_args("--json", str(blocker / "x" / "paper.json")))
    with pytest.raises(InputError, match="is a directory"):
        paper_cmd.run(_args("--json", str(tmp_path)))
