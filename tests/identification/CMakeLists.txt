# One test per unit of src/identification, on synthetic records of known plants.
gazestab_add_test(identification_test LABEL unit
  SOURCES excitation_test.cpp response_fit_test.cpp torso_fit_test.cpp
  LIBS gazestab_identification)
