"""When a periodic callback fires: at every multiple of a number of agent steps."""

from __future__ import annotations


class StepSchedule:
    """Due once at each multiple of ``every`` of the model's step counter. Following the counter (not
    the number of calls) keeps the schedule of a run resumed with ``reset_num_timesteps=False``.

    :param every: agent steps between firings (>= 1)
    :param name: the parameter's name, for the error message
    """

    def __init__(self, every: int, name: str = "every") -> None:
        if int(every) < 1:
            raise ValueError(f"{name} must be >= 1, got {every}")
        self.every = int(every)
        self.next = self.every

    def start(self, steps: int) -> None:
        """:param steps: the model's step counter now; the next firing is the next multiple after it"""
        self.next = (steps // self.every + 1) * self.every

    def due(self, steps: int) -> bool:
        """:param steps: the model's step counter now
        :return: whether a multiple has been reached since the last firing (then it moves on)"""
        if steps < self.next:
            return False
        self.start(steps)
        return True
