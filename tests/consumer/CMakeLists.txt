# A C++ program that uses an installed glint: find_package(glint) and glint::glint only
# (tests/consumer/run.sh installs the build into a prefix, configures this against it).
cmake_minimum_required(VERSION 3.20)
project(glint_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(glint 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE glint::glint)
