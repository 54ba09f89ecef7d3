"""The ``pdr`` command line: ``main`` (parsing, errors, output) and one module per subcommand in
``commands/``.
"""
