"""The project's exception types.

Every error the project raises on purpose derives from :class:`WorkbenchError`, so
the CLI and the browser can turn it into a one-line message instead of a traceback.
"""


class WorkbenchError(Exception):
    """Base class of the project's own errors. ``exit_code`` is what the CLI returns."""

    exit_code = 1


class InputError(WorkbenchError):
    """Bad input: a missing or corrupt file, a wrong field, an out-of-range value."""

    exit_code = 2


class PlanningError(WorkbenchError):
    """The task itself failed, for example no path to the goal within the budget."""

    exit_code = 1
