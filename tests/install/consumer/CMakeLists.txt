# A project outside seeddem that uses the installed package (tests/install/install_test.sh):
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=<seeddem prefix>
cmake_minimum_required(VERSION 3.20)
project(seeddem_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(seeddem 0.1 REQUIRED)

add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE seeddem::dem seeddem::geometry)
target_compile_definitions(consumer PRIVATE SEEDDEM_PACKAGE_DATA_DIR="${seeddem_DATA_DIR}")
