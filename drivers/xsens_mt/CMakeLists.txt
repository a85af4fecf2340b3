# Xsens MTi/MTx legacy MT protocol: wire format, frame builder, streaming parser, MTData decoder
# and the configuration state machine. Pure encode/decode, links nothing but the C++ runtime.
add_library(gazestab_xsens STATIC
  mt_frame.cpp
  mt_parser.cpp
  mt_data.cpp
  mt_config.cpp)
target_include_directories(gazestab_xsens PUBLIC ${PROJECT_SOURCE_DIR}/drivers)
gazestab_warnings(gazestab_xsens)
