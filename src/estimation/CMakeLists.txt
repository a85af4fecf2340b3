# gazestab_fixation_velocity: the estimate's type alone (header only), all the stabilizer needs.
add_library(gazestab_fixation_velocity INTERFACE)
target_include_directories(gazestab_fixation_velocity INTERFACE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(gazestab_fixation_velocity INTERFACE gazestab_eigen)

# gazestab_estimation: fixation-point velocity estimators (kFF eq 13, iFB eq 14, fused), gyro
# bias, encoder differentiation, the stability guard, the neck model's adaptation. Real-time
# safe: fixed-size Eigen, no heap, no exceptions.
add_library(gazestab_estimation STATIC kff.cpp ifb.cpp internal_model.cpp
  stability_guard.cpp neck_adaptation.cpp sensing_latency.cpp estimator.cpp)
gazestab_warnings(gazestab_estimation)
target_include_directories(gazestab_estimation PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(gazestab_estimation PUBLIC gazestab_fixation_velocity gazestab_kinematics
  gazestab_eigen)
