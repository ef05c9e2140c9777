# The Python module `clshade`: a package python/clshade/ (pure Python: errors, scene
# dicts) around the native extension _clshade (pybind11, python/src/). Built into
# build/python/clshade/, so `PYTHONPATH=build/python python3 -c "import clshade"` works
# from the build tree; `cmake --install` puts the package into the Python's
# site-packages under the install prefix (CLSHADE_PYTHON_INSTALL_DIR).

# Debian's python3-numpy and python3-pytest serve /usr/bin/python3; a pyenv or venv
# interpreter first on PATH may lack them. Take the first interpreter that has numpy:
# the one FindPython3 finds, then /usr/bin/python3 (Python3_EXECUTABLE overrides both).
set(_py_missing "")
set(_py_chosen FALSE)
if(DEFINED Python3_EXECUTABLE)
  set(_py_chosen TRUE) # given on the command line or kept in the cache: no fallback
endif()
find_package(Python3 3.7 QUIET COMPONENTS Interpreter Development.Module)
function(_clshade_has_numpy exe out)
  execute_process(COMMAND "${exe}" -c "import numpy" RESULT_VARIABLE _rc OUTPUT_QUIET ERROR_QUIET)
  if(_rc EQUAL 0)
    set(${out} TRUE PARENT_SCOPE)
  else()
    set(${out} FALSE PARENT_SCOPE)
  endif()
endfunction()
if(Python3_FOUND)
  _clshade_has_numpy("${Python3_EXECUTABLE}" _numpy)
  if(NOT _numpy AND NOT _py_chosen AND EXISTS /usr/bin/python3
     AND NOT Python3_EXECUTABLE STREQUAL "/usr/bin/python3")
    _clshade_has_numpy(/usr/bin/python3 _sys_numpy)
    if(_sys_numpy)
      message(STATUS "clshade Python: ${Python3_EXECUTABLE} has no numpy; using /usr/bin/python3")
      unset(Python3_EXECUTABLE CACHE)
      unset(_Python3_EXECUTABLE CACHE)
      unset(_Python3_INCLUDE_DIR CACHE)
      set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter" FORCE)
      find_package(Python3 3.7 QUIET COMPONENTS Interpreter Development.Module)
      set(_numpy ${_sys_numpy})
    endif()
  endif()
  if(NOT _numpy)
    list(APPEND _py_missing "numpy for ${Python3_EXECUTABLE} (Debian: python3-numpy)")
  endif()
else()
  list(APPEND _py_missing "Python 3 headers (Debian: python3-dev)")
endif()
if(Python3_FOUND)
  find_package(pybind11 2.6 CONFIG QUIET)
  if(NOT pybind11_FOUND)
    list(APPEND _py_missing "pybind11 (Debian: pybind11-dev)")
  endif()
endif()
if(_py_missing)
  list(JOIN _py_missing ", " _py_missing)
  message(STATUS "clshade Python module: NOT built, missing ${_py_missing} "
                 "(or configure with -DCLSHADE_BUILD_PYTHON=OFF to silence this)")
  return()
endif()
message(STATUS "clshade Python module: built for ${Python3_EXECUTABLE} (${Python3_VERSION}), pybind11 ${pybind11_VERSION}")

set(CLSHADE_PYTHON_DIR ${CMAKE_CURRENT_BINARY_DIR} PARENT_SCOPE) # build/python
set(CLSHADE_PYTHON_EXECUTABLE ${Python3_EXECUTABLE} PARENT_SCOPE)
set(_pkg ${CMAKE_CURRENT_BINARY_DIR}/clshade)

