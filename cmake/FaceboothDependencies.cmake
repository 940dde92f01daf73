# Every external dependency, found once. All come from Debian 12 packages (cmake/install-deps.sh).
find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nanoflann 1.4 REQUIRED)  # k-d trees: ICP correspondences, point neighbourhoods
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
find_package(spdlog REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(embree 3 REQUIRED)
find_package(VTK 9.1 REQUIRED COMPONENTS CommonCore CommonDataModel IOGeometry IOPLY IOLegacy FiltersCore)
pkg_check_modules(GPIOD REQUIRED IMPORTED_TARGET libgpiod>=1.6)
pkg_check_modules(LIBCAMERA REQUIRED IMPORTED_TARGET libcamera)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)  # off-screen OpenGL for pictures (render)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)  # stb_image: textures OpenCV cannot decode (TGA) (io)

find_package(dlib 19.24 REQUIRED)  # frontal face detector and 68-point shape predictor (landmarks/dlib)
find_package(TinyGLTF REQUIRED)  # Debian ships it as a library (TinyGLTF::TinyGLTF), with nlohmann-json

if(FACEBOOTH_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(FACEBOOTH_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()
