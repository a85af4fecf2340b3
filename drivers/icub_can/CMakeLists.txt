# gazestab_icub_can: iCub motor-control CAN wire format and codec (pure, no I/O) over hal::CanFrame.
add_library(gazestab_icub_can STATIC icub_can_codec.cpp)
gazestab_warnings(gazestab_icub_can)
target_include_directories(gazestab_icub_can PUBLIC ${PROJECT_SOURCE_DIR}/drivers)
target_link_libraries(gazestab_icub_can PUBLIC gazestab_hal_can_frame)
