# tests/unit/landmarks_extra: the extra points 68-73 on synthetic shapes and the ICT head.
