"""One list per kind: the CLI's choices, the UI's dropdowns, bench and tune read the registries."""

import sys
from pathlib import Path

from workbench.cli import build_parser
from workbench.core.control.registry import controller_names, tunable_controller_names
from workbench.core.navigation.registry import METHODS, compared_method_names, method_names
from workbench.core.planning.planners import planner_names

sys.path.insert(0, str(Path(__file__).parent / "ui"))


def _action(command: str, option: str):
    argv = [command]
    parser = build_parser(argv)
    sub = next(a for a in parser._actions if a.dest == "command").choices[command]
    return next(a for a in sub._actions if option in a.option_strings)


def _choices(command: str, option: str) -> tuple:
    return tuple(_action(command, option).choices)


def test_cli_choices_are_the_registries():
    # run takes a comma-separated list, checked against the registry (check_methods); its help lists them.
    run_help = _action("run", "--method").help
    assert run_help.startswith(", ".join(method_names()))
    assert _choices("serve", "--method") == method_names()
    assert _choices("plan", "--planner") == planner_names()
    assert _choices("track", "--controller") == controller_names()
    assert _choices("tune", "--controller") == tunable_controller_names()


def test_bench_defaults_are_the_registered_methods():
    from workbench.bench import navigation, tracking

    assert tracking.DEFAULT_METHODS.split(",") == list(METHODS)
    assert navigation.parse_methods(",".join(compared_method_names())) == list(compared_method_names())


def test_the_ui_method_dropdown_is_the_method_registry():
    from fake_episode import FakeEpisode

    from workbench.ui.app import WorkbenchApp
    from workbench.ui.session import Session

    app = WorkbenchApp(Session(FakeEpisode, source="fake"), host="127.0.0.1", port=0).start()
    try:
        assert tuple(app.panels.method.options) == method_names()
    finally:
        app.stop()
