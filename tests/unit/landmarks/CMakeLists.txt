# tests/unit/landmarks: the landmark table, lifting, face frame, extra points and the dlib detector.
