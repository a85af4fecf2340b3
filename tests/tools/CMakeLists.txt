foreach(dir common can boards kin sim layers vcan deploy)
  add_subdirectory(${dir})
endforeach()
