"""``lpvtool batch``: discovery, containment, timeouts, dead workers, JUnit, JSON, cache, Dask.

The folder ``tests/data/batch`` holds a certified spec (a copy of
``specs/mass_spring.yaml``), a not certified one (``specs/remark_3_1_2.yaml``),
malformed YAML, a hostile expression, ``victim.yaml`` (another certified copy)
and two files that ``--exclude`` leaves out.

Hangs, crashes and trivially fast runs are injected by passing a job function to
``run_batch`` (the module-level ``*_job`` functions below): a hanging job blocks
for good and a fast job returns at once, so that no test depends on how fast a
real check runs on this machine, or on which tests ran before it.

The JUnit output is validated against ``tests/data/junit.xsd`` with ``xmlschema``
when it is installed, else with a structural check written here over xml.etree.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner, Result

from lpvtool import __version__
from lpvtool.batch import (
    NO_SCENARIOS,
    BatchOptions,
    BatchResult,
    SpecCache,
    SpecFailure,
    SpecJob,
    SpecResult,
    batch_summary,
    find_specs,
    junit_xml,
    read_jobs,
    run_batch,
    run_spec,
)
from lpvtool.cli import app
from lpvtool.cli.batch import spec_exit_code, worst_exit_code
from lpvtool.errors import UsageError

DATA = Path(__file__).resolve().parents[1] / "data"
BATCH = DATA / "batch"
XSD = DATA / "junit.xsd"
EXCLUDES = ("--exclude", "drafts/*", "--exclude", "*_wip.yaml")
RUN_SPECS = ["certified.yaml", "hostile.yml", "malformed.yaml", "not_certified.yaml", "victim.yaml"]
VERDICT_TESTS = {"closed_loop_qs", "lq_cost", "l2_gain"}


# -- helpers -------------------------------------------------------------------


def run_cli(*args: object) -> Result:
    return CliRunner().invoke(app, [str(a) for a in args])


@pytest.fixture(autouse=True)
def _wide_console(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("COLUMNS", "1000")


# -- injected jobs (module level, so that they pickle by reference into workers) --------


def _is_victim(job: SpecJob) -> bool:
    return Path(job.path).name == "victim.yaml"


def fast_job(job: SpecJob, options: BatchOptions) -> SpecResult:
    """Trivially fast: a canned certified result, nothing computed."""
    report = {"name": Path(job.path).stem, "verdict": "certified", "tests": []}
    return SpecResult(job.path, job.sha256, "certified", report=report)


def hang_job(job: SpecJob, options: BatchOptions) -> SpecResult:
    """Blocks for good (until its worker is stopped)."""
    while True:
        time.sleep(3600)


def victim_hangs_job(job: SpecJob, options: BatchOptions) -> SpecResult:
    return hang_job(job, options) if _is_victim(job) else fast_job(job, options)


def victim_crashes_job(job: SpecJob, options: BatchOptions) -> SpecResult:
    if _is_victim(job):
        os._exit(1)
    return fast_job(job, options)


def pid_then_hang_job(job: SpecJob, options: BatchOptions) -> SpecResult:
    """Writes the worker's pid beside the spec, then hangs."""
    Path(job.path + ".pid").write_text(str(os.getpid()))
    return hang_job(job, options)


def raising_job(job: SpecJob, options: BatchOptions) -> SpecResult:
    raise RuntimeError("boom")


