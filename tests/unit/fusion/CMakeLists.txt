# tests/unit/fusion
