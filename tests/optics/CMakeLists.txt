glint_add_test(test_optics
  SOURCES test_emitter.cpp test_pattern.cpp test_brdf.cpp test_ideal.cpp test_rng.cpp test_sobol.cpp test_sampling.cpp test_noise.cpp test_fresnel.cpp test_special.cpp
  LIBS glint::optics)
