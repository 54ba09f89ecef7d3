"""Every picture of the library: the figure style (``style``), the command line's ``--plot`` figures
and the notebooks' drawing helpers, one module per chapter or subject.
"""
