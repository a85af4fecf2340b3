foreach(dir common can boards kin sim layers vcan)
  add_subdirectory(${dir})
endforeach()
