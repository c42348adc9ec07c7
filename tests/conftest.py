"""Session set-up shared by every test module.

The Ctrl-C tests (tests/test_resume.py, tests/test_cli_reliability.py) send SIGINT to a
``pbxmat`` subprocess as a terminal would.  A test run started in the background of a shell
without job control (``nohup ... &``, some CI runners) inherits SIGINT *ignored*, an ignored
signal stays ignored across exec, and a Python started that way installs no KeyboardInterrupt
handler: the command would then rightly go on, as a background job must, and those tests
would fail for a reason outside pbxmat.  The test process therefore takes Python's own SIGINT
handler, which exec resets to the default in every subprocess it starts.

The kernels of both drop-weight models are compiled before the first test (on a cold cache, in
two processes each: ``pbxmat.dropweight.warm_up``; nothing on a warm one), so that no test's
output depends on whether it is the first to need them: a command that compiles them prints
two lines on stderr.
"""

from __future__ import annotations

import signal

signal.signal(signal.SIGINT, signal.default_int_handler)


def pytest_sessionstart(session: object) -> None:
    from pbxmat.dropweight.warm_up import compile_kernels
    from pbxmat.parameters import load_parameters

    for model in ("column", "rz"):
        compile_kernels(load_parameters(None), model=model)