file(GLOB CLSHADE_PY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
pybind11_add_module(clshade_python MODULE ${CLSHADE_PY_SOURCES})
set_target_properties(clshade_python PROPERTIES OUTPUT_NAME _clshade
  LIBRARY_OUTPUT_DIRECTORY ${_pkg})
# OpenImageIO: read_layers (the layers of an EXR read back, for checking outputs).
target_link_libraries(clshade_python PRIVATE clshade clshade_content clshade_warnings clshade_sanitize OpenImageIO::OpenImageIO)
target_compile_definitions(clshade_python PRIVATE CLSHADE_PY_VERSION="${PROJECT_VERSION}")

# The pure-Python part, its type stubs and py.typed, copied next to the extension (and
# again whenever they change).
file(GLOB CLSHADE_PY_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/clshade/*.py
     ${CMAKE_CURRENT_SOURCE_DIR}/clshade/*.pyi ${CMAKE_CURRENT_SOURCE_DIR}/clshade/py.typed)
set(_copied "")
foreach(f IN LISTS CLSHADE_PY_FILES)
  get_filename_component(n ${f} NAME)
  add_custom_command(OUTPUT ${_pkg}/${n} COMMAND ${CMAKE_COMMAND} -E copy_if_different ${f} ${_pkg}/${n}
                     DEPENDS ${f} VERBATIM)
  list(APPEND _copied ${_pkg}/${n})
endforeach()
add_custom_target(clshade_python_files ALL DEPENDS ${_copied})
add_dependencies(clshade_python clshade_python_files)

# Where `cmake --install` puts the package, relative to CMAKE_INSTALL_PREFIX: the
# interpreter's own site directory when it lies under the prefix (Debian's
# /usr/local/lib/python3.X/dist-packages for the default /usr/local), else
# lib/python3.X/site-packages (then add that directory to PYTHONPATH).
execute_process(COMMAND ${Python3_EXECUTABLE} -c "import sysconfig; print(sysconfig.get_path('platlib'))"
                OUTPUT_VARIABLE _site OUTPUT_STRIP_TRAILING_WHITESPACE)
cmake_path(IS_PREFIX CMAKE_INSTALL_PREFIX "${_site}" NORMALIZE _under_prefix)
if(_under_prefix)
  cmake_path(RELATIVE_PATH _site BASE_DIRECTORY "${CMAKE_INSTALL_PREFIX}" OUTPUT_VARIABLE _site_rel)
else()
  set(_site_rel "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/site-packages")
endif()
set(CLSHADE_PYTHON_INSTALL_DIR "${_site_rel}" CACHE STRING
    "Where the Python package is installed, relative to CMAKE_INSTALL_PREFIX")
# An installed shared build finds libclshade in the prefix's lib directory, relative to
# the module ($ORIGIN), so the RUNPATH follows the prefix (`cmake --install --prefix`
# included); an absolute CLSHADE_PYTHON_INSTALL_DIR gets the absolute lib directory.
if(IS_ABSOLUTE "${CLSHADE_PYTHON_INSTALL_DIR}")
  set(_py_rpath "${CMAKE_INSTALL_FULL_LIBDIR}")
else()
  file(RELATIVE_PATH _py_to_lib "/p/${CLSHADE_PYTHON_INSTALL_DIR}/clshade" "/p/${CMAKE_INSTALL_LIBDIR}")
  set(_py_rpath "$ORIGIN/${_py_to_lib}")
endif()
set_target_properties(clshade_python PROPERTIES INSTALL_RPATH "${_py_rpath}")
install(TARGETS clshade_python LIBRARY DESTINATION ${CLSHADE_PYTHON_INSTALL_DIR}/clshade)
install(FILES ${CLSHADE_PY_FILES} DESTINATION ${CLSHADE_PYTHON_INSTALL_DIR}/clshade)

# The pytest suite (tests/python), one ctest test a file, against this build tree's
# package and CLI (the C++ results the tests compare with bit for bit).
if(CLSHADE_BUILD_TESTS)
  execute_process(COMMAND ${Python3_EXECUTABLE} -c "import pytest" RESULT_VARIABLE _pytest_rc OUTPUT_QUIET ERROR_QUIET)
  if(NOT _pytest_rc EQUAL 0)
    message(STATUS "clshade Python tests: NOT run, no pytest for ${Python3_EXECUTABLE} (Debian: python3-pytest)")
  else()
    set(_cli "")
    if(TARGET clshade_cli)
      set(_cli "$<TARGET_FILE:clshade_cli>")
    endif()
    file(GLOB _py_tests CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/python/test_*.py)
    foreach(t IN LISTS _py_tests)
      get_filename_component(n ${t} NAME_WE)
      add_test(NAME python_${n}
               COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${t}
               WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
      set_tests_properties(python_${n} PROPERTIES TIMEOUT 300 LABELS python
        ENVIRONMENT "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};CLSHADE_CLI=${_cli};CLSHADE_SOURCE_DIR=${PROJECT_SOURCE_DIR};CLSHADE_BUILD_DIR=${PROJECT_BINARY_DIR}")
    endforeach()
  endif()
endif()

# bench/bench_python.py's C++ side: the same calls timed in C++ (bench/python/cpp_call.cpp).
if(CLSHADE_BUILD_BENCH)
  pybind11_add_module(clshade_python_bench MODULE ${PROJECT_SOURCE_DIR}/bench/python/cpp_call.cpp)
  set_target_properties(clshade_python_bench PROPERTIES OUTPUT_NAME _clshade_bench
    LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  target_include_directories(clshade_python_bench PRIVATE ${PROJECT_SOURCE_DIR}/bench)
  target_link_libraries(clshade_python_bench PRIVATE clshade clshade_warnings)
  add_dependencies(clshade_python_bench clshade_python)
endif()
