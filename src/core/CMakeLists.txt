gonio_library(gonio_core DEPS glm::glm fmt::fmt quadmath)
# quadmath.h is installed in GCC's private include directory, which only g++ searches. clang
# compiles it too (Debian 12's clang 14 has __float128 and the Q literal suffix): let it find the
# header there, searched last so that GCC's other headers never shadow clang's own.
if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  execute_process(COMMAND gcc -print-file-name=include OUTPUT_VARIABLE gcc_include OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(NOT EXISTS ${gcc_include}/quadmath.h)
    message(FATAL_ERROR "quadmath.h not found in GCC's include directory '${gcc_include}' (package libgcc-12-dev)")
  endif()
  target_compile_options(gonio_core INTERFACE -idirafter ${gcc_include})
endif()
