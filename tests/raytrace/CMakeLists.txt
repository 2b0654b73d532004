glint_add_test(test_raytrace
  SOURCES test_embree.cpp test_launch.cpp test_transport.cpp
  LIBS glint::raytrace glint::scenes embree)
# test_embree checks the module's private Embree wrapper.
target_include_directories(test_raytrace PRIVATE ${PROJECT_SOURCE_DIR}/raytrace/src)
target_compile_definitions(test_raytrace PRIVATE GLINT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
