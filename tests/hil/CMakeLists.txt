# tests/hil
