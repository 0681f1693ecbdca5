"""No lost data and no traceback, whatever the files, values, paths and signals."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from mdcopt import io
from mdcopt.cli import main
from mdcopt.errors import InputError
from mdcopt.experiments.results import COLUMNS, ResultsWriter, read_rows
from mdcopt.experiments.sweep import SweepConfig, write_run_config

DATA = Path(__file__).parent / "data"
EXAMPLE = Path(__file__).parent.parent / "examples" / "demo.json"


def one_error_line(capsys, *needles: str) -> str:
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    for needle in needles:
        assert needle in lines[0], lines[0]
    return out


# ----- results.csv --------------------------------------------------------------------
def good_rows() -> list[dict]:
    rows = []
    for seed in range(2):
        for method in ("sc-mdc-ta", "exact"):
            rows.append({"family": "hover", "cell": "none", "seed": seed, "n": 5, "m": 4,
                         "method": method, "objective_s": 10.0 + seed, "makespan_s": 20.0,
                         "energy_j": 1000.0, "status": "feasible", "bound_s": 9.0,
                         "gap_to_best_bound": 0.1, "violations": 0, "runtime_s": 0.5,
                         "unserved": 0, "instance": "x", "reading": "paper",
                         "mdcopt_version": "0.1.0", "routes": '{"U1":["T1","T2"]}'})
    return rows


def write_csv(folder: Path) -> Path:
    path = folder / "results.csv"
    writer = ResultsWriter(path)
    for row in good_rows():
        writer.write(row)
    writer.close()
    write_run_config(folder, SweepConfig(tasks=5, seeds=2, methods=("sc-mdc-ta", "exact")))
    return path


def _lines(path: Path) -> list[str]:
    return path.read_text(encoding="utf-8").splitlines(keepends=True)


def corrupt(path: Path, how: str) -> None:
    lines = _lines(path)
    if how == "renamed column":
        lines[0] = lines[0].replace("seed", "sede")
    elif how == "no header":
        lines = lines[1:]
    elif how == "bom":
        path.write_bytes(b"\xef\xbb\xbf" + path.read_bytes())
        return
    elif how == "swapped columns":
        lines[0] = lines[0].replace("objective_s,makespan_s", "makespan_s,objective_s")
    elif how == "torn quoted routes":
        lines[2] = lines[2][: lines[2].index('"{') + 6] + "\n"
    elif how == "junk value":
        lines[2] = lines[2].replace(",10.0,", ",banana,")
    elif how == "short row":
        lines[2] = ",".join(lines[2].split(",")[:5]) + "\n"
    elif how == "duplicated row":
        lines.append(lines[2])
    elif how == "seed not a number":
        lines[2] = lines[2].replace("hover,none,0,", "hover,none,abc,")
    elif how == "routes not json":
        lines[2] = lines[2][: lines[2].index('"{')] + "not-json\n"
    elif how == "unknown status":
        lines[2] = lines[2].replace("feasible", "optimal!")
    elif how == "unknown reading":
        lines[2] = lines[2].replace(",paper,", ",papyrus,")
    elif how == "byte 0xff":
        path.write_bytes(path.read_bytes().replace(b"hover,none,1", b"hover,n\xffne,1", 1))
        return
    path.write_text("".join(lines), encoding="utf-8")


CORRUPTIONS = ["renamed column", "no header", "bom", "swapped columns", "torn quoted routes",
               "junk value", "short row", "duplicated row", "seed not a number",
               "routes not json", "unknown status", "unknown reading", "byte 0xff"]


@pytest.mark.parametrize("how", CORRUPTIONS)
def test_corrupt_results_are_refused_by_resume_and_report(tmp_path, capsys, how):
    path = write_csv(tmp_path)
    assert len(read_rows(path)) == 4
    corrupt(path, how)
    before = path.read_bytes()
    with pytest.raises(InputError) as err:
        read_rows(path)
    assert str(path) in str(err.value) and "row " in str(err.value)
    assert main(["reproduce", "--out", str(tmp_path), "--resume", "--tasks", "5",
                 "--seeds", "2", "--methods", "sc-mdc-ta", "--no-gap-curve",
                 "--no-report"]) == 2
    one_error_line(capsys, str(path), "row ")
    assert main(["report", str(tmp_path)]) == 2
    one_error_line(capsys, str(path), "row ")
    assert path.read_bytes() == before  # nothing appended, nothing rewritten


def test_a_torn_last_line_is_still_a_run_to_redo(tmp_path):
    path = write_csv(tmp_path)
    with path.open("a") as f:
        f.write("hover,none,2,5,4,sc-mdc")
    assert len(read_rows(path)) == 4


def test_resume_with_another_configuration_is_refused(tmp_path, capsys):
    path = write_csv(tmp_path)
    before = path.read_bytes()
    assert main(["reproduce", "--out", str(tmp_path), "--resume", "--tasks", "20",
                 "--seeds", "2", "--methods", "sc-mdc-ta", "--no-gap-curve"]) == 2
    one_error_line(capsys, "tasks = 5", "asks for 20")
    (tmp_path / "run.json").unlink()  # an older run without its record: the rows' n decide
    assert main(["reproduce", "--out", str(tmp_path), "--resume", "--tasks", "20",
                 "--seeds", "2", "--methods", "sc-mdc-ta", "--no-gap-curve"]) == 2
    one_error_line(capsys, "n = [5]", "--tasks 20")
    assert path.read_bytes() == before


# ----- the user's files ---------------------------------------------------------------
def test_an_output_that_is_an_input_is_refused(tmp_path, capsys):
    inst = tmp_path / "same.json"
    shutil.copy(EXAMPLE, inst)
    before = inst.read_bytes()
    assert main(["solve", str(inst), "--method", "cd-mdc-ta", "-o", str(inst)]) == 2
    one_error_line(capsys, "also an input")
    assert inst.read_bytes() == before


@pytest.mark.parametrize("target", ["missing_dir/x.json", "folder", "/proc/x"])
def test_an_impossible_output_is_refused_before_the_work(tmp_path, capsys, target):
    (tmp_path / "folder").mkdir()
    out = target if target.startswith("/") else str(tmp_path / target)
    start = time.perf_counter()
    assert main(["solve", str(EXAMPLE), "--exact", "--time-limit", "30", "-o", out]) == 2
    assert time.perf_counter() - start < 5  # refused before the 30 s solve
    one_error_line(capsys, out)


def test_a_result_that_cannot_be_written_goes_to_stdout(tmp_path, capsys, monkeypatch):
    def failing(path, text):
        raise InputError("cannot write: No space left on device", source=str(path))

    monkeypatch.setattr(io, "write_text_atomic", failing)
    out = tmp_path / "result.json"
    assert main(["solve", str(EXAMPLE), "--method", "cd-mdc-ta", "-o", str(out)]) == 2
    printed = one_error_line(capsys, "No space left")
    assert json.loads(printed)["method"] == "cd-mdc-ta"


@pytest.mark.parametrize("command", [["demo", "--out", "/proc/x"],
                                     ["reproduce", "--quick", "--out", "/proc/x"],
                                     ["report", "/proc/x"]])
def test_impossible_output_folders_are_refused_at_once(capsys, command):
    start = time.perf_counter()
    assert main(command) == 2
    assert time.perf_counter() - start < 5
    one_error_line(capsys, "/proc/x")


def test_report_where_figures_is_a_file(tmp_path, capsys):
    write_csv(tmp_path)
    (tmp_path / "figures").write_text("not a folder")
    assert main(["report", str(tmp_path)]) == 2
    one_error_line(capsys, "figures", "not a folder")


# ----- inputs that exhaust the machine --------------------------------------------------
def test_devices_and_fifos_are_not_read(tmp_path, capsys):
    assert main(["info", "/dev/zero"]) == 2
    one_error_line(capsys, "not a regular file")
    fifo = tmp_path / "pipe.json"
    os.mkfifo(fifo)
    assert main(["info", str(fifo)]) == 2  # returns at once, never opens it
    one_error_line(capsys, "not a regular file")


def test_inputs_above_the_size_limit_are_refused(capsys, monkeypatch):
    monkeypatch.setenv("MDCOPT_MAX_INPUT_BYTES", "100")
    assert main(["info", str(DATA / "tiny.json")]) == 2
    one_error_line(capsys, "more than the limit of 100", "MDCOPT_MAX_INPUT_BYTES")


@pytest.mark.parametrize("args,option", [
    (["--seed", "-1"], "--seed"), (["--seed", str(2**63)], "--seed"),
    (["--seed", "0", "--tasks", "1000000000"], "--tasks"),
    (["--seed", "0", "--uavs", str(10**12)], "--uavs"),
    (["--seed", "0", "--area-m", "inf"], "--area-m"),
    (["--seed", "0", "--area-m", "1e300"], "--area-m"),
    (["--seed", "0", "--battery-margin", "nan"], "--battery-margin"),
    (["--seed", "0", "--battery-margin", "1e308"], "--battery-margin"),
    (["--seed", "0", "--sinr-threshold-db", "1e308"], "--sinr-threshold-db"),
    (["--seed", "0", "--hover", "0-1e300"], "--hover"),
    (["--seed", "0", "--carrier-hz", "1e-300"], "--carrier-hz"),
])
def test_generate_refuses_sizes_and_values_before_allocating(tmp_path, capsys, args, option):
    assert main(["generate", *args, "-o", str(tmp_path / "g.json")]) == 2
    one_error_line(capsys, f"'{option}'")
    assert not (tmp_path / "g.json").exists()


# ----- terminal and pipes ---------------------------------------------------------------
def test_control_characters_do_not_reach_the_terminal(tmp_path, capsys):
    doc = json.loads(EXAMPLE.read_text())
    doc["name"] = "demo\x1b[2J"
    path = tmp_path / "evil.json"
    path.write_text(json.dumps(doc))
    assert main(["info", str(path)]) == 0
    assert "\x1b" not in capsys.readouterr().out
    assert main(["solve", str(path), "--method", "cd-mdc-ta"]) == 0
    assert "\x1b" not in capsys.readouterr().out


def run_cli(*args: str, **kwargs) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "mdcopt", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **kwargs)


def test_a_closed_pipe_ends_quietly():
    proc = run_cli("solve", str(EXAMPLE), "--method", "cd-mdc-ta", "--tasks", "--full")
    assert proc.stdout is not None
    proc.stdout.readline()
    proc.stdout.close()  # as `| head -1` does
    _, err = proc.communicate(timeout=60)
    assert "Traceback" not in err and "BrokenPipe" not in err


def test_unreachable_dask_address_is_one_line(tmp_path, capsys):
    start = time.perf_counter()
    assert main(["reproduce", "--quick", "--out", str(tmp_path), "--dask", "tcp://127.0.0.1:9",
                 "--methods", "sc-mdc-ta", "--no-gap-curve", "--no-report"]) == 2
    assert time.perf_counter() - start < 20
    one_error_line(capsys, "--dask", "127.0.0.1:9")


def _children(pid: int) -> list[int]:
    out = subprocess.run(["pgrep", "-P", str(pid)], capture_output=True, text=True).stdout
    return [int(p) for p in out.split()]


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split()[2] != "Z"
    except FileNotFoundError:
        return False


@pytest.mark.skipif(not sys.platform.startswith("linux") or shutil.which("pgrep") is None,
                    reason="needs Linux and pgrep")
def test_workers_die_with_a_killed_parent(tmp_path):
    proc = run_cli("reproduce", "--quick", "--out", str(tmp_path), "--methods", "exact",
                   "--workers", "1", "--no-gap-curve", "--no-report", "--time-limit", "30")
    workers: list[int] = []
    deadline = time.time() + 60
    while time.time() < deadline and not workers:
        time.sleep(0.5)
        # The pool's spawned workers (the resource tracker has no "spawn_main").
        workers = [p for p in _children(proc.pid)
                   if "spawn_main" in Path(f"/proc/{p}/cmdline").read_text(errors="ignore")]
    assert workers, "no worker started"
    time.sleep(2.0)  # let the worker get into a solve
    proc.send_signal(signal.SIGKILL)
    proc.communicate(timeout=30)
    deadline = time.time() + 10
    while time.time() < deadline and any(_alive(p) for p in workers):
        time.sleep(0.2)
    assert not any(_alive(p) for p in workers)


def test_every_column_is_checked():
    # The reader's checks cover every column the writer writes.
    from mdcopt.experiments.results import INT_COLUMNS, NUMBER_COLUMNS

    checked = {*INT_COLUMNS, *NUMBER_COLUMNS, "family", "cell", "method", "status", "routes",
               "reading"}
    assert checked | {"instance", "mdcopt_version"} == set(COLUMNS)  # free text


def test_control_characters_in_a_plan_key_are_escaped_in_the_error(tmp_path, capsys):
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps({"routes": {"U\x1b[2J": ["T1"]}}))
    assert main(["evaluate", str(DATA / "tiny.json"), str(plan)]) == 2
    _, err = capsys.readouterr()
    assert "\x1b" not in err and "\\x1b[2J" in err
