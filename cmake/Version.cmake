# The version and the git revision of this build, in one generated header
# (${PROJECT_BINARY_DIR}/generated/gazestab_build_version.hpp) behind src/common/version.hpp.
# The revision is `git describe --always --dirty` at configure time ("unknown" outside a git
# checkout, e.g. a source tarball); a commit or checkout re-runs the configure step, since the
# HEAD file and the branch's ref are configure dependencies.
find_package(Git QUIET)
set(GAZESTAB_GIT_REVISION "unknown")
if(GIT_FOUND)
  execute_process(COMMAND ${GIT_EXECUTABLE} describe --always --dirty --abbrev=12
                  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                  OUTPUT_VARIABLE describe OUTPUT_STRIP_TRAILING_WHITESPACE
                  RESULT_VARIABLE describe_status ERROR_QUIET)
  if(describe_status EQUAL 0 AND describe)
    set(GAZESTAB_GIT_REVISION "${describe}")
    execute_process(COMMAND ${GIT_EXECUTABLE} rev-parse --path-format=absolute --git-path HEAD
                            --git-path packed-refs
                    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                    OUTPUT_VARIABLE git_files OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
    execute_process(COMMAND ${GIT_EXECUTABLE} symbolic-ref -q HEAD
                    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                    OUTPUT_VARIABLE branch_ref OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
    if(branch_ref)
      execute_process(COMMAND ${GIT_EXECUTABLE} rev-parse --path-format=absolute --git-path ${branch_ref}
                      WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                      OUTPUT_VARIABLE ref_file OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
      string(APPEND git_files "\n${ref_file}")
    endif()
    string(REPLACE "\n" ";" git_files "${git_files}")
    foreach(f IN LISTS git_files)
      if(EXISTS "${f}")
        set_property(DIRECTORY ${PROJECT_SOURCE_DIR} APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${f}")
      endif()
    endforeach()
  endif()
endif()
configure_file(${CMAKE_CURRENT_LIST_DIR}/gazestab_build_version.hpp.in
               ${PROJECT_BINARY_DIR}/generated/gazestab_build_version.hpp @ONLY)
add_library(gazestab_version INTERFACE)
target_include_directories(gazestab_version INTERFACE ${PROJECT_BINARY_DIR}/generated ${PROJECT_SOURCE_DIR}/src)
