"""Where the reports go and how big they get: --drt-report and --drt-report-json never replace
anything but a regular file, a report that cannot be written at the end is said after the drt
summary without changing the exit code, and planner text and long paths are capped in the data."""

import json
import os
import socket
import stat

import numpy as np
import pytest

from pytest_drt import files
from pytest_drt.oracle import judge
from pytest_drt.outcome import PATH_POINTS, TEXT_CAP, cap_text, drawn_path, scenario_data
from pytest_drt.plugin import reporting
from pytest_drt.records import ScenarioRecord, TrialRecord
from pytest_drt.scenario import Workspace
from pytest_drt.settings import make_settings

OPTIONS = ("--drt-report", "--drt-report-json")

PASSING = """
import pytest
from planners import below, straight

@pytest.mark.drt(budget=250, iterations=5)
def test_passes(drt_scenarios):
    drt_scenarios.check(below)
"""

FAILING = """
@pytest.mark.drt(budget=130, iterations=5)
def test_collides(drt_scenarios):
    drt_scenarios.check(straight)
"""


@pytest.fixture
def dev_null():
    """/dev/null, put back as the character device it is should a test replace it."""
    yield "/dev/null"
    if not stat.S_ISCHR(os.lstat("/dev/null").st_mode):  # pragma: no cover - only when the plugin broke it
        os.unlink("/dev/null")
        os.mknod("/dev/null", 0o666 | stat.S_IFCHR, os.makedev(1, 3))
        os.chmod("/dev/null", 0o666)


def assert_refused_at_start(result, option, given, what):
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    error = result.stderr.str()
    assert f"{option}={given}: that is {what}" in error and "not a regular file" in error
    assert "passed" not in result.stdout.str() and "drt summary" not in result.stdout.str()


@pytest.mark.skipif(not os.path.exists("/dev/null"), reason="needs /dev/null")
@pytest.mark.parametrize("option", OPTIONS)
def test_dev_null_is_refused_at_start_and_stays_a_device(pytester, shared_planners, dev_null, option):
    pytester.makepyfile(test_drt=PASSING)
    result = pytester.runpytest(f"{option}={dev_null}", "--drt-no-db")
    assert_refused_at_start(result, option, dev_null, "a character device")
    assert stat.S_ISCHR(os.stat(dev_null).st_mode)


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
@pytest.mark.parametrize("option", OPTIONS)
def test_a_fifo_is_refused_at_start(pytester, shared_planners, option):
    pytester.makepyfile(test_drt=PASSING)
    os.mkfifo(pytester.path / "pipe")
    result = pytester.runpytest(f"{option}=pipe", "--drt-no-db")
    assert_refused_at_start(result, option, "pipe", "a FIFO (named pipe)")
    assert stat.S_ISFIFO(os.lstat(pytester.path / "pipe").st_mode)


@pytest.mark.parametrize("option", OPTIONS)
def test_a_directory_is_refused_at_start(pytester, shared_planners, option):
    pytester.makepyfile(test_drt=PASSING)
    pytester.mkdir("out")
    result = pytester.runpytest(f"{option}=out", "--drt-no-db")
    assert_refused_at_start(result, option, "out", "a directory")
    assert (pytester.path / "out").is_dir() and not list((pytester.path / "out").iterdir())


