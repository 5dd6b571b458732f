"""How a signal stops the plant: at the next safe point, never inside a write of the record."""


class StopRequest:
    """
    Ctrl-C and SIGTERM set it; the plant stops at the next safe point.

    A safe point is between ticks, or between two waits for a reply; the plant never stops
    in the middle of writing the record.
    """

    def __init__(self):
        self.signal = None
        #: Until the record opens there is nothing to finalize: a signal ends the start-up
        #: at once instead of at the first safe point, seconds of model loading later.
        self.at_once = True

    def __call__(self, signum, _frame) -> None:
        self.signal = signum
        if self.at_once:
            raise KeyboardInterrupt(f"signal {signum}")

    def defer(self) -> None:
        """From now on a signal waits for the next safe point; raise if one came already."""
        self.at_once = False
        self.check()

    def check(self) -> None:
        if self.signal is not None:
            raise KeyboardInterrupt(f"signal {self.signal}")
