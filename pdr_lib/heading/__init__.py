"""Heading (thesis ch. 4): where the walker faces, per sample: the sources (compass, magnetometer,
gyro, fusion), hard/soft-iron calibration, the geomagnetic field and the setup ``pdr track`` uses.
"""
