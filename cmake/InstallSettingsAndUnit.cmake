# Run by `cmake --install` (cmake/Install.cmake): the settings and the unit, placed by the prefix
# this install runs with. Prefix /usr puts the settings in /etc/gazestab (the FHS rule, the one
# src/app/settings_paths.cpp applies at run time), any other prefix P in P/etc/gazestab.
if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  set(settings_dir /etc/gazestab)
else()
  set(settings_dir ${CMAKE_INSTALL_PREFIX}/etc/gazestab)
endif()
foreach(f IN LISTS gazestab_settings_files)
  get_filename_component(sub ${f} DIRECTORY)
  file(INSTALL ${gazestab_source_dir}/config/${f} DESTINATION ${settings_dir}/${sub})
endforeach()

# tools/deploy/gazestab.service names the package's paths; another prefix gets its own.
file(READ ${gazestab_source_dir}/tools/deploy/gazestab.service unit)
string(REPLACE "/usr/bin/gazestab " "${CMAKE_INSTALL_PREFIX}/${gazestab_bindir}/gazestab " unit "${unit}")
string(REPLACE "/etc/gazestab/" "${settings_dir}/" unit "${unit}")
file(WRITE ${gazestab_staging}/gazestab.service "${unit}")
file(INSTALL ${gazestab_staging}/gazestab.service DESTINATION ${CMAKE_INSTALL_PREFIX}/lib/systemd/system)
