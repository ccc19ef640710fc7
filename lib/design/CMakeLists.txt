# magmas::design — attachment design of the aerial robots (NLopt search over the
# core's attachment measure). Depends on magmas::core and NLopt; not exported in
# the installed package (that would need find_dependency(NLopt) in magmasConfig).
find_package(NLopt 2.7 REQUIRED CONFIG)
add_library(magmas_design src/attachment_design.cpp)
add_library(magmas::design ALIAS magmas_design)
target_include_directories(magmas_design PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(magmas_design PUBLIC magmas_core PRIVATE NLopt::nlopt $<BUILD_INTERFACE:magmas_warnings>)