@pytest.fixture
def folder(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A copy of tests/data/batch as ./specs in a fresh working folder."""
    shutil.copytree(BATCH, tmp_path / "specs")
    monkeypatch.chdir(tmp_path)
    return Path("specs")


def without_times(x: Any) -> Any:
    """Drop every timing and run-placement field, recursively."""
    if isinstance(x, dict):
        return {
            k: without_times(v)
            for k, v in x.items()
            if k not in {"seconds", "time", "backend", "workers"}
        }
    if isinstance(x, list):
        return [without_times(v) for v in x]
    return x


def junit_without_times(text: str) -> str:
    root = ET.fromstring(text)
    for el in root.iter():
        el.attrib.pop("time", None)
    return ET.tostring(root, encoding="unicode")


def _check_counts(el: ET.Element, cases: list[ET.Element]) -> None:
    kinds = [
        next((c.tag for c in case if c.tag in ("failure", "error", "skipped")), None)
        for case in cases
    ]
    assert int(el.get("tests", -1)) == len(cases)
    assert int(el.get("failures", -1)) == kinds.count("failure")
    assert int(el.get("errors", -1)) == kinds.count("error")
    assert int(el.get("skipped", -1)) == kinds.count("skipped")
    float(el.get("time", "x"))


def _structural_validate(text: str) -> None:
    """The XSD's rules, checked by hand (used when xmlschema is not installed)."""
    root = ET.fromstring(text)
    assert root.tag == "testsuites"
    for suite in root:
        assert suite.tag == "testsuite" and suite.get("name")
        order = [c.tag for c in suite]
        allowed = ["properties", "testcase", "system-out", "system-err"]
        assert order == sorted(order, key=allowed.index), order
        for case in suite.iter("testcase"):
            assert case.get("name") and case.get("classname") is not None
            assert float(case.get("time", "-1")) >= 0
            tags = [c.tag for c in case]
            allowed_case = ["skipped", "error", "failure", "system-out", "system-err"]
            assert tags == sorted(tags, key=allowed_case.index), tags
            assert tags.count("skipped") <= 1


def validate_junit(text: str) -> ET.Element:
    """Validate against tests/data/junit.xsd and check every count; return the root."""
    try:
        import xmlschema
    except ImportError:
        _structural_validate(text)
    else:
        xmlschema.XMLSchema(str(XSD)).validate(text)
    root = ET.fromstring(text)
    all_cases: list[ET.Element] = []
    for suite in root.findall("testsuite"):
        cases = suite.findall("testcase")
        _check_counts(suite, cases)
        all_cases += cases
    _check_counts(root, all_cases)
    return root


def suites(root: ET.Element) -> dict[str, ET.Element]:
    return {Path(s.get("name", "")).name: s for s in root.findall("testsuite")}


def case_kinds(suite: ET.Element) -> dict[str, str | None]:
    return {
        c.get("name", ""): next(
            (x.tag for x in c if x.tag in ("failure", "error", "skipped")), None
        )
        for c in suite.findall("testcase")
    }


def folder_jobs() -> tuple[SpecJob, ...]:
    """The jobs of the folder's specs that ``EXCLUDES`` keeps (``RUN_SPECS``)."""
    return read_jobs(find_specs([BATCH], exclude=["drafts/*", "*_wip.yaml"]))


@pytest.fixture(scope="module")
def j1() -> BatchResult:
    """The folder run with one worker (no hooks): the reference for the other backends."""
    return run_batch(folder_jobs(), BatchOptions(), workers=1)


# -- finding specs ---------------------------------------------------------------


def test_find_specs_recursive_sorted_and_excluded(tmp_path: Path) -> None:
    every = [Path(p).relative_to(BATCH).as_posix() for p in find_specs([BATCH])]
    assert every == sorted(every)
    assert set(every) == {*RUN_SPECS, "drafts/draft.yaml", "not_ready_wip.yaml"}
    kept = find_specs([BATCH], exclude=["drafts/*", "*_wip.yaml"])
    assert [Path(p).name for p in kept] == RUN_SPECS
    # A folder name excludes the folder; a file PATH is taken as is; duplicates once.
    assert len(find_specs([BATCH], exclude=["drafts", "*_wip.yaml"])) == 5
    one = BATCH / "certified.yaml"
    assert find_specs([one, BATCH / "drafts", one]) == (str(one), str(BATCH / "drafts/draft.yaml"))
    assert find_specs([one], exclude=["certified.*"]) == ()
    # Hidden files and folders below a PATH are skipped.
    (tmp_path / ".hidden").mkdir()
    (tmp_path / ".hidden" / "a.yaml").write_text("name: a\n")
    (tmp_path / ".b.yaml").write_text("name: b\n")
    (tmp_path / "c.yml").write_text("name: c\n")
    (tmp_path / "notes.txt").write_text("not a spec\n")
    assert find_specs([tmp_path]) == (str(tmp_path / "c.yml"),)
    with pytest.raises(UsageError, match="no such file or folder"):
        find_specs([tmp_path / "missing"])


# -- the folder, end to end ----------------------------------------------------------


def test_folder_junit_json_and_exit_code(folder: Path) -> None:
    out = Path("out")
    out.mkdir()
    result = run_cli(
        "batch",
        folder,
        *EXCLUDES,
        "-j",
        2,
        "--junit",
        out / "junit.xml",
        "--json-file",
        out / "summary.json",
    )
    # Bad input (the malformed and the hostile spec) outranks 1.
    assert result.exit_code == 2, (result.output, result.exception)
    assert "Traceback" not in result.output
    assert not Path("LPVTOOL_PWNED").exists()
    assert sorted(p.name for p in out.iterdir()) == ["junit.xml", "summary.json"]  # no temp files

    summary = json.loads((out / "summary.json").read_text())
    assert summary["exit_code"] == 2
    assert summary["counts"] == {
        "certified": 2,
        "refuted": 0,
        "conditions_infeasible": 1,
        "inconclusive": 0,
        "error": 2,
        "cached": 0,
        "total": 5,
    }
    specs = {Path(s["spec"]).name: s for s in summary["specs"]}
    assert list(specs) == RUN_SPECS
    assert [s["spec"] for s in summary["specs"]] == [str(folder / n) for n in RUN_SPECS]
    outcome = {
        n: (s["outcome"], s["exit_code"], s["error"] and s["error"]["kind"])
        for n, s in specs.items()
    }
    assert outcome == {
        "certified.yaml": ("certified", 0, None),
        "hostile.yml": ("error", 2, "bad_input"),
        "malformed.yaml": ("error", 2, "bad_input"),
        "not_certified.yaml": ("conditions_infeasible", 3, None),
        "victim.yaml": ("certified", 0, None),
    }
    assert "invalid YAML" in specs["malformed.yaml"]["error"]["message"]
    assert "malformed.yaml:5:" in specs["malformed.yaml"]["error"]["message"]
    assert "only the functions" in specs["hostile.yml"]["error"]["message"]
    assert specs["not_certified.yaml"]["report"]["verdict"] == "conditions_infeasible"

    # The report is exactly `lpvtool check SPEC --json` for the same path (times aside).
    single = run_cli("check", folder / "certified.yaml", "--json")
    assert single.exit_code == 0
    assert without_times(specs["certified.yaml"]["report"]) == without_times(
        json.loads(single.stdout)
    )

    root = validate_junit((out / "junit.xml").read_text(encoding="utf-8"))
    by_spec = suites(root)
    assert list(by_spec) == RUN_SPECS
    cert = by_spec["certified.yaml"]
    test_names = [t["name"] for t in specs["certified.yaml"]["report"]["tests"]]
    assert [c.get("name") for c in cert.findall("testcase")] == test_names
    assert {c.get("classname") for c in cert.findall("testcase")} == {
        str(folder / "certified.yaml")
    }
    kinds = case_kinds(cert)
    assert all(kinds[n] is None for n in VERDICT_TESTS)
    assert kinds["open_loop_qs"] == "skipped"  # informational, not a requirement
    assert int(cert.get("failures", -1)) == 0 and int(cert.get("errors", -1)) == 0
    bad = case_kinds(by_spec["not_certified.yaml"])
    assert all(bad[n] == "failure" for n in VERDICT_TESTS)
    for name in ("malformed.yaml", "hostile.yml"):
        cases = by_spec[name].findall("testcase")
        assert [(c.get("name"), case_kinds(by_spec[name])["check"]) for c in cases] == [
            ("check", "error")
        ]
        message = cases[0].find("error").get("message")  # type: ignore[union-attr]
        assert message == specs[name]["error"]["message"]
    assert int(root.get("failures", -1)) == 3 and int(root.get("errors", -1)) == 2

    shown = " ".join(result.stdout.split())
    assert "conditions infeasible" in shown and "only the functions" in shown
    assert (
        "5 specs: 2 certified, 0 refuted, 1 conditions infeasible, 0 inconclusive, 2 error"
        in " ".join(result.stderr.split())
    )


SPECS = DATA.parent.parent / "specs"


@pytest.mark.parametrize(
    ("names", "extra"),
    [
        (("mass_spring.yaml", "buck_inv_r.yaml", "remark_3_1_2.yaml"), ()),
        (("mass_spring.yaml", "remark_3_1_2.yaml", "buck_inv_r.yaml"), ("--cover",)),
        (("vertex_trap.yaml",), ("--gamma", "2", "--grid", "3", "--no-scale")),
    ],
)
def test_reports_match_check_json(names: tuple[str, ...], extra: tuple[str, ...]) -> None:
    """Each spec's entry is what `lpvtool check SPEC --json` prints (times aside), or its error."""
    paths = [str(SPECS / n) for n in names if (SPECS / n).is_file()]
    options = BatchOptions(
        gamma=2.0 if "--gamma" in extra else None,
        grid=3 if "--grid" in extra else 11,
        scale="--no-scale" not in extra,
        cover="--cover" in extra,
    )
    res = run_batch(read_jobs(paths), options, workers=2)
    for r in res.results:
        single = run_cli("check", r.spec, "--json", *extra)
        assert spec_exit_code(r) == single.exit_code, (r.spec, r.error, single.stderr)
        if r.report is not None:
            assert without_times(r.report) == without_times(json.loads(single.stdout)), r.spec
        else:
            assert r.error is not None
            assert " ".join(single.stderr.split()) == "error: " + " ".join(r.error.message.split())


def test_exit_code_precedence() -> None:
    assert worst_exit_code([]) == 0
    assert worst_exit_code([0, 1]) == 1
    assert worst_exit_code([0, 1, 3]) == 3
    assert worst_exit_code([3, 2, 1, 0]) == 2
    died = SpecResult("a.yaml", None, "error", error=SpecFailure("worker_died", "x"))
    bad = SpecResult("a.yaml", None, "error", error=SpecFailure("bad_input", "x"))
    assert spec_exit_code(died) == 3 and spec_exit_code(bad) == 2
    assert spec_exit_code(SpecResult("a.yaml", None, "inconclusive")) == 3


def test_usage_errors(folder: Path) -> None:
    for args, needle in (
        (("batch", "nowhere"), "no such file or folder"),
        (("batch", folder, "--exclude", "*"), "no *.yaml or *.yml specs"),
        (("batch", folder, "--solver", "nosuch"), "nosuch"),
        (("batch", folder, "--timeout", "0"), "--timeout"),
        (("batch", folder, "--gamma", "-1"), "--gamma"),
    ):
        result = run_cli(*args)
        assert result.exit_code == 2, (args, result.output)
        assert needle in " ".join(result.stderr.split()), (args, result.stderr)


# -- parallelism and Dask ----------------------------------------------------------------


def test_j1_and_j2_agree(j1: BatchResult) -> None:
    j2 = run_batch(folder_jobs(), BatchOptions(), workers=2)
    assert j1.workers == 1 and j2.workers == 2
    assert [r.spec for r in j2.results] == [r.spec for r in j1.results]
    assert without_times(batch_summary(j2, BatchOptions())) == without_times(
        batch_summary(j1, BatchOptions())
    )
    assert junit_without_times(junit_xml(j1.results)) == junit_without_times(junit_xml(j2.results))
    assert [r.outcome for r in j1.results] == [
        "certified",
        "error",
        "error",
        "conditions_infeasible",
        "certified",
    ]


@contextmanager
def local_dask_cluster() -> Iterator[Any]:
    """Two single-threaded worker processes on this machine (skips without distributed)."""
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
    ) as cluster:
        yield cluster


