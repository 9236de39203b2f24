"""Study mechanics: parsing, cross product, streaming, resume, backends giving equal results."""

import functools
import json

import pytest

from scenarios.jobs.study import (
    RESULTS,
    StudyInterruptedError,
    append_result,
    build_cases,
    case_id,
    expand,
    parse_vary,
    read_results,
    run_study,
)
from scenarios.spec.errors import InputError
from tests.scenarios.study_cases import dying_case, geometry_case

SOURCE = "paper-perpendicular"


def test_parse_list_and_range():
    assert parse_vary("start.heading_deg=0,10,30").values == (0, 10, 30)
    assert parse_vary("planner.model=cubic,hybrid").values == ("cubic", "hybrid")
    assert parse_vary("start.heading_deg=0:30:4").values == (0.0, 10.0, 20.0, 30.0)
    assert parse_vary("start.x_m=-12:-8:1").values == (-12.0,)


def test_a_whole_number_range_gives_whole_numbers_an_integer_key_accepts():
    seeds = parse_vary("plant.seed=0:4:5").values
    assert seeds == (0, 1, 2, 3, 4) and all(type(v) is int for v in seeds)
    assert all(type(v) is float for v in parse_vary("start.x_m=0:1:3").values)  # 0, 0.5, 1
    assert all(type(v) is float for v in parse_vary("start.x_m=0.0:4:5").values)
    cases = build_cases("dock-alley", (), [parse_vary("plant.seed=0:4:5")])
    assert [c.overrides for c in cases][:2] == [("plant.seed=0",), ("plant.seed=1",)]


@pytest.mark.parametrize(("spec", "needle"), [
    ("start.heading_deg", "expected KEY=SPEC"),
    ("start.heading_deg=0:30", "a range is start:stop:count"),
    ("start.heading_deg=0:30:x", "count must be a whole number"),
    ("start.heading_deg=0:30:0", "count must be >= 1"),
    ("start.heading_deg=a:30:3", "'a' is not a number"),
    ("start.heading_deg=1,,2", "empty value"),
])
def test_bad_vary_specs(spec, needle):
    with pytest.raises(InputError, match=needle):
        parse_vary(spec)


def test_cross_product_order_and_ids():
    combos = expand([parse_vary("a.b=1,2"), parse_vary("c.d=x,y,z")])
    assert len(combos) == 6 and combos[0] == ("a.b=1", "c.d=x") and combos[-1] == ("a.b=2", "c.d=z")
    assert case_id(combos[0]) == case_id(list(combos[0])) != case_id(combos[1])


def test_cases_are_validated_before_anything_runs():
    with pytest.raises(InputError, match=r"did you mean 'start\.heading_deg'"):
        build_cases(SOURCE, (), [parse_vary("start.headng_deg=0,10")])
    with pytest.raises(InputError, match=r"start\.heading_deg"):
        build_cases(SOURCE, (), [parse_vary("start.heading_deg=0,.nan")])


def test_torn_last_line_is_dropped(tmp_path):
    path = tmp_path / RESULTS
    append_result(path, {"case_id": "a", "x": 1})
    with path.open("ab") as handle:
        handle.write(b'{"case_id": "b", "x"')
    assert list(read_results(path)) == ["a"]
    assert path.read_bytes().endswith(b"\n")


def _study(tmp_path, name, **kwargs):
    cases = build_cases(SOURCE, ("start.x_m=-12",), [parse_vary("start.heading_deg=0,10,20")])
    out = tmp_path / name
    out.mkdir()
    return cases, run_study(SOURCE, cases, out, geometry_case, **kwargs), out


def _content(records):
    return [{k: v for k, v in r.items() if k != "time_s"} for r in records]


def test_one_and_two_local_workers_give_identical_results(tmp_path):
    _, serial, _ = _study(tmp_path, "serial", workers=1)
    _, parallel, out = _study(tmp_path, "parallel", workers=2)
    assert _content(serial) == _content(parallel)
    assert [r["index"] for r in parallel] == [0, 1, 2]
    assert serial[0]["varied"] == {"start.heading_deg": 0}
    lines = (out / RESULTS).read_text().splitlines()
    assert len(lines) == 3 and all(json.loads(line)["status"] == "ok" for line in lines)


def test_existing_results_need_resume(tmp_path):
    cases, _, out = _study(tmp_path, "s")
    with pytest.raises(InputError, match="pass --resume"):
        run_study(SOURCE, cases, out, geometry_case)


def test_killed_worker_then_resume_loses_and_duplicates_nothing(tmp_path):
    cases = build_cases(SOURCE, (), [parse_vary("start.heading_deg=0,10,20,30")])
    out = tmp_path / "study"
    out.mkdir()
    case_fn = functools.partial(dying_case, str(tmp_path / "died"))
    with pytest.raises(StudyInterruptedError, match="worker"):
        run_study(SOURCE, cases, out, case_fn, workers=2)
    assert (tmp_path / "died").exists()
    done_before = read_results(out / RESULTS)
    assert len(done_before) < 4
    records = run_study(SOURCE, cases, out, case_fn, workers=2, resume=True)
    ids = [json.loads(line)["case_id"] for line in (out / RESULTS).read_text().splitlines()]
    assert sorted(ids) == sorted(c.case_id for c in cases)  # each once
    assert [r["varied"]["start.heading_deg"] for r in records] == [0, 10, 20, 30]
    for cid, rec in done_before.items():
        assert read_results(out / RESULTS)[cid] == rec


def test_dask_local_cluster_gives_the_same_results(tmp_path):
    distributed = pytest.importorskip("distributed")
    _, serial, _ = _study(tmp_path, "serial", workers=1)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        _, on_dask, _ = _study(tmp_path, "dask", scheduler=cluster.scheduler_address)
    assert _content(serial) == _content(on_dask)


def test_unreachable_scheduler_is_an_input_error(tmp_path):
    pytest.importorskip("distributed")
    with pytest.raises(InputError, match="cannot connect"):
        _study(tmp_path, "x", scheduler="tcp://127.0.0.1:1")

