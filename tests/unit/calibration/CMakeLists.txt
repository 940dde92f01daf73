# tests/unit/calibration
