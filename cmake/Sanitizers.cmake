# Sanitizer and fuzzing builds (tools/sanitize.sh, tools/fuzz.sh; clang):
#   GAZESTAB_SANITIZE=address,undefined or thread: every target compiled and linked with it; a
#     finding aborts (-fno-sanitize-recover=all).
#   GAZESTAB_FUZZ=ON: the libFuzzer targets fuzz_* (tests/fuzz); every library gets libFuzzer's
#     coverage (-fsanitize=fuzzer-no-link), so one tree serves the fuzzers and the ASan+UBSan unit
#     tests. Implies GAZESTAB_SANITIZE=address,undefined unless another is given.
#   GAZESTAB_TOML_FROM_SOURCE (on by default with a sanitizer): toml++'s parser is compiled into
#     gazestab_config instead of linked from Debian's libtomlplusplus, so the sanitizers see its
#     undefined behaviour (src/config/toml_reader.cpp says which).
set(GAZESTAB_SANITIZE "" CACHE STRING "Sanitizers for every target: address,undefined or thread")
option(GAZESTAB_FUZZ "Build the libFuzzer targets fuzz_* (clang only)" OFF)
if(GAZESTAB_FUZZ AND NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "GAZESTAB_FUZZ=ON needs clang's libFuzzer, but the C++ compiler is "
                      "${CMAKE_CXX_COMPILER_ID}: configure a fresh build tree with "
                      "-DCMAKE_CXX_COMPILER=clang++ (Debian: clang, libclang-rt-14-dev)")
endif()
if(GAZESTAB_FUZZ AND GAZESTAB_SANITIZE STREQUAL "")
  set(GAZESTAB_SANITIZE "address,undefined" CACHE STRING "" FORCE)
endif()
if(NOT GAZESTAB_SANITIZE STREQUAL "")
  add_compile_options(-fsanitize=${GAZESTAB_SANITIZE} -fno-sanitize-recover=all
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${GAZESTAB_SANITIZE})
  set(toml_from_source_default ON)
endif()
if(GAZESTAB_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
option(GAZESTAB_TOML_FROM_SOURCE "Compile toml++ into gazestab_config (asserts on)"
       ${toml_from_source_default})
