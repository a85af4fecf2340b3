# gazestab_warnings(<target>): the project's warning set; errors when GAZESTAB_WERROR is on.
function(gazestab_warnings target)
  target_compile_options(${target} PRIVATE
    -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wsign-conversion -Wnon-virtual-dtor
    -Wold-style-cast -Wcast-align -Wnull-dereference -Wdouble-promotion -Wformat=2)
  if(GAZESTAB_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()
