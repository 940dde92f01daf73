# tests/unit/landmarks: the landmark table, lifting, face frame, extra points and the dlib detector.
facebooth_test(NAME landmarks_test SOURCES landmarks_test.cpp
  LINKS facebooth::landmarks nlohmann_json::nlohmann_json GTest::gtest_main LABELS unit)
