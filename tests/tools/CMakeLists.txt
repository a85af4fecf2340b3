foreach(dir common can boards kin sim layers)
  add_subdirectory(${dir})
endforeach()
