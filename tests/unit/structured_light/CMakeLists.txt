# tests/unit/structured_light
