# Warning set for fmpc's own targets (never for dependencies: Eigen, yaml-cpp
# and GoogleTest come in as imported targets whose headers are SYSTEM).
add_library(fmpc_warnings INTERFACE)
target_compile_options(fmpc_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wcast-align
  -Wnull-dereference -Wdouble-promotion -Wformat=2 -Wimplicit-fallthrough
  # GCC 12 reports a false -Wrestrict inside libstdc++ string concatenation
  # at -O3 (GCC bug 105651); it says nothing about our code.
  $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>
  $<$<BOOL:${FMPC_WERROR}>:-Werror>)

# fmpc_add_module(NAME <module> SOURCES <files...> DEPS <targets...>
#                  [PRIVATE_DEPS <targets...>])
# One static library per layer, named fmpc_<module>, alias fmpc::<module>.
# Public headers live in include/fmpc/<module>/. DEPS states the layer order:
# a lower layer never links a higher one, and the build enforces it for
# headers too. The target does not see include/ but its own staging folder
# ${CMAKE_BINARY_DIR}/layers/<module>/, where fmpc/<m> is a symlink to
# include/fmpc/<m> for the module itself and each fmpc module it depends on,
# directly or through other fmpc modules. Including a header of any other
# module is then "No such file or directory" (ctest layering_violation shows
# it). DEPS must be added before the modules that use them (src/CMakeLists.txt
# adds them in layer order). An installed package has one include/ for all.
function(fmpc_add_module)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  set(tgt fmpc_${ARG_NAME})
  add_library(${tgt} STATIC ${ARG_SOURCES})
  add_library(fmpc::${ARG_NAME} ALIAS ${tgt})

  # The modules this one may see: itself and the closure of its fmpc DEPS.
  set(visible ${ARG_NAME})
  foreach(dep IN LISTS ARG_DEPS ARG_PRIVATE_DEPS)
    if(dep MATCHES "^fmpc::(.+)$")
      set(dep_module ${CMAKE_MATCH_1})
      get_property(dep_visible GLOBAL PROPERTY FMPC_VISIBLE_${dep_module})
      if(NOT dep_visible)
        message(FATAL_ERROR "fmpc_add_module(${ARG_NAME}): ${dep} is not defined yet "
                            "(add the layers in dependency order)")
      endif()
      list(APPEND visible ${dep_visible})
    endif()
  endforeach()
  list(REMOVE_DUPLICATES visible)
  list(SORT visible)
  set_property(GLOBAL PROPERTY FMPC_VISIBLE_${ARG_NAME} ${visible})

  set(stage ${CMAKE_BINARY_DIR}/layers/${ARG_NAME})
  file(REMOVE_RECURSE ${stage})
  file(MAKE_DIRECTORY ${stage}/fmpc)
  foreach(module IN LISTS visible)
    file(CREATE_LINK ${PROJECT_SOURCE_DIR}/include/fmpc/${module} ${stage}/fmpc/${module}
         SYMBOLIC)
  endforeach()

  target_include_directories(${tgt} PUBLIC
    $<BUILD_INTERFACE:${stage}>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_features(${tgt} PUBLIC cxx_std_20)
  target_link_libraries(${tgt} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS}
                        $<BUILD_INTERFACE:fmpc_warnings>)
  set_target_properties(${tgt} PROPERTIES EXPORT_NAME ${ARG_NAME})
  set_property(GLOBAL APPEND PROPERTY FMPC_MODULES ${tgt})
  set_property(GLOBAL APPEND PROPERTY FMPC_MODULE_NAMES ${ARG_NAME})
endfunction()

# fmpc_add_test(NAME <name> SOURCES <files...> DEPS <targets...>)
# A GoogleTest executable registered with ctest (test discovery per case).
function(fmpc_add_test)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;DEPS" ${ARGN})
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  target_link_libraries(${ARG_NAME} PRIVATE ${ARG_DEPS} fmpc_test_support GTest::gtest_main
                        GTest::gmock fmpc_warnings)
  set_target_properties(${ARG_NAME} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  gtest_discover_tests(${ARG_NAME} DISCOVERY_TIMEOUT 60
                       PROPERTIES ENVIRONMENT "FMPC_DATA_DIR=${FMPC_SOURCE_DATA_DIR}")
endfunction()