@pytest.fixture(scope="module")
def dask_cluster() -> Iterator[Any]:
    with local_dask_cluster() as cluster:
        yield cluster


def test_dask_agrees_with_local_pool(j1: BatchResult, dask_cluster: Any) -> None:
    on_dask = run_batch(folder_jobs(), BatchOptions(), dask=dask_cluster.scheduler_address)
    assert on_dask.backend == "dask" and on_dask.workers == 2
    assert without_times(batch_summary(on_dask, BatchOptions())) == without_times(
        batch_summary(j1, BatchOptions())
    )
    assert junit_without_times(junit_xml(on_dask.results)) == junit_without_times(
        junit_xml(j1.results)
    )


@pytest.fixture
def dask_cluster_to_spoil() -> Iterator[Any]:
    """A cluster of its own for a test that leaves a worker thread hanging.

    A cancelled Dask task keeps its worker thread until it returns, and a hanging
    job never does: sharing the cluster would leave the other tests a worker short.
    The workers run one fast job first, so that a timeout never has to cover their
    first imports.
    """
    with local_dask_cluster() as cluster:
        jobs = read_jobs([str(BATCH / "certified.yaml"), str(BATCH / "not_certified.yaml")])
        run_batch(jobs, BatchOptions(), dask=cluster.scheduler_address, job=fast_job)
        yield cluster


