import re

from workbench.bench.dask_overhead import main


def test_the_overhead_command_times_empty_tasks_on_a_real_cluster(capsys):
    assert main(["--scheduler", "local:1", "--tasks", "20", "--repeats", "1"]) == 0
    line = capsys.readouterr().out
    assert re.fullmatch(r"dask tcp://127\.0\.0\.1:\d+: [\d.]+ ms per task with 20 submitted at once \(median of 1\); "
                        r"one task's round trip [\d.]+ ms \(median of 50\)\n", line), line


def test_a_bad_scheduler_is_one_line_and_exit_2(capsys):
    assert main(["--scheduler", "nowhere"]) == 2
    assert capsys.readouterr().err.startswith("error: --scheduler must be tcp://HOST:PORT or local:N")
