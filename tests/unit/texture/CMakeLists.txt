# tests/unit/texture
