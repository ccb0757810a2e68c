# A minimal project using an installed fmpc through find_package (run by the
# ctest `install_consumer`, which installs fmpc into a temporary prefix first).
cmake_minimum_required(VERSION 3.25)
project(fmpc_consumer LANGUAGES CXX)
find_package(fmpc 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE fmpc::fmpc)
