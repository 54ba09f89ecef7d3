import os
import sys

from .cli import main

status = main()
# Everything is written and closed by now: leave without the interpreter's teardown, which frees a
# big recording object by object (0.07–0.12 s after a 24 h ``pdr track``, measured). A closed pipe
# on the last flush is not an error (status as main gave it; nothing else was left to say).
try:
    sys.stdout.flush()
    sys.stderr.flush()
except BrokenPipeError:
    pass
os._exit(status)
