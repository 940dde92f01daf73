# tests/unit/capture