def test_dask_timeout_cancels(dask_cluster_to_spoil: Any) -> None:
    jobs = read_jobs([str(BATCH / "victim.yaml"), str(BATCH / "certified.yaml")])
    res = run_batch(
        jobs,
        BatchOptions(timeout=5),
        dask=dask_cluster_to_spoil.scheduler_address,
        job=victim_hangs_job,
    )
    by = {Path(r.spec).name: r for r in res.results}
    assert by["certified.yaml"].outcome == "certified"
    assert by["victim.yaml"].error is not None and by["victim.yaml"].error.kind == "timeout"
    assert "the Dask task was cancelled" in by["victim.yaml"].error.message
    assert spec_exit_code(by["victim.yaml"]) == 3


def test_dask_unreachable_is_usage_error() -> None:
    dask = pytest.importorskip("dask")
    pytest.importorskip("distributed")
    jobs = read_jobs([str(BATCH / "certified.yaml")])
    with dask.config.set({"distributed.comm.timeouts.connect": "1s"}):
        with pytest.raises(UsageError, match="cannot connect"):
            run_batch(jobs, BatchOptions(), dask="tcp://127.0.0.1:9")


# -- containment -----------------------------------------------------------------------


def test_dead_worker_is_reported_and_the_rest_go_on() -> None:
    names = ["victim.yaml", "certified.yaml", "not_certified.yaml"]
    jobs = read_jobs([str(BATCH / n) for n in names])
    # One worker: it dies first, then is replaced for the others.
    res = run_batch(jobs, BatchOptions(), workers=1, job=victim_crashes_job)
    by = {Path(r.spec).name: r for r in res.results}
    assert by["victim.yaml"].outcome == "error"
    assert by["victim.yaml"].error == SpecFailure("worker_died", "worker died with exit code 1")
    assert by["certified.yaml"].outcome == "certified"
    assert by["not_certified.yaml"].outcome == "certified"  # the fast stand-in's answer
    assert [spec_exit_code(r) for r in res.results] == [0, 0, 3]


