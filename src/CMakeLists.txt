# Layers in dependency order; a lower layer never links or includes a higher
# one (cmake/FmpcHelpers.cmake enforces it; tests/layering checks it):
#   common -> io (options YAML/docs, JSON, data files)
#   common -> geometry, qp, vehicle -> model (geometry) -> control (model, qp,
#   vehicle) -> sim (all) -> scenario (scenario files, results folder; io, sim)
set(FMPC_LAYERS common io geometry qp vehicle model control sim scenario)
foreach(layer ${FMPC_LAYERS})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/CMakeLists.txt)
    add_subdirectory(${layer})
  endif()
endforeach()

# Umbrella target: everything, every header (apps, tests and bench use it).
get_property(fmpc_modules GLOBAL PROPERTY FMPC_MODULES)
add_library(fmpc INTERFACE)
add_library(fmpc::fmpc ALIAS fmpc)
target_link_libraries(fmpc INTERFACE ${fmpc_modules})
target_include_directories(fmpc INTERFACE $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>)

# The NMPC reference on IPOPT: after the umbrella, so fmpc::fmpc (and every
# layer above) stays free of IPOPT; programs link fmpc::nmpc explicitly.
add_subdirectory(nmpc)
