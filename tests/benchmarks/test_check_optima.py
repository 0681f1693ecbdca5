"""benchmarks/check_optima.py: a proven bound above another run's plan is found."""

from __future__ import annotations


def _run_file(tmp_path, name, options, lines):
    text = "\n".join([options, "cell  proven  median s  max s  worst gap", *lines, ""])
    path = tmp_path / name
    path.write_text(text)
    return path


def _line(seed, status, obj, bound):
    return (f"  0-5 edge random m4 s{seed}              {status:<11} obj {obj:>14.6f} "
            f"bound {bound:>14.6f} gap   0.0000% wall   13.65s")


def test_an_optimum_above_another_runs_plan_is_a_conflict(check, tmp_path, capsys):
    options = check.options_line(objective="avg", tasks=50, uavs=None, time_limit_s=60)
    a = _run_file(tmp_path, "a.txt", options, [_line(0, "optimal", 125.683354, 125.683354)])
    b = _run_file(tmp_path, "b.txt", options, [_line(0, "feasible", 125.308973, 124.9)])
    assert check.main([str(a), str(b)]) == 1
    out = capsys.readouterr().out
    assert "s0" in out and "bound 125.683354 (a.txt) above plan 125.308973 (b.txt)" in out


def test_runs_that_agree_or_differ_in_options_are_no_conflict(check, tmp_path, capsys):
    avg = check.options_line(objective="avg", tasks=50, time_limit_s=60)
    tight = check.options_line(objective="avg", tasks=50, deadline_slack="0.1-0.4",
                               time_limit_s=600)
    a = _run_file(tmp_path, "a.txt", avg, [_line(0, "optimal", 125.308973, 125.308973),
                                           _line(1, "feasible", 130.0, 129.0)])
    b = _run_file(tmp_path, "b.txt", avg, [_line(0, "feasible", 125.5, 125.1),
                                           _line(1, "optimal", 129.5, 129.5)])
    c = _run_file(tmp_path, "c.txt", tight, [_line(0, "optimal", 140.0, 140.0)])
    assert check.main([str(a), str(b), str(c)]) == 0
    assert "3 scenarios, 0 conflicts" in capsys.readouterr().out


def test_lines_without_options_are_skipped_unless_assumed(check, tmp_path, capsys):
    options = check.options_line(objective="avg", tasks=50, time_limit_s=60)
    a = _run_file(tmp_path, "a.txt", "# an old header", [_line(0, "optimal", 126.0, 126.0)])
    b = _run_file(tmp_path, "b.txt", options, [_line(0, "feasible", 125.0, 124.0)])
    assert check.main([str(a), str(b)]) == 0
    assert "skipped 1 scenario lines" in capsys.readouterr().out
    assert check.main(["--assume", "objective=avg tasks=50", str(a), str(b)]) == 1


def test_the_options_line_reads_back_without_the_time_limit(check):
    line = check.options_line(objective="makespan", tasks=100, uavs=8, deadline_slack=None,
                              battery_margin=1.02, time_limit_s=600)
    assert check.options_of(line) == ("objective=makespan", "tasks=100", "uavs=8",
                                      "deadline_slack=-", "battery_margin=1.02")
    assert check.options_of("cell  proven") is None


def test_a_calls_comment_line_gives_the_options_of_the_lines_after_it(check, tmp_path, capsys):
    # Files that join several calls mark each with its options; exact.py's defaults
    # fill in the rest, so the mean's run and the makespan's are not compared.
    lines = ['# --cells "0-5 edge random m4" --seeds 0 --time-limit 600 --objective makespan',
             _line(0, "optimal", 166.0, 166.0),
             '# --cells "0-5 edge random m4" --seeds 0 --time-limit 600',
             _line(0, "feasible", 120.0, 119.0)]
    a = _run_file(tmp_path, "a.txt", "# a header", lines)
    b = _run_file(tmp_path, "b.txt", check.options_line(objective="avg", tasks=50),
                  [_line(0, "optimal", 119.5, 119.5)])
    assert check.main([str(a), str(b)]) == 0
    assert "2 scenarios, 0 conflicts" in capsys.readouterr().out
    c = _run_file(tmp_path, "c.txt", "# --battery-margin 1.02 --tasks 100",
                  [_line(0, "optimal", 150.0, 150.0)])
    assert check.options_of("# --battery-margin 1.02 --tasks 100") == (
        "objective=avg", "tasks=100", "uavs=-", "deadline_slack=-", "battery_margin=1.02")
    assert check.main([str(a), str(b), str(c)]) == 0
    assert check.options_of("# --tasks 100 --uavs 8:") == check.options_of("# --tasks 100 --uavs 8")
    assert check.options_of("# --deadline-slack 0.1-0.4, seed 0") == check.options_of(
        "# --deadline-slack 0.1-0.4")
    assert check.options_of("# --tasks many") is None
    assert check.options_of('# --cells "unclosed') is None


def test_lines_after_a_call_line_that_does_not_parse_are_skipped(check, tmp_path, capsys):
    lines = ["# --tasks 100", _line(0, "optimal", 190.0, 190.0),
             "# --tasks 100 --uavs many", _line(0, "optimal", 95.0, 95.0)]
    a = _run_file(tmp_path, "a.txt", "# a header", lines)
    assert check.main([str(a)]) == 0
    assert "skipped 1 scenario lines" in capsys.readouterr().out
