"""Exceptions with messages meant for users.

A :class:`UserError` is a mistake in the user's input (a file, a key, a value). The
command line prints its message on one line and exits with status 2, without a
traceback. :class:`SimulationUnstable` is raised when a run blows up numerically; it
names the step and the reason.
"""


class UserError(Exception):
    """A mistake in the user's input; its message is one line naming the problem."""


class SimulationUnstable(RuntimeError):
    """The integration became numerically unstable.

    Attributes
    ----------
    step : int
        The step at which the instability was detected.
    reason : str
        What was detected (non-finite position, overlap or displacement beyond its bound).
    """

    def __init__(self, step: int, reason: str) -> None:
        super().__init__(f"simulation unstable at step {step}: {reason}")
        self.step = step
        self.reason = reason
