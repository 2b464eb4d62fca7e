"""Exceptions with messages meant for users.

A :class:`UserError` is a mistake in the user's input (a file, a key, a value). The
command line prints its message on one line and exits with status 2, without a
traceback. :class:`SimulationUnstable` is raised when a run blows up numerically; it
names the step and the reason. :class:`Terminated` is the command line's SIGTERM, raised
where Ctrl-C raises :class:`KeyboardInterrupt`, so a run stopped either way records it.
"""


class UserError(ValueError):
    """A mistake in the user's input; its message is one line naming the problem.

    A :class:`ValueError`, so generic handlers (``except ValueError``) catch it too.

    Parameters
    ----------
    message : str
        What is wrong, naming the field, file or line.
    hint : str, optional
        How to fix it in Python terms (``"pass drop_nan=True to drop such rows"``),
        appended to the message.
    cli_hint : str, optional
        The same fix on the command line (``"give --drop-nan to drop such rows"``);
        :meth:`cli_message` uses it in place of ``hint``.
    """

    def __init__(
        self, message: str, *, hint: str | None = None, cli_hint: str | None = None
    ) -> None:
        super().__init__(message if hint is None else f"{message}; {hint}")
        self.message = message
        self.hint = hint
        self.cli_hint = cli_hint

    def cli_message(self) -> str:
        """The message as the command line prints it: the fix given as flags."""
        if self.cli_hint is None:
            return str(self)
        return f"{self.message}; {self.cli_hint}"


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised by the command line where an interrupt would be (exit status 143).

    A :class:`KeyboardInterrupt`, so every handler that records an interrupted run, keeps
    its checkpoint or cancels its workers on Ctrl-C does the same for a ``kill``.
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
