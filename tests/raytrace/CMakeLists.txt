glint_add_test(test_raytrace
  SOURCES test_embree.cpp test_transport.cpp
  LIBS glint::raytrace glint::scenes)
