# appliance/deform: Laplacian (harmonic/biharmonic/triharmonic) deformation restricted to a region's transition band,
# factored with CHOLMOD (SuiteSparse, supernodal) once per partition; quality checks (folds, seam smoothness).
# Standard library, Eigen and CHOLMOD only. See README.md.
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(CHOLMOD_LIBRARY cholmod REQUIRED)
facebooth_library(NAME deform ALGORITHM
  SOURCES src/deformer.cpp src/quality.cpp
  PUBLIC_LINKS facebooth::core Eigen3::Eigen PRIVATE_LINKS ${CHOLMOD_LIBRARY})
target_include_directories(facebooth_deform SYSTEM PRIVATE ${CHOLMOD_INCLUDE_DIR})
