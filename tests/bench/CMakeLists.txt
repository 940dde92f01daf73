# Benchmarks (Google Benchmark). Built with the project, never run as tests: performance is reported, not asserted.
add_executable(simulate_bench simulate_bench.cpp)
target_link_libraries(simulate_bench PRIVATE facebooth::capture_simulated facebooth::io benchmark::benchmark)
target_compile_definitions(simulate_bench PRIVATE FACEBOOTH_DATA_DIR="${FACEBOOTH_DATA_DIR}")
facebooth_target_defaults(simulate_bench)

# Decode against OpenCV contrib's GrayCodePattern (libopencv-contrib-dev); only this bench uses it, and no product
# target may. The project's one find_package(OpenCV) already imports every installed OpenCV module. The bench links
# the module's library FILE, not its imported target: Debian's opencv_structured_light target drags in opencv_viz and
# VTK's rendering targets, whose X11/GLEW/MPI/Freetype dependencies are not imported, which breaks the configure of the
# whole project (a second find_package(OpenCV ... structured_light) here fails the same way). The shared library
# resolves its own dependencies at run time.
if(TARGET opencv_structured_light)
  add_executable(decode_bench decode_bench.cpp)
  target_link_libraries(decode_bench PRIVATE facebooth::structured_light opencv_imgcodecs
                                             $<TARGET_FILE:opencv_structured_light> benchmark::benchmark)
  target_compile_definitions(decode_bench PRIVATE FACEBOOTH_DATA_DIR="${FACEBOOTH_DATA_DIR}")
  facebooth_target_defaults(decode_bench)
else()
  message(STATUS "decode_bench: OpenCV contrib (structured_light) not installed, benchmark not built")
endif()

# The whole reconstruction of a 3-camera 1456×1088 capture and each stage; accuracy vs the truth as counters.
add_executable(reconstruct_bench reconstruct_bench.cpp)
target_link_libraries(reconstruct_bench PRIVATE facebooth::reconstruct facebooth::landmarks_dlib facebooth::measure
                                                facebooth::capture_simulated
                                                facebooth::simulator facebooth::io benchmark::benchmark)
target_compile_definitions(reconstruct_bench PRIVATE FACEBOOTH_DATA_DIR="${FACEBOOTH_DATA_DIR}")
facebooth_target_defaults(reconstruct_bench)

# The deformer on a 105k-vertex face against CGAL's Surface_mesh_deformation (SRE_ARAP), header-only CGAL with its
# Eigen support (libcgal-dev); only this bench uses CGAL, no product target may.
find_package(CGAL REQUIRED)
add_executable(deform_bench deform_bench.cpp)
target_link_libraries(deform_bench PRIVATE facebooth::deform facebooth::simulator facebooth::io facebooth::test_support CGAL::CGAL
                                           Eigen3::Eigen benchmark::benchmark)
target_compile_definitions(deform_bench PRIVATE FACEBOOTH_DATA_DIR="${FACEBOOTH_DATA_DIR}" CGAL_EIGEN3_ENABLED)
facebooth_target_defaults(deform_bench)

# The editing engine per control on a ~105k-vertex face (the ICT head subdivided): partition change and slider tick.
add_executable(edit_bench edit_bench.cpp)
target_link_libraries(edit_bench PRIVATE facebooth::edit facebooth::test_support benchmark::benchmark)
facebooth_target_defaults(edit_bench)
