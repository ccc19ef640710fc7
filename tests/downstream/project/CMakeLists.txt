# A downstream project using the installed magmas package.
cmake_minimum_required(VERSION 3.25)
project(magmas_downstream LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(magmas REQUIRED CONFIG)
add_executable(app main.cpp)
target_link_libraries(app magmas::core)
