# gazestab-identify-sweep: `gazestab identify` on simulated plants drawn per seed (sim::draw_plant),
# the identified model against the drawn plant; compare-models.sh runs gazestab-slip with both.
add_executable(gazestab-identify-sweep sweep_main.cpp)
gazestab_warnings(gazestab-identify-sweep)
target_link_libraries(gazestab-identify-sweep PRIVATE gazestab_app)
set_target_properties(gazestab-identify-sweep PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