@pytest.mark.skipif(not hasattr(socket, "AF_UNIX"), reason="needs Unix sockets")
def test_a_socket_is_refused_at_start(pytester, shared_planners):
    pytester.makepyfile(test_drt=PASSING)
    with socket.socket(socket.AF_UNIX) as listening:
        listening.bind("s.sock")  # relative: pytester runs in its directory, and socket paths are short
        result = pytester.runpytest("--drt-report-json=s.sock", "--drt-no-db")
    assert_refused_at_start(result, "--drt-report-json", "s.sock", "a socket")


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
def test_a_symlink_is_written_through_to_its_target_but_never_to_a_fifo(pytester, shared_planners):
    """The documented choice: a symlink is followed, the report replaces its target (a regular
    file, or none yet) and the link stays; a link to something else is refused like the thing."""
    pytester.makepyfile(test_drt=PASSING)
    pytester.mkdir("real")
    (pytester.path / "real" / "report.json").write_text("old")
    (pytester.path / "link.json").symlink_to(pytester.path / "real" / "report.json")
    (pytester.path / "new.json").symlink_to(pytester.path / "real" / "new.json")  # nothing there yet
    result = pytester.runpytest("--drt-report-json=link.json", "--drt-report=new.json", "--drt-no-db")
    result.assert_outcomes(passed=1)
    assert (pytester.path / "link.json").is_symlink() and (pytester.path / "new.json").is_symlink()
    assert json.loads((pytester.path / "real" / "report.json").read_text())["tests"][0]["outcome"] == "passed"
    assert (pytester.path / "real" / "new.json").read_text().startswith("<!DOCTYPE html>")
    assert sorted(p.name for p in (pytester.path / "real").iterdir()) == ["new.json", "report.json"]

    os.mkfifo(pytester.path / "real" / "pipe")
    (pytester.path / "to-pipe").symlink_to(pytester.path / "real" / "pipe")
    refused = pytester.runpytest("--drt-report-json=to-pipe", "--drt-no-db")
    assert_refused_at_start(refused, "--drt-report-json", "to-pipe", "a FIFO (named pipe)")
    assert "the symbolic link's target" in refused.stderr.str()
    assert stat.S_ISFIFO(os.lstat(pytester.path / "real" / "pipe").st_mode)
    assert (pytester.path / "to-pipe").is_symlink()


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
def test_write_replaces_a_regular_file_and_refuses_anything_else(tmp_path):
    report = tmp_path / "report.json"
    report.write_text("old")
    reporting._write(report, "new")
    assert report.read_text() == "new" and [p.name for p in tmp_path.iterdir()] == ["report.json"]
    (tmp_path / "out").mkdir()
    with pytest.raises(reporting.NotRegularFile, match="out is a directory, not a regular file: left as it is"):
        reporting._write(tmp_path / "out", "new")
    os.mkfifo(tmp_path / "pipe")
    with pytest.raises(reporting.NotRegularFile, match=r"pipe is a FIFO \(named pipe\), not a regular file"):
        reporting._write(tmp_path / "pipe", "new")
    assert stat.S_ISFIFO(os.lstat(tmp_path / "pipe").st_mode)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "pipe", "report.json"]


def test_write_leaves_no_temporary_file_and_never_writes_through_one(tmp_path, monkeypatch):
    report = tmp_path / "report.json"
    with pytest.raises(UnicodeEncodeError):
        reporting._write(report, "\ud800")  # fails half way: nothing is left behind
    assert list(tmp_path.iterdir()) == []
    bystander = tmp_path / "bystander"
    bystander.write_text("keep")
    names = iter(["taken", "free"])
    monkeypatch.setattr(files.secrets, "token_hex", lambda size: next(names))
    (tmp_path / ".report.json.taken.tmp").symlink_to(bystander)  # the first temporary name is taken
    reporting._write(report, "new")
    assert report.read_text() == "new" and bystander.read_text() == "keep"
    assert (tmp_path / ".report.json.taken.tmp").is_symlink()


SABOTAGE = """
import os, shutil

def test_zz_sabotage():
    how = os.environ["DRT_SABOTAGE"]
    if how == "remove":
        shutil.rmtree("out")
    else:
        os.unlink("out/report.json")
        os.mkfifo("out/report.json")
"""


