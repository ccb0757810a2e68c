# Layers in dependency order; a lower layer never links a higher one.
#   common -> geometry, qp -> vehicle, model -> control -> sim -> io
set(FMPC_LAYERS common geometry qp vehicle model control sim io)
foreach(layer ${FMPC_LAYERS})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/CMakeLists.txt)
    add_subdirectory(${layer})
  endif()
endforeach()

# Umbrella target: everything.
get_property(fmpc_modules GLOBAL PROPERTY FMPC_MODULES)
add_library(fmpc INTERFACE)
add_library(fmpc::fmpc ALIAS fmpc)
target_link_libraries(fmpc INTERFACE ${fmpc_modules})
