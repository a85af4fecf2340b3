# Install rules and the Debian package (docs/deployment.md).
#
# Layout under the install prefix P (`cmake --install build --prefix P`; the .deb uses P = /usr):
#   P/bin/                       the daemon and every tool
#   P/etc/gazestab/              gazestab.toml, sim.toml, robots/*.toml (for P = /usr: /etc/gazestab,
#                                the FHS rule GNUInstallDirs applies to sysconfdir)
#   P/lib/systemd/system/        gazestab.service, its ExecStart and --config rewritten to P
#   P/lib/udev/rules.d/          the FTDI latency-timer rule of the MTx's USB converter, the
#                                CPU latency request's access for group gazestab
#   P/share/doc/gazestab/        the docs, examples/ (a CPUAffinity= drop-in)
# The settings directory and the unit's paths are decided at install time from the prefix the
# install runs with (so the same build installs to /usr, /usr/local or a test's temporary prefix),
# by the rule the daemon applies at run time to find its settings (src/app/settings_paths.hpp).
# The build tree has the same shape: build/etc/gazestab/ holds settings files that include the
# source tree's config/sim.toml, so build/bin/gazestab runs the simulated head by default.
include(GNUInstallDirs)

foreach(name gazestab sim)
  file(CONFIGURE OUTPUT ${PROJECT_BINARY_DIR}/etc/gazestab/${name}.toml CONTENT
       "# The uninstalled build's default settings (cmake/Install.cmake): the simulated head.\ninclude = \"@PROJECT_SOURCE_DIR@/config/sim.toml\"\n" @ONLY)
endforeach()

set(installed_programs "")
foreach(program IN LISTS GAZESTAB_PROGRAMS)
  if(TARGET ${program})
    list(APPEND installed_programs ${program})
  endif()
endforeach()
install(TARGETS ${installed_programs} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
string(REPLACE ";" "\n" programs_lines "${installed_programs}")
file(WRITE ${PROJECT_BINARY_DIR}/programs.txt "${programs_lines}\n")  # tools/deploy/check-package.sh

install(FILES README.md DESTINATION ${CMAKE_INSTALL_DOCDIR} OPTIONAL)
install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR} FILES_MATCHING PATTERN "*.md" PATTERN results EXCLUDE)
install(FILES tools/deploy/cpu-affinity.conf DESTINATION ${CMAKE_INSTALL_DOCDIR}/examples)
install(FILES tools/deploy/60-gazestab-ftdi-latency.rules tools/deploy/61-gazestab-cpu-latency.rules
  DESTINATION lib/udev/rules.d)

file(GLOB robot_descriptions RELATIVE ${PROJECT_SOURCE_DIR}/config ${PROJECT_SOURCE_DIR}/config/robots/*.toml)
set(settings_files gazestab.toml sim.toml ${robot_descriptions})
install(CODE "set(gazestab_source_dir \"${PROJECT_SOURCE_DIR}\")
set(gazestab_settings_files \"${settings_files}\")
set(gazestab_bindir \"${CMAKE_INSTALL_BINDIR}\")
set(gazestab_staging \"${PROJECT_BINARY_DIR}/install-staging\")")
install(SCRIPT cmake/InstallSettingsAndUnit.cmake)

# ---- The Debian package: cpack (or `cmake --build build --target package`) -------------------
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME gazestab)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "gazestab maintainers <gazestab@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "hard real-time gaze stabilization for the iCub head")
# The install scripts see CMAKE_INSTALL_PREFIX = /usr (and DESTDIR = the staging directory), so
# the settings land in /etc/gazestab and the unit names /usr/bin/gazestab.
set(CPACK_SET_DESTDIR ON)
set(CPACK_INSTALL_PREFIX /usr)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
# The architecture of the target, not of the host's dpkg: a cross build (toolchain's
# CMAKE_SYSTEM_PROCESSOR) makes that architecture's package.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  set(deb_arch amd64)
elseif(CMAKE_SYSTEM_PROCESSOR MATCHES "^(aarch64|arm64|ARM64)$")
  set(deb_arch arm64)
elseif(CMAKE_SYSTEM_PROCESSOR MATCHES "^arm")
  set(deb_arch armhf)
else()
  message(FATAL_ERROR "no Debian architecture known for CMAKE_SYSTEM_PROCESSOR ${CMAKE_SYSTEM_PROCESSOR}")
endif()
set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE ${deb_arch})
set(CPACK_DEBIAN_FILE_NAME "gazestab_${PROJECT_VERSION}_${deb_arch}.deb")
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# Beside the shared libraries: ip (the unit's ExecStartPre) and useradd (postinst).
set(CPACK_DEBIAN_PACKAGE_DEPENDS "iproute2, passwd")
set(conffiles "")
foreach(f IN LISTS settings_files)
  string(APPEND conffiles "/etc/gazestab/${f}\n")
endforeach()
file(WRITE ${PROJECT_BINARY_DIR}/debian/conffiles "${conffiles}")
configure_file(tools/deploy/debian/postinst ${PROJECT_BINARY_DIR}/debian/postinst COPYONLY)
configure_file(tools/deploy/debian/prerm ${PROJECT_BINARY_DIR}/debian/prerm COPYONLY)
configure_file(tools/deploy/debian/postrm ${PROJECT_BINARY_DIR}/debian/postrm COPYONLY)
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    ${PROJECT_BINARY_DIR}/debian/conffiles ${PROJECT_BINARY_DIR}/debian/postinst
    ${PROJECT_BINARY_DIR}/debian/prerm ${PROJECT_BINARY_DIR}/debian/postrm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
include(CPack)
