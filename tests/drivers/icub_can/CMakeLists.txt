# iCub CAN codec: byte-exact frames and unit conversions (pure).
gazestab_add_test(icub_can_codec_test LABEL unit SOURCES icub_can_codec_test.cpp LIBS gazestab_icub_can gazestab_config)