@pytest.mark.usefixtures("shared_planners")
@pytest.mark.parametrize("how", ["remove", "fifo"])
@pytest.mark.parametrize("failing", [False, True], ids=["all-pass", "one-fails"])
def test_a_report_that_cannot_be_written_at_the_end_is_said_after_the_summary(pytester, monkeypatch, how, failing):
    if how == "fifo" and not hasattr(os, "mkfifo"):
        pytest.skip("needs FIFOs")
    monkeypatch.setenv("DRT_SABOTAGE", how)
    pytester.makepyfile(test_drt=PASSING + (FAILING if failing else "") + SABOTAGE)
    pytester.mkdir("out")
    (pytester.path / "out" / "report.json").write_text("{}")
    result = pytester.runpytest("--drt-report-json=out/report.json", "--drt-report=out/report.html", "--drt-no-db")
    assert result.ret == (pytest.ExitCode.TESTS_FAILED if failing else pytest.ExitCode.OK)
    result.assert_outcomes(passed=2, failed=int(failing))
    output = result.stdout.str() + result.stderr.str()
    assert "INTERNALERROR" not in output and "Traceback" not in output
    lines = result.stdout.lines
    summary = next(i for i, line in enumerate(lines) if "drt summary" in line)
    json_path, html_path = pytester.path / "out" / "report.json", pytester.path / "out" / "report.html"
    if how == "remove":
        missing = "[Errno 2] No such file or directory"
        expected = [f"drt report: could not write {json_path}: {missing}"]
        expected.append(f"drt report: could not write {html_path}: {missing}")
    else:
        expected = [
            f"drt report: could not write {json_path}: {json_path} is a FIFO (named pipe), not a regular file:"
            " left as it is",
            f"drt report: {html_path}",
        ]
        assert stat.S_ISFIFO(os.lstat(json_path).st_mode)
        assert sorted(p.name for p in json_path.parent.iterdir()) == ["report.html", "report.json"]
    said = [i for i, line in enumerate(lines) if line.startswith("drt report: ")]
    assert [lines[i] for i in said] == sorted(expected, key=lambda line: "could not" in line)  # failures last
    assert all(i > summary for i in said)
    assert any("test_drt.py::test_passes" in line for line in lines[summary:])


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full (Linux)")
def test_a_full_disk_at_the_end_is_said_after_the_summary(pytester, shared_planners, monkeypatch):
    """Writing the temporary file fails as on a full disk: /dev/full stands in for it."""
    pytester.makepyfile(test_drt=PASSING + FAILING)
    temporary = pytester.path / ".report.json.tmp"
    monkeypatch.setattr(files, "_temporary", lambda target: (temporary, os.open("/dev/full", os.O_WRONLY)))
    result = pytester.runpytest("--drt-report-json=report.json", "--drt-no-db")
    assert result.ret == pytest.ExitCode.TESTS_FAILED
    lines = result.stdout.lines
    said = lines.index(
        f"drt report: could not write {pytester.path / 'report.json'}: [Errno 28] No space left on device"
    )
    assert said > next(i for i, line in enumerate(lines) if "drt summary" in line)
    assert "INTERNALERROR" not in result.stdout.str() + result.stderr.str()
    assert not (pytester.path / "report.json").exists()


def test_cap_text_keeps_the_head_and_the_tail():
    assert cap_text("short") == "short" and cap_text("y" * TEXT_CAP) == "y" * TEXT_CAP
    text = "head" + "x" * 10_000_000 + "tail"
    capped = cap_text(text)
    cut = len(text) - TEXT_CAP
    assert capped.startswith("head") and capped.endswith("tail")
    assert f"\n... [{cut} characters cut] ...\n" in capped
    assert len(capped) == TEXT_CAP + len(f"\n... [{cut} characters cut] ...\n")


RAISING = """
import pytest

def raising(scenario):
    raise ValueError("x" * 10_000_000)

class Exploding:
    def __iter__(self):
        raise ValueError("y" * 10_000_000)

@pytest.mark.drt(budget=250, iterations=5)
def test_raises(drt_scenarios):
    drt_scenarios.check(raising)

@pytest.mark.drt(budget=250, iterations=5)
def test_explodes(drt_scenarios):
    drt_scenarios.check(lambda scenario: Exploding())
"""


