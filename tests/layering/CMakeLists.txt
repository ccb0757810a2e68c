# The layers of src/CMakeLists.txt, checked by compiling (cmake/FmpcHelpers.cmake
# gives each module only its own and its dependencies' headers).
#
# layering_headers: every public header of every module compiles on its own
# (twice in one translation unit, so its include guard works too) with only
# that module's include set: each header is self-contained and includes
# nothing above its layer.
#
# layering_violation.<module>: a source of <module> that includes a header of
# a module it does not depend on must fail to compile, with the compiler
# saying the header does not exist. Passes only on that message, so a fixture
# that fails for another reason, or a build that lets every module see every
# header, fails the test.
#
# Both build targets that are excluded from `all`, in this build tree; the
# lock keeps two such builds from running at once.
set(layering_build ${CMAKE_COMMAND} --build ${PROJECT_BINARY_DIR} --config $<CONFIG> --target)
set(layering_gen ${CMAKE_CURRENT_BINARY_DIR}/generated)

set(header_targets "")
get_property(modules GLOBAL PROPERTY FMPC_MODULE_NAMES)
foreach(module IN LISTS modules)
  file(GLOB headers CONFIGURE_DEPENDS RELATIVE ${PROJECT_SOURCE_DIR}/include
       ${PROJECT_SOURCE_DIR}/include/fmpc/${module}/*.hpp)
  set(sources "")
  foreach(header IN LISTS headers)
    string(MAKE_C_IDENTIFIER ${header} stem)
    set(source ${layering_gen}/${stem}.cpp)
    file(CONFIGURE OUTPUT ${source}
         CONTENT "#include \"${header}\"\n#include \"${header}\"  // include guard\n")
    list(APPEND sources ${source})
  endforeach()
  if(sources)
    add_library(fmpc_headers_${module} OBJECT EXCLUDE_FROM_ALL ${sources})
    target_link_libraries(fmpc_headers_${module} PRIVATE fmpc::${module} fmpc_warnings)
    list(APPEND header_targets fmpc_headers_${module})
  endif()
endforeach()
# A compile check: not repeated in the sanitizer build (same headers, no code runs).
if(NOT CMAKE_CXX_FLAGS MATCHES "sanitize")
  add_test(NAME layering_headers COMMAND ${layering_build} ${header_targets})
  set_tests_properties(layering_headers PROPERTIES RESOURCE_LOCK fmpc_build_tree TIMEOUT 1200)
endif()

# <module> <a header of a module it must not see>: lower layers including
# higher ones, siblings including each other, and io including the simulator.
set(violations
  io fmpc/sim/scenario.hpp
  geometry fmpc/vehicle/params.hpp
  vehicle fmpc/model/types.hpp
  model fmpc/control/mpc.hpp
  control fmpc/sim/runner.hpp
  sim fmpc/scenario/results.hpp
  control fmpc/nmpc/nmpc.hpp
  scenario fmpc/nmpc/nmpc.hpp)
while(violations)
  list(POP_FRONT violations module header)
  # layering_violation.<module>, or .<module>_<header's module> for a second
  # header of the same module.
  set(name ${module})
  if(TARGET fmpc_violation_${module})
    string(REGEX MATCH "^fmpc/([a-z]+)/" _ ${header})
    set(name ${module}_${CMAKE_MATCH_1})
  endif()
  set(source ${layering_gen}/violation_${name}.cpp)
  file(CONFIGURE OUTPUT ${source} CONTENT "#include \"${header}\"\n")
  add_library(fmpc_violation_${name} OBJECT EXCLUDE_FROM_ALL ${source})
  target_link_libraries(fmpc_violation_${name} PRIVATE fmpc::${module})
  string(REPLACE "." "\\." header_regex ${header})
  add_test(NAME layering_violation.${name} COMMAND ${layering_build} fmpc_violation_${name})
  set_tests_properties(layering_violation.${name} PROPERTIES
    RESOURCE_LOCK fmpc_build_tree
    PASS_REGULAR_EXPRESSION "${header_regex}: No such file or directory;'${header_regex}' file not found")
endwhile()

# layering_core_free_of_ipopt: no library of the core (every layer, the
# umbrella fmpc::fmpc) links IPOPT, directly or through another target; only
# fmpc::nmpc does (and fmpc::nmpc does, so the check sees it). The link
# closure is walked at configure time; the test reads its record.
function(fmpc_link_closure target out)
  set(seen "")
  set(todo ${target})
  while(todo)
    list(POP_FRONT todo t)
    string(REGEX REPLACE "^\\$<LINK_ONLY:(.*)>$" "\\1" t "${t}")
    if(t IN_LIST seen)
      continue()
    endif()
    list(APPEND seen ${t})  # targets and plain library names alike
    if(NOT TARGET ${t})
      continue()
    endif()
    foreach(prop LINK_LIBRARIES INTERFACE_LINK_LIBRARIES)
      get_target_property(libs ${t} ${prop})
      if(libs)
        list(APPEND todo ${libs})
      endif()
    endforeach()
  endwhile()
  set(${out} ${seen} PARENT_SCOPE)
endfunction()
set(closure_record ${CMAKE_CURRENT_BINARY_DIR}/link_closure.txt)
set(record "")
get_property(all_modules GLOBAL PROPERTY FMPC_MODULE_NAMES)
foreach(module IN LISTS all_modules ITEMS umbrella)
  if(module STREQUAL "umbrella")
    set(target fmpc)
  else()
    set(target fmpc_${module})
  endif()
  fmpc_link_closure(${target} closure)
  string(APPEND record "${module}: ${closure}\n")
endforeach()
file(WRITE ${closure_record} "${record}")
add_test(NAME layering_core_free_of_ipopt
         COMMAND ${CMAKE_COMMAND} -DRECORD=${closure_record}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/check_ipopt_closure.cmake)