@pytest.mark.parametrize("workers", [1, 2])
def test_timeout_stops_a_hanging_spec_and_the_rest_go_on(workers: int) -> None:
    names = ["victim.yaml", "certified.yaml", "not_certified.yaml"]
    jobs = read_jobs([str(BATCH / n) for n in names])
    # The clock starts when a worker starts the spec, so a fast job cannot time out
    # however slowly its fresh worker starts; the hanging one always does.
    res = run_batch(jobs, BatchOptions(timeout=1), workers=workers, job=victim_hangs_job)
    by = {Path(r.spec).name: r for r in res.results}
    assert by["victim.yaml"].error == SpecFailure(
        "timeout", "timed out after 1 s; the worker was stopped"
    )
    assert by["certified.yaml"].outcome == "certified"
    assert by["not_certified.yaml"].outcome == "certified"
    assert spec_exit_code(by["victim.yaml"]) == 3


def test_an_escaping_job_error_is_contained() -> None:
    (job,) = read_jobs([str(BATCH / "certified.yaml")])
    (r,) = run_batch([job], BatchOptions(), workers=1, job=raising_job).results
    assert r.outcome == "error" and r.error is not None and r.error.kind == "internal"
    assert r.error.message.startswith("internal error: RuntimeError: boom.")


_SIGNAL_SCRIPT = textwrap.dedent(
    """
    import sys
    sys.path.insert(0, sys.argv[1])
    from test_batch import pid_then_hang_job
    from lpvtool.batch import BatchOptions, read_jobs, run_batch
    from lpvtool.cli.batch import stop_workers_on_signals

    if __name__ == "__main__":
        with stop_workers_on_signals():
            run_batch(read_jobs([sys.argv[2]]), BatchOptions(), workers=1, job=pid_then_hang_job)
    """
)


