"""Signal processing on sample arrays (thesis ch. 3): the moving window and its variants, Butterworth
filters in Hz, the Kalman filter, the gyroscope's yaw about up.

Pure numpy/scipy: nothing here knows what a recording is (docs/architecture.md gives the layer
order).
"""
