# Helpers that give every facebooth target the same shape: C++20, warnings, namespaced alias,
# public headers under include/, private sources under src/.

# Targets whose link closure must never contain an adapter's library.
set_property(GLOBAL PROPERTY FACEBOOTH_ALGORITHM_TARGETS "")
set(FACEBOOTH_ADAPTER_LIBRARIES
    VTK:: vtk gpiod libgpiod camera libcamera PkgConfig::LIBCAMERA PkgConfig::GPIOD dlib glfw OSMesa embree
    CACHE INTERNAL "libraries only adapter targets may link")

function(facebooth_target_defaults target)
  target_compile_features(${target} PUBLIC cxx_std_20)
  set_target_properties(${target} PROPERTIES CXX_EXTENSIONS OFF POSITION_INDEPENDENT_CODE ON)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
                                           -Wno-missing-field-initializers)
  if(FACEBOOTH_WARNINGS_AS_ERRORS)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# Drivers (the CLI, the test executables) are compiled with -O1 in Release: their own code is option parsing, test
# bodies and orchestration, while the work they call is in the libraries, which keep -O3. Header-only code they
# instantiate (CLI11 defines its validators as objects in every translation unit, GoogleTest's macros) costs most
# of a -O3 build of them: -O1 halves their compile time and cuts the whole CI build by about a sixth. Benchmarks
# keep -O3 (they time code that is inlined into them, and CGAL, the peer, is header-only).
function(facebooth_driver_optimization target)
  target_compile_options(${target} PRIVATE $<$<CONFIG:Release>:-O1>)
endfunction()

# facebooth_library(NAME <name> [ALGORITHM] SOURCES ... [PUBLIC_LINKS ...] [PRIVATE_LINKS ...])
# Creates facebooth_<name> with the alias facebooth::<name>. ALGORITHM marks a target whose link
# closure is checked against FACEBOOTH_ADAPTER_LIBRARIES.
function(facebooth_library)
  cmake_parse_arguments(ARG "ALGORITHM" "NAME" "SOURCES;PUBLIC_LINKS;PRIVATE_LINKS" ${ARGN})
  set(target facebooth_${ARG_NAME})
  add_library(${target} STATIC ${ARG_SOURCES})
  add_library(facebooth::${ARG_NAME} ALIAS ${target})
  target_include_directories(${target} PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                       PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(${target} PUBLIC ${ARG_PUBLIC_LINKS} PRIVATE ${ARG_PRIVATE_LINKS})
  facebooth_target_defaults(${target})
  if(ARG_ALGORITHM)
    set_property(GLOBAL APPEND PROPERTY FACEBOOTH_ALGORITHM_TARGETS ${target})
  endif()
endfunction()

# facebooth_test(NAME <name> SOURCES ... LINKS ... [LABELS ...] [TIMEOUT s] [ARGS ...])
# A GoogleTest executable registered as one CTest test (exit 77 = skipped).
function(facebooth_test)
  cmake_parse_arguments(ARG "" "NAME;TIMEOUT" "SOURCES;LINKS;LABELS;ARGS" ${ARGN})
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  target_link_libraries(${ARG_NAME} PRIVATE ${ARG_LINKS})
  facebooth_target_defaults(${ARG_NAME})
  facebooth_driver_optimization(${ARG_NAME})
  target_compile_definitions(${ARG_NAME} PRIVATE FACEBOOTH_DATA_DIR="${FACEBOOTH_DATA_DIR}"
                                                 FACEBOOTH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_test(NAME ${ARG_NAME} COMMAND ${ARG_NAME} ${ARG_ARGS})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  set_tests_properties(${ARG_NAME} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT ${ARG_TIMEOUT}
                                              LABELS "${ARG_LABELS}")
endfunction()

function(_facebooth_link_closure target out_var)
  set(seen "")
  set(queue ${target})
  while(queue)
    list(POP_FRONT queue item)
    if(item IN_LIST seen)
      continue()
    endif()
    list(APPEND seen ${item})
    if(TARGET ${item})
      get_target_property(aliased ${item} ALIASED_TARGET)
      if(aliased)
        list(APPEND queue ${aliased})
        continue()
      endif()
      get_target_property(type ${item} TYPE)
      set(props INTERFACE_LINK_LIBRARIES)
      if(NOT type STREQUAL "INTERFACE_LIBRARY")
        list(APPEND props LINK_LIBRARIES)
      endif()
      foreach(p IN LISTS props)
        get_target_property(libs ${item} ${p})
        if(libs)
          foreach(l IN LISTS libs)
            string(REGEX REPLACE "^\\$<LINK_ONLY:(.*)>$" "\\1" l "${l}")
            list(APPEND queue ${l})
          endforeach()
        endif()
      endforeach()
    endif()
  endwhile()
  set(${out_var} ${seen} PARENT_SCOPE)
endfunction()

function(facebooth_check_link_rules)
  get_property(targets GLOBAL PROPERTY FACEBOOTH_ALGORITHM_TARGETS)
  foreach(t IN LISTS targets)
    _facebooth_link_closure(${t} closure)
    foreach(dep IN LISTS closure)
      foreach(bad IN LISTS FACEBOOTH_ADAPTER_LIBRARIES)
        string(FIND "${dep}" "${bad}" pos)
        if(pos EQUAL 0)
          message(FATAL_ERROR "link rule broken: algorithm target ${t} reaches adapter library ${dep}")
        endif()
      endforeach()
    endforeach()
  endforeach()
  list(LENGTH targets n)
  message(STATUS "facebooth: link rules hold for ${n} algorithm targets")
endfunction()
