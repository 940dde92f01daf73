# tests/unit/measure
