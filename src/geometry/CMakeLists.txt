fmpc_add_module(NAME geometry
  SOURCES interval_index.cpp path.cpp segments.cpp smoothing_spline.cpp waypoints.cpp path_csv.cpp
          path_xml.cpp path_file.cpp speed_profile.cpp speed_builders.cpp options.cpp
  DEPS fmpc::common Eigen3::Eigen
  PRIVATE_DEPS tinyxml2::tinyxml2)
