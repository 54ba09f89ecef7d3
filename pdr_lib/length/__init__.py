"""Step length (thesis ch. 5): the models behind one interface, each fitted from walks of known length.

A new step-length model goes into ``models.py`` (see docs/architecture.md).
"""
