# Using the installed safelane from another CMake project.
#
#   cmake --install build --prefix $HOME/opt/safelane          # in the safelane tree
#   cmake -S examples/use_installed/project -B consumer-build -DCMAKE_PREFIX_PATH=$HOME/opt/safelane
#   cmake --build consumer-build && consumer-build/consumer
#
# find_package(safelane) finds the same Debian packages safelane was built with (Ipopt through
# pkg-config, SUNDIALS, NLopt, Eigen, nlohmann-json). Link safelane::all, or only the modules you
# use: safelane::core, ::dynamics, ::prediction, ::safety, ::planning, ::control, ::traffic,
# ::sim, ::experiment, ::analysis.
cmake_minimum_required(VERSION 3.25)
project(safelane_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(safelane 0.1 REQUIRED CONFIG)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE safelane::all)