def test_a_planners_ten_megabyte_message_is_cut_in_the_reports(pytester):
    pytester.makepyfile(test_drt=RAISING)
    result = pytester.runpytest("--drt-report-json=report.json", "--drt-report=report.html", "--drt-no-db")
    result.assert_outcomes(failed=2)
    assert (pytester.path / "report.json").stat().st_size < 1_000_000
    assert (pytester.path / "report.html").stat().st_size < 1_000_000
    document = json.loads((pytester.path / "report.json").read_text())
    explodes, raises = document["tests"]
    details = []
    for test in document["tests"]:
        for campaign in test["campaigns"]:
            for name in ("failure", "first_failure", "minimal"):
                details.append(campaign[name]["detail"])
    assert len(details) == 6 and all(len(detail) < TEXT_CAP + 100 for detail in details)
    assert raises["campaigns"][0]["failure"]["kind"] == "error"
    assert raises["campaigns"][0]["failure"]["detail"].startswith("the planner raised")
    failure = explodes["campaigns"][0]["failure"]  # the oracle quotes the exception whole: the report cuts it
    assert failure["kind"] == "invalid" and "characters cut] ...\n" in failure["detail"]
    assert failure["detail"].startswith("expected a sequence of (x, y) points, got Exploding (yyy")
    assert failure["detail"].endswith("yyy)")


LONG = """
import numpy as np
import pytest

def long_path(scenario):  # 10**6 points along the region's lower edge, then up to the goal
    (x0, y0), (x1, y1) = scenario.start, scenario.goal
    xs = np.linspace(x0, x1, 10**6)
    edge = np.column_stack([xs, np.full_like(xs, scenario.bounds[1])])
    return np.vstack([[x0, y0], edge, [x1, y1]])

@pytest.mark.drt(budget=250, iterations=2, initial=0.05)
def test_long(drt_scenarios):
    result = drt_scenarios.check(long_path)
    assert [len(record.path) for record in result.history] == [10**6 + 2] * 2  # judged whole
"""


def test_a_long_path_is_thinned_out_in_the_report_data_only(pytester):
    pytester.makepyfile(test_drt=LONG)
    result = pytester.runpytest("--drt-report-json=report.json", "--drt-report=report.html", "--drt-no-db")
    result.assert_outcomes(passed=1)
    document = json.loads((pytester.path / "report.json").read_text())
    longest = document["tests"][0]["campaigns"][0]["longest"]
    assert longest["path_points"] == 10**6 + 2 and longest["length"] == pytest.approx(200.0)
    assert 2 < len(longest["path"]) <= PATH_POINTS
    assert longest["path"][0] == [0.0, 50.0] and longest["path"][1] == pytest.approx([0.0, 0.0], abs=0.1)
    assert longest["path"][-1] == [100.0, 50.0] and longest["path"][-2] == pytest.approx([100.0, 0.0], abs=0.1)
    assert (pytester.path / "report.json").stat().st_size < 1_000_000
    assert (pytester.path / "report.html").stat().st_size < 2_000_000
    assert (
        f"(path drawn with {len(longest['path'])} of its {10**6 + 2} points)"
        in (pytester.path / "report.html").read_text()
    )


def test_a_collisions_segment_is_kept_when_the_path_is_thinned_out():
    settings = make_settings(budget=1000.0)
    workspace = Workspace.from_settings(settings)
    scenario = workspace.scenario(workspace.matrix([(4, 4)]), seed=7)
    points = np.column_stack([np.linspace(0.0, 100.0, 5001), np.full(5001, 50.0)])
    verdict = judge(points, scenario, settings.budget)
    segment = int(verdict.detail.split()[1])
    assert verdict.kind == "collision" and 0 < segment < 5000
    record = ScenarioRecord(
        1, scenario.matrix, None, (TrialRecord(7, "returned", 0.0, verdict, points),), verdict, True
    )
    data = scenario_data(record)
    assert data["path_points"] == 5001 and len(data["path"]) <= PATH_POINTS
    drawn = [tuple(point) for point in data["path"]]
    assert tuple(points[segment]) in drawn and tuple(points[segment + 1]) in drawn
    assert drawn[0] == (0.0, 50.0) and drawn[-1] == (100.0, 50.0) and drawn == sorted(drawn)
    assert record.path is points and len(record.path) == 5001  # the record keeps the whole path
    assert len(drawn_path(points, "ok", "")) <= PATH_POINTS
    assert (
        scenario_data(
            ScenarioRecord(1, scenario.matrix, None, (TrialRecord(7, "returned", 0.0, verdict, None),), verdict, True)
        )["path_points"]
        is None
    )
