"""Scoring against truth: detected steps, headings, tracks at checkpoints and whole walks (thesis ch.
6.3), and the accuracy lines ``pdr steps`` and ``pdr track`` print.
"""
