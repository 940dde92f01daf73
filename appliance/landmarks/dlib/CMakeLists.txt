# appliance/landmarks/dlib: dlib's frontal face detector and 68-point shape predictor (the adapter to dlib).
# The model file is Debian's libdlib-data (/usr/share/dlib), loaded at run time, never copied into the repository.
facebooth_library(NAME landmarks_dlib
  SOURCES src/dlib_detector.cpp
  PUBLIC_LINKS facebooth::landmarks opencv_core
  PRIVATE_LINKS dlib::dlib opencv_imgproc)