def _gone(pid: int) -> bool:
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except FileNotFoundError:
        return True
    return "\nState:\tZ" in status  # a zombie has ended; only its parent's wait is missing


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc")
@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGHUP])
def test_sigterm_and_sighup_stop_the_workers(tmp_path: Path, signum: int) -> None:
    """Issue 13.11: what `timeout` or a CI cancel sends must not leave an orphan worker."""
    spec = tmp_path / "victim.yaml"
    shutil.copy(BATCH / "victim.yaml", spec)
    script = tmp_path / "run.py"
    script.write_text(_SIGNAL_SCRIPT)
    proc = subprocess.Popen(
        [sys.executable, str(script), str(Path(__file__).parent), str(spec)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    pid_file = Path(str(spec) + ".pid")
    worker = None
    try:
        for _ in range(1200):  # waits for the worker to start, however loaded the machine
            if pid_file.exists() and pid_file.read_text():
                worker = int(pid_file.read_text())
                break
            assert proc.poll() is None, proc.stderr.read() if proc.stderr else ""
            time.sleep(0.1)
        assert worker is not None, "the worker never started"
        proc.send_signal(signum)
        assert proc.wait(timeout=120) == -signum
        for _ in range(600):
            if _gone(worker):
                break
            time.sleep(0.1)
        assert _gone(worker), f"worker {worker} outlived the batch"
    finally:
        if proc.poll() is None:
            proc.kill()
        if worker is not None and not _gone(worker):
            os.kill(worker, signal.SIGKILL)


# -- cache ---------------------------------------------------------------------------------


def test_cache_hits_and_misses(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    specs = Path("specs")
    specs.mkdir()
    for name in ("certified.yaml", "not_certified.yaml", "malformed.yaml"):
        shutil.copy(BATCH / name, specs / name)

    def run(*extra: object) -> dict[str, Any]:
        result = run_cli("batch", specs, "-j", 2, "--cache", "cache", "-o", "s.json", *extra)
        assert result.exit_code == 2, (result.output, result.exception)
        summary = json.loads(Path("s.json").read_text())
        return {Path(s["spec"]).name: s for s in summary["specs"]}

    first = run()
    assert not any(s["cached"] for s in first.values())
    entries = sorted(p.name for p in Path("cache").iterdir())
    assert len(entries) == 3 and all(e.endswith(".json") for e in entries)  # no temp files

    second = run()
    assert all(s["cached"] for s in second.values())
    assert all(any(n.startswith("cached:") for n in s["notes"]) for s in second.values())
    assert without_times(second["certified.yaml"]["report"]) == without_times(
        first["certified.yaml"]["report"]
    )
    assert second["malformed.yaml"]["error"] == first["malformed.yaml"]["error"]

    # Touching the content of one spec misses for it alone.
    spec = specs / "certified.yaml"
    spec.write_text(spec.read_text() + "# edited\n")
    third = run()
    assert {n: s["cached"] for n, s in third.items()} == {
        "certified.yaml": False,
        "malformed.yaml": True,
        "not_certified.yaml": True,
    }
    # Another γ misses for every spec, including the malformed one (options are in the key).
    fourth = run("--gamma", "1.0")
    assert not any(s["cached"] for s in fourth.values())
    assert fourth["certified.yaml"]["report"]["verdict"] == "certified"
    assert run("--gamma", "1.0")["certified.yaml"]["cached"]


#: A signing secret for caches built in these tests (the CLI reads the real one).
TEST_SECRET = b"a secret for the tests of lpvtool's batch cache"


def test_cache_key_covers_version_and_options(tmp_path: Path) -> None:
    cache = SpecCache(tmp_path, secret=TEST_SECRET)
    (job,) = read_jobs([str(BATCH / "certified.yaml")])
    base = cache.key(job, BatchOptions())
    assert cache.key(job, BatchOptions(timeout=5)) == base  # timeout does not change results
    for other in (
        BatchOptions(gamma=1.0),
        BatchOptions(solver="cvxopt"),
        BatchOptions(grid=0),
        BatchOptions(scale=False),
        BatchOptions(cover=True),
        BatchOptions(simulate=True),
    ):
        assert cache.key(job, other) != base
    shutil.copy(BATCH / "certified.yaml", tmp_path / "copy.yaml")
    (moved,) = read_jobs([str(tmp_path / "copy.yaml")])
    assert moved.sha256 == job.sha256
    assert cache.key(moved, BatchOptions()) != base  # the path is in the report
    # Timeouts, dead workers and internal errors are never stored.
    for kind in ("timeout", "worker_died", "internal"):
        failed = SpecResult(job.path, job.sha256, "error", error=SpecFailure(kind, "x"))
        assert not cache.store(job, BatchOptions(), failed)
    assert cache.lookup(job, BatchOptions()) is None


def test_a_tampered_cache_entry_is_recomputed_never_trusted(tmp_path: Path) -> None:
    """Issue 13.12: editing `outcome` in an entry must not make a failure certified."""
    cache = SpecCache(tmp_path / "cache", secret=TEST_SECRET)
    (job,) = read_jobs([str(BATCH / "not_certified.yaml")])
    first = run_batch([job], BatchOptions(grid=0), workers=1, cache=cache).results[0]
    assert first.outcome == "conditions_infeasible"
    options = BatchOptions(grid=0)
    entry_file = cache.directory / f"{cache.key(job, options)}.json"
    pristine = entry_file.read_text()
    assert cache.lookup(job, options) is not None  # an honest entry is a hit

    # 1. Only the outcome edited: the content hash no longer matches.
    entry = json.loads(pristine)
    entry["result"]["outcome"] = "certified"
    entry_file.write_text(json.dumps(entry))
    assert cache.lookup(job, options) is None
    again = run_batch([job], options, workers=1, cache=cache).results[0]
    assert again.outcome == "conditions_infeasible" and not again.cached

    # 2. Outcome and verdict edited, and the hash recomputed: the report's own tests
    #    still say infeasible, so the entry claims more than it shows: a miss.
    entry = json.loads(pristine)
    entry["result"]["outcome"] = "certified"
    entry["result"]["verdict"] = "certified"
    entry["result"]["report"]["verdict"] = "certified"
    import hashlib

    body = json.dumps(entry["result"], sort_keys=True, allow_nan=False, separators=(",", ":"))
    entry["content_sha256"] = hashlib.sha256(body.encode()).hexdigest()
    entry_file.write_text(json.dumps(entry))
    assert cache.lookup(job, options) is None
    assert (
        run_batch([job], options, workers=1, cache=cache).results[0].outcome
        == "conditions_infeasible"
    )

    # 2b. A forged entry that is consistent throughout (every counted test certified,
    #     content hash recomputed) still lacks the signature: a miss, never a certificate.
    entry = json.loads(pristine)
    entry["result"]["outcome"] = "certified"
    entry["result"]["report"]["verdict"] = "certified"
    for test in entry["result"]["report"]["tests"]:
        test["status"] = "certified"
    body = json.dumps(entry["result"], sort_keys=True, allow_nan=False, separators=(",", ":"))
    entry["content_sha256"] = hashlib.sha256(body.encode()).hexdigest()
    entry_file.write_text(json.dumps(entry))
    assert cache.lookup(job, options) is None
    entry.pop("hmac_sha256")
    entry_file.write_text(json.dumps(entry))
    assert cache.lookup(job, options) is None
    assert (
        run_batch([job], options, workers=1, cache=cache).results[0].outcome
        == "conditions_infeasible"
    )

    # 2c. The same entry signed under another secret is a miss too.
    other = SpecCache(cache.directory, secret=b"another machine's secret key")
    entry_file.write_text(pristine)
    assert cache.lookup(job, options) is not None
    assert other.lookup(job, options) is None

    # 3. An entry stored under another key (other options, version or content) is a miss.
    entry = json.loads(pristine)
    entry["key"]["lpvtool"] = "0.0.0"
    entry_file.write_text(json.dumps(entry))
    assert cache.lookup(job, options) is None

    # 4. A certified spec's entry cannot be moved under a failing spec's name.
    (good,) = read_jobs([str(BATCH / "certified.yaml")])
    run_batch([good], options, workers=1, cache=cache)
    good_file = cache.directory / f"{cache.key(good, options)}.json"
    entry_file.write_text(good_file.read_text())
    assert cache.lookup(job, options) is None
    assert (
        run_batch([job], options, workers=1, cache=cache).results[0].outcome
        == "conditions_infeasible"
    )


# -- simulation ------------------------------------------------------------------------------


def test_a_failing_simulation_is_contained() -> None:
    path = str(BATCH / "certified.yaml")
    data = Path(path).read_bytes() + b"\nsimulations:\n  a: {t_final: 1, parameters: {theta: 2}}\n"

    def broken(prepared: Any) -> Any:
        raise RuntimeError("boom")

    r = run_spec(path, data, BatchOptions(simulate=True, grid=0), simulate=broken)
    assert r.outcome == "error" and r.report is not None  # the check report is kept
    assert r.error is not None and r.error.kind == "internal" and "boom" in r.error.message
    root = validate_junit(junit_xml([r]))
    assert case_kinds(root.findall("testsuite")[0])["simulate"] == "error"


SIMULATED = (
    (BATCH / "certified.yaml").read_text()
    + """
simulations:
  short:
    t_final: 2
    x0: [1, 0]
    parameters: {theta: "2 + sin(t)"}
"""
)


def test_simulate_gives_what_lpvtool_simulate_json_gives(tmp_path: Path) -> None:
    """The batch simulates through pipeline.simulate_spec, as `lpvtool simulate SPEC --json`."""
    from lpvtool.pipeline.run import prepare
    from lpvtool.pipeline.simulate import simulate_spec
    from lpvtool.report.build import simulation_report
    from lpvtool.spec import load_spec

    spec = tmp_path / "simulated.yaml"
    spec.write_text(SIMULATED)
    res = run_batch(
        read_jobs([str(spec), str(BATCH / "certified.yaml")]),
        BatchOptions(simulate=True),
        workers=2,
    )
    with_sim, without = sorted(res.results, key=lambda r: r.spec != str(spec))
    assert with_sim.outcome == "certified" and with_sim.error is None, with_sim.error
    direct = simulation_report(simulate_spec(prepare(load_spec(spec), str(spec))), str(spec))
    assert without_times(with_sim.simulation) == without_times(direct)
    assert without.outcome == "certified" and without.notes == (NO_SCENARIOS,)
    root = validate_junit(junit_xml(res.results))
    assert case_kinds(suites(root)["simulated.yaml"])["simulate"] is None


def test_a_failing_simulation_is_a_simulate_error_in_junit() -> None:
    report = {"name": "m", "verdict": "certified", "tests": []}
    failure = SpecFailure("bad_input", "x.yaml: simulations.s.t_final: expected t_final > 0")
    r = SpecResult("x.yaml", "0" * 64, "error", report=report, error=failure)
    root = validate_junit(junit_xml([r]))
    assert case_kinds(root.findall("testsuite")[0])["simulate"] == "error"


# -- JUnit mapping on made-up reports ---------------------------------------------------------


def test_junit_mapping_of_every_status() -> None:
    def test(name: str, status: str, role: str) -> dict[str, Any]:
        return {
            "name": name,
            "status": status,
            "role": role,
            "message": f"{name} is {status}",
            "solver": {"seconds": 0.25},
        }

    report = {
        "name": "made_up",
        "verdict": "inconclusive",
        "tests": [
            test("closed_loop_qs", "certified", "closed_loop"),
            test("lq_cost", "inconclusive", "closed_loop"),
            test("l2_gain", "not_applicable", "closed_loop"),
            test("closed_loop_qs.paper_vertex", "vertex_only", "paper"),
            test("central_point", "infeasible", "central"),
        ],
    }
    results = [
        SpecResult("a/made_up.yaml", "0" * 64, "inconclusive", report=report, seconds=1.5),
        SpecResult(
            "a/crash.yaml",
            None,
            "error",
            seconds=2.0,
            error=SpecFailure("internal", "internal error: \x00bad <&> 'x'", "tb\x07"),
        ),
        SpecResult(
            "a/cached.yaml",
            "1" * 64,
            "certified",
            cached=True,
            report={"verdict": "certified", "tests": []},
            notes=("cached: …",),
        ),
    ]
    root = validate_junit(junit_xml(results, seconds=3.0))
    assert root.get("time") == "3.000"
    made_up = suites(root)["made_up.yaml"]
    assert case_kinds(made_up) == {
        "closed_loop_qs": None,
        "lq_cost": "error",
        "l2_gain": "error",
        "closed_loop_qs.paper_vertex": "skipped",
        "central_point": "skipped",
    }
    assert made_up.get("time") == "1.500"
    assert {c.get("time") for c in made_up.findall("testcase")} == {"0.250"}
    crash = suites(root)["crash.yaml"].find("testcase/error")
    assert crash is not None and crash.get("type") == "internal"
    assert "<&>" in (crash.get("message") or "") and "\x00" not in (crash.get("message") or "")
    props = {p.get("name"): p.get("value") for p in suites(root)["cached.yaml"].iter("property")}
    assert props["cached"] == "true" and props["lpvtool"] == __version__


def test_the_cache_secret_lives_outside_the_cache(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Issue 13.12: the signing key is created once, private, in the config folder."""
    from lpvtool.cli.cache_key import CACHE_KEY_ENV, cache_secret

    monkeypatch.delenv(CACHE_KEY_ENV, raising=False)
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "config"))
    first = cache_secret()
    key_file = tmp_path / "config" / "lpvtool" / "cache.key"
    assert key_file.read_bytes() == first and len(first) >= 32
    assert key_file.stat().st_mode & 0o777 == 0o600
    assert cache_secret() == first  # created once, then reused
    monkeypatch.setenv(CACHE_KEY_ENV, "ci-secret")
    assert cache_secret() == b"ci-secret"

    monkeypatch.delenv(CACHE_KEY_ENV)
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    monkeypatch.setenv("XDG_CONFIG_HOME", str(blocker))
    with pytest.raises(OSError, match=CACHE_KEY_ENV):
        cache_secret()
    with pytest.raises(ValueError, match="secret"):
        SpecCache(tmp_path, secret=b"")  # the batch layer never falls back to reading one
