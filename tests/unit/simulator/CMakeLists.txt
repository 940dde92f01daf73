# tests/unit/simulator
