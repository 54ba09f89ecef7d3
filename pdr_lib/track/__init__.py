"""Tracking (thesis ch. 6): the dead-reckoning tracker (step detector × step-length model × heading
source) — its settings (``params``), the streaming ``tracker``, the ``batch`` form and its step
``events`` — its step configuration and defaults, landmark fixes (ch. 6.4) and the faithful port of
the thesis's code.
"""
