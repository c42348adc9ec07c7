"""Session set-up shared by every test module.

The Ctrl-C tests (tests/test_resume.py, tests/test_cli_reliability.py) send SIGINT to a
``pbxmat`` subprocess as a terminal would.  A test run started in the background of a shell
without job control (``nohup ... &``, some CI runners) inherits SIGINT *ignored*, an ignored
signal stays ignored across exec, and a Python started that way installs no KeyboardInterrupt
handler: the command would then rightly go on, as a background job must, and those tests
would fail for a reason outside pbxmat.  The test process therefore takes Python's own SIGINT
handler, which exec resets to the default in every subprocess it starts.
"""

from __future__ import annotations

import signal

signal.signal(signal.SIGINT, signal.default_int_handler)
