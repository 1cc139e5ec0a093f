# Warnings, sanitizers and machine flags for every partgrasp target.
add_library(partgrasp_flags INTERFACE)
# C++ only: nvcc takes its own flags (the CUDA sources of kernels/ get none of these).
target_compile_options(partgrasp_flags INTERFACE $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra>)

if(PARTGRASP_NATIVE)
  target_compile_options(partgrasp_flags INTERFACE $<$<COMPILE_LANGUAGE:CXX>:-march=native>)
endif()

if(PARTGRASP_SANITIZE)
  string(REPLACE "," ";" _sanitizers "${PARTGRASP_SANITIZE}")
  foreach(_s IN LISTS _sanitizers)
    if(NOT _s MATCHES "^(address|undefined|thread|leak)$")
      message(FATAL_ERROR "PARTGRASP_SANITIZE: unknown sanitizer '${_s}' (address, undefined, thread, leak)")
    endif()
  endforeach()
  string(REPLACE ";" "," _list "${_sanitizers}")
  # -g1 (line tables) is what symbolised sanitizer reports need, and compiles much faster than -g;
  # add -g to CMAKE_CXX_FLAGS for a debugger.
  target_compile_options(partgrasp_flags INTERFACE
    $<$<COMPILE_LANGUAGE:CXX>:-fsanitize=${_list} -fno-omit-frame-pointer -g1>)
  target_link_options(partgrasp_flags INTERFACE -fsanitize=${_list})
  # GCC's -Wmaybe-uninitialized gives false positives under the sanitizers' instrumentation (in
  # libstdc++'s <regex>, for one); the normal build keeps the warning.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_compile_options(partgrasp_flags INTERFACE $<$<COMPILE_LANGUAGE:CXX>:-Wno-maybe-uninitialized>)
  endif()
endif()

# A layer's sources: every .cpp in <layer>/src, so a new file needs no CMake edit.
function(partgrasp_layer_sources out dir)
  file(GLOB_RECURSE _srcs CONFIGURE_DEPENDS "${dir}/*.cpp")
  set(${out} ${_srcs} PARENT_SCOPE)
endfunction()
