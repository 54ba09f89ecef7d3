"""Subcommands of ``pdr``: each module defines NAME, HELP, add_arguments(parser) and run(args) -> int.

The command line discovers every module here, so adding a subcommand is adding a file.
"""
