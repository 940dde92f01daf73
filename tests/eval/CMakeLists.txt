# Evaluation programs: run by hand on capture folders, their figures go into the READMEs (accuracy is asserted at
# loose bounds by the tests; the exact figures come from here). Built with the tests so they never rot.
add_executable(landmark_eval landmark_eval.cpp)
target_link_libraries(landmark_eval PRIVATE facebooth::reconstruct facebooth::landmarks_dlib facebooth::io
                                            facebooth::measure CLI11::CLI11)
facebooth_target_defaults(landmark_eval)
