# Installed package: find_package(fmpc) gives fmpc::fmpc (all layers) and
# fmpc::<module> per layer; the shipped scenarios, vehicles and tracks go to
# share/fmpc so an installed fmpc finds them.
include(CMakePackageConfigHelpers)
get_property(fmpc_modules GLOBAL PROPERTY FMPC_MODULES)
# fmpc::nmpc (IPOPT) is not part of the installed package: the installed CLI
# has it linked in; a consumer of the libraries gets no IPOPT dependency.
list(REMOVE_ITEM fmpc_modules fmpc_nmpc)
install(TARGETS fmpc ${fmpc_modules} EXPORT fmpcTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/fmpc DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY scenarios vehicles tracks studies python DESTINATION ${CMAKE_INSTALL_DATADIR}/fmpc
        OPTIONAL PATTERN __pycache__ EXCLUDE
        # the package fmpc goes to site-packages (python/CMakeLists.txt)
        PATTERN python/fmpc EXCLUDE PATTERN python/src EXCLUDE PATTERN python/tests EXCLUDE
        PATTERN python/CMakeLists.txt EXCLUDE)
# The key reference: report.html compares the settings with its defaults.
install(FILES docs/scenario_keys.md DESTINATION ${CMAKE_INSTALL_DATADIR}/fmpc/docs)
if(TARGET fmpc_cli)
  install(TARGETS fmpc_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
install(EXPORT fmpcTargets NAMESPACE fmpc:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/fmpc)
configure_package_config_file(cmake/fmpcConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/fmpcConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/fmpc)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/fmpcConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/fmpcConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/fmpcConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/fmpc)
