"""Shared test set-up."""
import signal

import pytest


@pytest.fixture(autouse=True)
def _ctrl_c_raises_keyboard_interrupt():
    """Tests of what a Ctrl-C does need Python's own SIGINT handler. A process started in the
    background by a non-interactive shell (``cmd &`` in a script, ``nohup``) inherits SIGINT as
    ignored, and Python then installs no handler, so those tests would see no interrupt at all.
    Restore the handler for the test and put back what the process had."""
    before = signal.getsignal(signal.SIGINT)
    if before is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    if before is signal.SIG_IGN:
        signal.signal(signal.SIGINT, before)
