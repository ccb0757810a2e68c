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

# fmpc_add_module(NAME <module> SOURCES <files...> DEPS <targets...>)
# One static library per layer (geometry, qp, vehicle, model, control, sim, io),
# named fmpc_<module>, alias fmpc::<module>. Public headers live in
# include/fmpc/<module>/. DEPS states the layer order: a lower layer never
# links a higher one.
function(fmpc_add_module)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  set(tgt fmpc_${ARG_NAME})
  add_library(${tgt} STATIC ${ARG_SOURCES})
  add_library(fmpc::${ARG_NAME} ALIAS ${tgt})
  target_include_directories(${tgt} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_features(${tgt} PUBLIC cxx_std_20)
  target_link_libraries(${tgt} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS}
                        $<BUILD_INTERFACE:fmpc_warnings>)
  set_target_properties(${tgt} PROPERTIES EXPORT_NAME ${ARG_NAME})
  set_property(GLOBAL APPEND PROPERTY FMPC_MODULES ${tgt})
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
