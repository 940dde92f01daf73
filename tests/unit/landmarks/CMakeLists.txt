# tests/unit/landmarks: the landmark table, lifting, face frame, JSON and findLandmarks on analytic scenes (mock
# detector); the dlib detector on photos; findLandmarks with dlib on simulated booth renders.
facebooth_test(NAME landmarks_test SOURCES landmarks_test.cpp
  LINKS facebooth::landmarks nlohmann_json::nlohmann_json GTest::gtest_main LABELS unit)
facebooth_test(NAME landmarks_dlib_test SOURCES landmarks_dlib_test.cpp
  LINKS facebooth::landmarks_dlib opencv_imgcodecs opencv_imgproc GTest::gtest_main LABELS unit)
facebooth_test(NAME landmarks_sim_test SOURCES landmarks_sim_test.cpp
  LINKS facebooth::landmarks_dlib facebooth::simulator facebooth::io GTest::gtest_main LABELS unit)
