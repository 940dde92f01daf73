# tests/unit/reconstruct
