"""Memory at the end of a node's start-up."""
import gc


def settle_memory() -> None:
    """
    Collect once, then leave everything made so far out of later garbage collections.

    A full collection over all of start-up's objects (the models, the scipy and rclpy modules)
    takes tens of milliseconds, a late tick for a paced run; after the freeze a collection
    visits only what the ticks made.
    """
    gc.collect()
    gc.freeze()
