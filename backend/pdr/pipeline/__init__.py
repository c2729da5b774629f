"""The PDR pipeline, one module per stage (thesis chapter 3).

Sample-rate stages (mounting, gravity, smoothing, tilt, compass, gyro integration) process
chunks of samples with their state carried between chunks, so one call over a whole
recording and many calls over its pieces give the same numbers. Step-rate stages (step
length, heading continuity, disturbance detection, Kalman filter, tracking) run once per
detected step. :mod:`.tracker` composes them; :mod:`.analyze` runs a whole recording.
"""
