# The layering check refuses planted violations (and passes the shipped tree).
add_test(NAME CheckLayers.RefusesPlantedViolations
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_layers_test.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(CheckLayers.RefusesPlantedViolations PROPERTIES LABELS unit TIMEOUT 120)
