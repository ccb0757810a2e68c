find_package(GTest REQUIRED)
include(GoogleTest)

# Heap-allocation counting for the "step does not allocate" contract: global
# operator new is replaced, and malloc/calloc/realloc calls made from our own
# code (which includes Eigen's inlined allocations) are wrapped by the linker.
add_library(fmpc_test_support OBJECT support/heap_counter.cpp support/test_paths.cpp)
target_include_directories(fmpc_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(fmpc_test_support PUBLIC fmpc_common PRIVATE fmpc_warnings)
target_link_options(fmpc_test_support PUBLIC
  -Wl,--wrap=malloc -Wl,--wrap=calloc -Wl,--wrap=realloc)
target_compile_definitions(fmpc_test_support PUBLIC
  FMPC_SHARED_DATA_DIR="${FMPC_SHARED_DIR}/data"
  FMPC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

fmpc_add_test(NAME test_support_tests SOURCES support/heap_counter_test.cpp)

foreach(layer common io geometry qp vehicle model control nmpc sim scenario apps report layering
              reliability fuzz)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/CMakeLists.txt)
    add_subdirectory(${layer})
  endif()
endforeach()

# The installed package works for a consumer project (find_package(fmpc)).
add_test(NAME install_consumer
         COMMAND ${CMAKE_COMMAND} -DBUILD=${PROJECT_BINARY_DIR}
                 -DSOURCE=${CMAKE_CURRENT_SOURCE_DIR}/consumer
                 -DWORK=${CMAKE_CURRENT_BINARY_DIR}/consumer_work
                 -DINSTALL_DATA_DIR=${CMAKE_INSTALL_FULL_DATADIR}/fmpc
                 "-DCXX_FLAGS=${CMAKE_CXX_FLAGS}" "-DLINKER_FLAGS=${CMAKE_EXE_LINKER_FLAGS}"
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.cmake)
set_tests_properties(install_consumer PROPERTIES TIMEOUT 600)
