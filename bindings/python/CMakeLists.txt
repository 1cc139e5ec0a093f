# The Python module `partgrasp` (pybind11), used from the build tree:
#   PYTHONPATH=<build>/bindings/python /usr/bin/python3 -c "import partgrasp"
#
# Debian's interpreter is the default because that is where python3-numpy and python3-pytest
# live; a pyenv or venv `python3` earlier on PATH usually lacks them. Override with
# -DPython3_EXECUTABLE=/path/to/python3.
if(EXISTS /usr/bin/python3)
  set(_default_python /usr/bin/python3)
else()
  set(_default_python "")
endif()
set(Python3_EXECUTABLE "${_default_python}" CACHE FILEPATH "The Python the partgrasp module is built for")
if(NOT Python3_EXECUTABLE)
  unset(Python3_EXECUTABLE CACHE)
endif()
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
# With Python3 found first, pybind11's FindPython mode builds for that interpreter.
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.10 CONFIG REQUIRED)

# NO_EXTRAS: no LTO (the static libraries it links are not LTO objects; it only slows the link
# and trips GCC 12 false-positive -Wstringop-overflow warnings) and no stripping.
pybind11_add_module(partgrasp_python NO_EXTRAS
  partgrasp_module.cpp
  cloud_bindings.cpp
  recognition_bindings.cpp
  batch_bindings.cpp)
set_target_properties(partgrasp_python PROPERTIES OUTPUT_NAME partgrasp
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(partgrasp_python PRIVATE partgrasp::pipeline partgrasp::engine partgrasp_flags)
# For tests/CMakeLists.txt: which interpreter runs pytest against the module.
set(PARTGRASP_PYTHON_EXECUTABLE "${Python3_EXECUTABLE}" CACHE INTERNAL "")
