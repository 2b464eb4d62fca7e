"""Exceptions with messages meant for users.

A :class:`UserError` is a mistake in the user's input (a file, a key, a value). The
command line prints its message on one line and exits with status 2, without a
traceback. :class:`SimulationUnstable` is raised when a run blows up numerically; it
names the step and the reason.
"""


class UserError(ValueError):
    """A mistake in the user's input; its message is one line naming the problem.

    A :class:`ValueError`, so generic handlers (``except ValueError``) catch it too.
    """


class SimulationUnstable(RuntimeError):
    """The integration became numerically unstable.

    Attributes
    ----------
    step : int
        The step at which the instability was detected.
    reason : str
        What was detected (non-finite position, overlap or displacement beyond its bound).
    partial : dict
        Results gathered up to the failure, attached by the caller that has them
        (:meth:`with_partial`); empty when none.
    """

    def __init__(self, step: int, reason: str, partial: dict | None = None) -> None:
        super().__init__(f"simulation unstable at step {step}: {reason}")
        self.step = step
        self.reason = reason
        self.partial: dict = dict(partial or {})

    def with_partial(self, **results: object) -> "SimulationUnstable":
        """The same failure with ``results`` attached to :attr:`partial`."""
        return SimulationUnstable(self.step, self.reason, {**self.partial, **results})
